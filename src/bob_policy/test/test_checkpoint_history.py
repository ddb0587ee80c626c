"""The training history lives in history.json beside policy.json, not in the metadata an app loads."""
import json
from pathlib import Path

import pytest

from bob_policy.checkpoints.checkpoint import HISTORY, META, CheckpointError, read_history, read_meta
from bob_policy.training.train import TrainConfig, Trainer
from test_training import tiny_run as run  # noqa: F401  (the same tiny training run: 2 iterations)

SHIPPED = Path(__file__).resolve().parents[1] / "policies"
MIGRATE = ("python -c \"from bob_policy.checkpoints.checkpoint import read_meta, write_meta; "
           "write_meta('{0}', read_meta('{0}'))\"")


def test_a_checkpoint_keeps_its_history_beside_its_metadata(run):
    _, out = run
    folder = out / "latest"
    meta = read_meta(folder)
    assert "history" not in meta["training"]
    rows = json.loads((folder / HISTORY).read_text())
    assert [r["iteration"] for r in rows] == [1, 2]
    assert meta["metrics"]["training"] == rows[-1]
    assert read_history(folder) == rows


def test_resuming_goes_on_with_the_history(run, tmp_path):
    config, out = run
    cfg = TrainConfig.load(config)
    cfg.run.max_samples = read_meta(out / "latest")["training"]["samples"] + 128
    Trainer(cfg, tmp_path / "next", resume=out / "latest").train("test resume")
    rows = read_history(tmp_path / "next" / "latest")
    assert [r["iteration"] for r in rows] == [1, 2, 3]
    assert rows[:2] == read_history(out / "latest")


def test_a_checkpoint_written_before_history_json_resumes_its_history(run, tmp_path):
    config, out = run
    old = tmp_path / "old"
    old.mkdir()
    for f in (out / "latest").iterdir():
        if f.name != HISTORY:
            (old / f.name).write_bytes(f.read_bytes())
    meta = read_meta(old)
    rows = read_history(out / "latest")
    meta["training"]["history"] = rows
    (old / META).write_text(json.dumps(meta, indent=2) + "\n")
    assert read_history(old) == rows
    assert Trainer(TrainConfig.load(config), tmp_path / "x", resume=old).history == rows


def test_a_corrupt_history_is_a_clear_error(run, tmp_path):
    _, out = run
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / META).write_bytes((out / "latest" / META).read_bytes())
    (bad / HISTORY).write_text("[{\"iteration\": 1},")
    with pytest.raises(CheckpointError, match="corrupt training history"):
        read_history(bad)
    (bad / HISTORY).write_text("{\"iteration\": 1}")
    with pytest.raises(CheckpointError, match="not a list"):
        read_history(bad)


@pytest.mark.parametrize("folder", sorted(p.parent for p in SHIPPED.glob(f"*/{META}")), ids=lambda p: p.name)
def test_a_shipped_policy_carries_its_history_apart(folder):
    meta = read_meta(folder)
    assert "history" not in meta.get("training", {}), (
        f"{folder / META} still carries training.history; move it to {HISTORY} with " + MIGRATE.format(folder))
    assert (folder / META).stat().st_size < 16_000
    rows = read_history(folder)
    assert rows and rows[-1]["iteration"] == meta["training"]["iterations"]
    assert rows[-1] == meta["metrics"]["training"]
