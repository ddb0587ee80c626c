"""Issue 18's measures: `./bob eval-navigate` (a navigate policy on a fixed goal set), the
trainer's snapshots for learning curves, and `./bob bench priors` (AMP against APP,
Table 1), on two tiny runs the trainer writes here: AMP (seed 1, 5 iterations of 32
samples, a snapshot every 64) and APP (seed 2, 2 iterations, snapshots off). Their
weights are all but random: these tests are about the measuring, not about walking."""
import json
from pathlib import Path

import numpy as np
import pytest

from bob_policy.checkpoints.checkpoint import keep_snapshot, read_meta, snapshots
from bob_policy.evaluation.bench_priors import main as bench_main
from bob_policy.evaluation.navigate_eval import GoalSet, evaluate_navigate, main as eval_main
from bob_policy.training.train import TrainConfig, main as train
from bob_sim.envs.imitation import ImitationEnv
from test_strike_prior import CONFIGS, TINY      # the tiny-run settings of the adversarial priors' tests


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("priors")
    amp, app = root / "navigate_amp_s1", root / "navigate_app_s2"
    assert train([str(CONFIGS / "navigate_amp.yaml"), "--out", str(amp), *TINY, "--set", "run.max_samples=160",
                  "--set", "run.checkpoint_every=1", "--set", "run.snapshot_every_samples=64"]) == 0
    assert train([str(CONFIGS / "navigate_app.yaml"), "--out", str(app), *TINY, "--set", "run.seed=2",
                  "--set", "run.snapshot_every_samples=0", "--set", "run.adversarial.record_episodes=1",
                  "--set", "run.adversarial.record_seconds=0.5"]) == 0
    return amp, app


def test_the_navigate_configs_keep_snapshots_every_2_m_samples():
    for name in ("navigate_amp", "navigate_app", "strike_amp", "strike_app"):
        assert TrainConfig.load(CONFIGS / f"{name}.yaml").run.snapshot_every_samples == 2e6
    assert TrainConfig.load(CONFIGS / "walk.yaml").run.snapshot_every_samples == 0     # off by default


def test_snapshots_are_written_at_the_stated_interval(runs):
    amp, app = runs
    kept = snapshots(amp)
    # Checkpoints at 32, 64, ..., 160 samples: the first at or past each multiple of 64.
    assert sorted(kept) == [64, 128]
    for samples, folder in kept.items():
        assert folder.name == f"samples_{samples:09d}"
        assert sorted(p.name for p in folder.iterdir()) == ["discriminator.safetensors", "policy.json",
                                                              "policy.safetensors"]
        assert read_meta(folder)["training"]["samples"] == samples
    assert read_meta(amp / "latest")["training"]["samples"] == 160
    assert not (app / "snapshots").exists()                    # snapshot_every_samples 0: none


def test_a_resumed_run_keeps_one_snapshot_per_interval(runs, tmp_path):
    amp, _ = runs
    run = tmp_path / "run"
    (run / "latest").mkdir(parents=True)
    for name in ("policy.json", "policy.safetensors", "discriminator.safetensors", "optimizer.safetensors"):
        (run / "latest" / name).write_bytes((amp / "latest" / name).read_bytes())
    # Saves at these samples (a resumed run starts again from its last checkpoint: 200 twice).
    taken = [s for s in (32, 64, 96, 128, 192, 200, 200, 250, 260) if keep_snapshot(run, s, 64) is not None]
    assert taken == [64, 128, 192, 260]
    assert sorted(snapshots(run)) == taken and not (run / "snapshots" / "samples_000000064" /
                                                    "optimizer.safetensors").exists()
    assert keep_snapshot(run, 10 ** 6, 0) is None and sorted(snapshots(run)) == taken


def test_a_held_goal_is_not_replaced():
    """The navigate task keeps a goal it was told to hold past its resampling time (here
    0.1 s: a new goal every 3 steps for a world whose goal is not held)."""
    cfg = TrainConfig.load(CONFIGS / "navigate_amp.yaml", ("env.num_envs=2", "env.tasks=[{kind: navigate, "
                                                           "resample_s: [0.1, 0.1], fail_distance: 1.0e6}]"))
    env = ImitationEnv(cfg.env, nthread=1)
    try:
        env.reset()
        task = env.tasks[0]
        task.hold_goals(np.array([0]), np.array([[3.0, -4.0]]))
        seen = set()
        for _ in range(10):
            env.step(np.zeros((2, env.num_actions)), auto_reset=False)
            seen.add(tuple(task.goal[1]))
        np.testing.assert_array_equal(task.goal[0], [3.0, -4.0])
        assert len(seen) >= 3                                # world 1's goal: replaced as in training
    finally:
        env.close()


@pytest.fixture(scope="module")
def bench(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench_priors.json"
    args = [str(runs[0]), str(runs[1]), "--curve-goals", "3", "--final-goals", "3", "--worlds", "3", "--threads", "1",
            "--out", str(out)]
    assert bench_main(args) == 0
    return out, args


def _set_of(result):
    return [(g["distance_m"], g["bearing_deg"], g["start"], g["goal_xy"]) for g in result["goals"]]


def test_the_evaluation_set_is_the_same_for_two_policies_and_two_runs(runs, bench):
    amp, app = runs
    results = [json.loads(p.read_text())["result"]
               for p in [*amp.glob("snapshots/*/eval_navigate_close_3_seed0.json"),
                         amp / "latest" / "eval_navigate_close_3_seed0.json",
                         app / "latest" / "eval_navigate_close_3_seed0.json"]]
    assert len(results) == 4 and {r["kind"] for r in results} == {"amp", "app"}
    first = _set_of(results[0])
    assert all(_set_of(r) == first for r in results[1:])
    # Each goal where the set puts it: its distance and bearing from Bob's start, held there.
    for g in results[-1]["goals"]:
        yaw = np.radians(g["start_heading_deg"] + g["bearing_deg"])
        np.testing.assert_allclose(g["goal_xy"], np.array(g["start_xy"]) + g["distance_m"] *
                                   np.array([np.cos(yaw), np.sin(yaw)]), atol=2e-3)
        assert 2.0 <= g["distance_m"] <= 15.0
    tracks = [_Track(100, True)] * 4
    drawn = [g["distance_m"] for g in results[0]["goals"]]
    np.testing.assert_allclose(GoalSet.named("close", 3, seed=0).draw(tracks)["distance"], drawn, atol=1e-3)
    assert not np.allclose(GoalSet.named("close", 3, seed=1).draw(tracks)["distance"], drawn, atol=1e-3)


class _Track:
    def __init__(self, num_frames, loop):
        self.num_frames, self.loop = num_frames, loop


def test_the_set_is_drawn_from_its_seed_alone():
    tracks = [_Track(40, True), _Track(30, False)]
    a, b = GoalSet(goals=50, seed=3).draw(tracks), GoalSet(goals=50, seed=3).draw(tracks)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert (a["distance"] >= 2).all() and (a["distance"] <= 15).all() and np.ptp(a["bearing"]) > 5
    assert (a["frame"][a["skill"] == 1] < 29).all() and set(a["skill"].tolist()) == {0, 1}
    with pytest.raises(ValueError, match="goal set 'middle'"):
        GoalSet.named("middle")


def test_a_goal_under_bobs_feet_is_a_success_at_once(runs, tmp_path):
    out = tmp_path / "feet"
    assert eval_main([str(runs[0] / "latest"), "--distance", "0", "0", "--goals", "2", "--threads", "1",
                      "-o", str(out)]) == 0
    result = json.loads((out / "navigate_eval.json").read_text())
    assert [g["outcome"] for g in result["goals"]] == ["success", "success"]
    assert [g["time_s"] for g in result["goals"]] == [0.0, 0.0] and result["summary"]["success"]["rate"] == 1.0
    # Whether he stops there is judged over the 2 s after: his speed 1 s on, the radius held (or not).
    for g in result["goals"]:
        assert g["speed_after_m_s"] is not None and isinstance(g["stayed"], bool)
    assert result["summary"]["stop"]["successes"] == 2 and (out / "navigate_eval.png").stat().st_size > 10_000
    lo, hi = result["summary"]["success"]["wilson95"]
    assert 0.3 < lo < 0.4 and hi == 1.0                   # Wilson's interval of 2 of 2


def test_a_fall_is_counted(runs):
    result = evaluate_navigate(runs[0] / "latest", GoalSet("close", 4, (6.0, 6.0), 0), worlds=4, threads=1,
                               log=lambda m: None)
    falls = [g for g in result["goals"] if g["outcome"] == "fall"]
    assert falls, [g["outcome"] for g in result["goals"]]      # the untrained policy falls from a walk
    assert result["summary"]["fall"]["count"] == len(falls) and result["summary"]["success"]["count"] == 0
    for g in falls:
        assert 0 < g["time_s"] < g["time_limit_s"] and g["path_m"] > 0 and g["stayed"] is None


def test_bench_priors_on_two_tiny_runs_gives_a_table_with_both_methods_and_caches(runs, bench, capsys):
    out, args = bench
    result = json.loads(out.read_text())
    assert set(result["table"]) == {"amp", "app"} and result["missing"] == []
    amp, app = (next(r for r in result["runs"] if r["method"] == m) for m in ("amp", "app"))
    assert (amp["seed"], app["seed"]) == (1, 2)
    assert [p["samples"] for p in amp["curve"]] == [64, 128, 160] and [p["samples"] for p in app["curve"]] == [64]
    assert amp["final_checkpoint"].endswith("latest") and set(amp["final"]) == {"close", "far"}
    assert amp["convergence"]["reached"] is False and "best" in amp["convergence"]
    assert result["table"]["amp"]["original"] == {"iterations": 22500, "far": 0.85, "close": 0.9,
                                                  "samples": 22500 * 4096}
    assert result["table"]["amp"]["close_success"]["ci95"] is None       # one seed: no interval
    md = out.with_suffix(".md").read_text()
    assert "AMP (ours)" in md and "APP (ours)" in md and "one seed" in md and out.with_suffix(".png").exists()
    for folder in (runs[0] / "snapshots" / "samples_000000064", runs[0] / "latest"):
        assert (folder / "eval_navigate_close_3_seed0.json").exists()
    # Again: every evaluation comes from its cache; one cache removed: that one alone again.
    capsys.readouterr()
    assert bench_main(args) == 0
    assert "evaluations: 0 computed, 8 cached" in capsys.readouterr().out
    (runs[0] / "snapshots" / "samples_000000128" / "eval_navigate_close_3_seed0.json").unlink()
    assert bench_main(args) == 0
    assert "evaluations: 1 computed, 7 cached" in capsys.readouterr().out
    assert json.loads(out.read_text())["runs"] == result["runs"]


def test_bench_priors_refuses_a_folder_that_is_not_a_navigate_run(tmp_path, capsys):
    assert bench_main([str(tmp_path)]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    walk = Path(__file__).resolve().parents[1] / "policies"
    (tmp_path / "walk_run").mkdir()
    (tmp_path / "walk_run" / "latest").symlink_to(walk / "walk")
    assert bench_main([str(tmp_path / "walk_run")]) == 2
    assert "not an AMP or APP navigate run" in capsys.readouterr().err
