"""The quality gate: a clip past a threshold is refused with one line naming the
number, nothing written; --write-poor writes it marked poor; thresholds are
options, and every shipped take passes them (test_retarget.py)."""
from __future__ import annotations

import pytest

from bob_retarget.cli.retarget_cli import main as cli_main
from bob_retarget.clip import load_clip
from bob_retarget.data import bvh_path
from bob_retarget.nodes.retarget_node import retarget_request
from bob_retarget.pipeline.bvh import read_bvh
from bob_retarget.pipeline.gate import QualityRefused, enforce, verdict
from bob_retarget.pipeline.retarget import load_options

import rigs

SUMMARY = {"ee_error_mean_cm": 27.31, "ee_error_max_cm": 90.2, "orientation_error_mean_deg": 65.0,
           "euler_flips_left": 40, "stance_float_max_cm": 0.4, "penetration_cm": 0.0}


def test_verdict_names_each_failing_number_and_its_limit():
    gate = verdict(SUMMARY, load_options()["gate"])
    assert not gate["passed"]
    texts = [f["text"] for f in gate["failures"]]
    assert texts == ["end-effector error 27.31 cm mean > 6 (gate.ee_error_mean_cm)",
                     "end-effector error 90.2 cm max > 20 (gate.ee_error_max_cm)",
                     "orientation error 65 deg mean > 10 (gate.orientation_error_mean_deg)",
                     "Euler flips left 40 > 0 (gate.euler_flips_left)"]
    off = verdict(SUMMARY, {**load_options()["gate"], "ee_error_mean_cm": None, "ee_error_max_cm": None,
                            "orientation_error_mean_deg": None, "euler_flips_left": 40})
    assert off["passed"], "null switches a check off; a value at the limit passes"
    with pytest.raises(ValueError, match="unknown thresholds"):
        verdict(SUMMARY, {"ee_mean": 3.0})
    report = {"gate": gate}
    with pytest.raises(QualityRefused) as err:
        enforce(report)
    assert "\n" not in str(err.value) and "27.31 cm mean" in str(err.value)
    assert enforce(report, write_poor=True) == "; ".join(texts) and report["gate"]["poor"]


@pytest.fixture(scope="module")
def nonsense(tmp_path_factory):
    path = tmp_path_factory.mktemp("gate") / "turned_legs.bvh"
    path.write_text(rigs.rig_text(rigs.turned_legs(read_bvh(bvh_path("cmu_walk_02_01")))))
    return path


def test_a_clip_past_the_gate_is_refused_in_one_line_and_nothing_is_written(nonsense, tmp_path, capsys):
    out = tmp_path / "out" / "legs.clip.npz"
    assert cli_main([str(nonsense), "-o", str(out), "--no-plot"]) == 1
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and "REFUSED by the quality gate" in err[0], err
    assert "end-effector error" in err[0] and "cm max > 20 (gate.ee_error_max_cm)" in err[0]
    assert not out.exists() and not out.parent.exists()
    # The refusal is the gate's: with its checks off the same file is written.
    off = ["--set", "gate.ee_error_max_cm=null", "--set", "gate.euler_flips_left=null",
           "--set", "gate.ee_error_mean_cm=null", "--set", "gate.orientation_error_mean_deg=null"]
    assert cli_main([str(nonsense), "-o", str(out), "--no-plot", *off]) == 0
    assert load_clip(out).quality["gate"]["passed"]


def test_write_poor_writes_it_marked_poor(nonsense, tmp_path, capsys):
    out = tmp_path / "legs.clip.npz"
    assert cli_main([str(nonsense), "-o", str(out), "--no-plot", "--write-poor"]) == 1
    gate = load_clip(out).quality["gate"]
    assert not gate["passed"] and gate["poor"] and gate["failures"]
    assert "POOR" in capsys.readouterr().err
    # The service's core: refused without the flag (nothing written), written as poor with it.
    again = tmp_path / "service.clip.npz"
    with pytest.raises(QualityRefused, match="cm max > 20"):
        retarget_request(str(nonsense), str(again), "", 30.0, tmp_path)
    assert not again.exists()
    clip, path, report, poor = retarget_request(str(nonsense), str(again), "", 30.0, tmp_path, write_poor=True)
    assert path == again and report["gate"]["poor"] and "cm max > 20" in poor


def test_a_good_take_passes_and_is_written(tmp_path):
    out = tmp_path / "run.clip.npz"
    assert cli_main([str(bvh_path("mass_run_cycle")), "-o", str(out), "--no-plot"]) == 0
    gate = load_clip(out).quality["gate"]
    assert gate["passed"] and not gate["poor"]
