"""A run's selections measured (bob_sim.evaluation.timeline: what `./bob eval-bag` reports for the
styles app and `./bob eval-styles` for a policy): settling, falls after a change,
per-skill error from 1 s after each change, per ordered pair. ROS-free, synthetic runs."""
import numpy as np
import pytest

from bob_sim.evaluation.timeline import (Segment, Selection, SwitchRule, measure_selections, selections_from_segments,
                              settle_time, styles_summary)

DT = 1.0 / 30.0
RULE = SwitchRule()


def _series(seconds: float, f):
    t = np.arange(1, int(round(seconds / DT)) + 1) * DT
    return t, np.array([f(x) for x in t])


def test_the_error_settles_where_it_stays_near_its_steady_level():
    # 12 cm at the change, down to 2 cm by 0.6 s, then steady: settled at ~0.55 s, where it
    # falls within max(1 cm, 0.5 x 2 cm) of its level.
    t, e = _series(3.0, lambda x: max(2.0, 12.0 - 10.0 * x / 0.6))
    assert settle_time(t, e, 0.0, 3.0, RULE) == pytest.approx(0.5667, abs=DT)
    # Steady from the start: 0.
    assert settle_time(t, np.full_like(t, 3.0), 0.0, 3.0, RULE) == 0.0
    # A bump at 1.5-1.8 s: settled only after it.
    bumped = np.where((t > 1.5) & (t < 1.8), 9.0, 3.0)
    assert settle_time(t, bumped, 0.0, 3.0, RULE) == pytest.approx(1.8, abs=DT)
    # Held too short to tell (under 2 x steady_s): None.
    assert settle_time(t, e, 0.0, 1.5, RULE) is None


def test_selections_are_measured_from_one_second_after_their_start_and_a_fall_is_the_change_s():
    t, flat = _series(8.0, lambda x: 1.0)
    err = np.where(t < 3.0, 1.0, np.where(t < 3.8, 20.0, 4.0))       # zombie: 20 cm for 0.8 s
    err = np.where(t >= 6.0, 50.0, err)                              # stealthy: falling
    sels = [Selection("walk", 0.0, 3.0), Selection("zombie", 3.0, 6.0, "walk"),
            Selection("stealthy", 6.0, 8.0, "zombie")]
    rows = measure_selections(sels, t, {"global": err * 2, "root_relative": err}, falls_at=[7.2])
    walk, zombie, stealthy = rows
    assert walk["error_cm"]["root_relative"] == pytest.approx(1.0) and not walk["fell"]
    # From 1 s after the change: the first second's 20 cm is not the skill's.
    assert zombie["error_cm"] == pytest.approx({"global": 8.0, "root_relative": 4.0})
    assert zombie["settle_s"] == pytest.approx(0.8, abs=DT)
    assert stealthy["fell"] and stealthy["fell_after_s"] == pytest.approx(1.2) and stealthy["settle_s"] is None
    s = styles_summary(rows, ["walk", "zombie", "stealthy"], RULE)
    assert s["switches"]["changes"] == 2 and s["switches"]["falls_within_window"] == 1
    assert s["switches"]["fall_rate"] == 0.5 and s["switches"]["settled_within_1s"] == 0.5
    assert s["pairs"]["zombie->stealthy"]["falls_within_window"] == 1 and s["pairs"]["walk->zombie"]["changes"] == 1
    assert "stealthy->walk" in s["pairs_missing"] and len(s["pairs"]) == 6
    assert s["per_skill"]["stealthy"]["survival"] == 0.0 and s["per_skill"]["walk"]["survival"] == 1.0
    # A fall later than the window after its change is not the change's.
    late = measure_selections([Selection("zombie", 0.0, 8.0, "walk")], t, {"global": flat, "root_relative": flat},
                              falls_at=[2.5])
    assert styles_summary(late, ["walk", "zombie"], RULE)["switches"]["falls_within_window"] == 0
    # An error that never settles (Bob drifting off the clip to the end) is a change not settled;
    # one held under 2 s cannot be told.
    drifting = measure_selections([Selection("zombie", 0.0, 4.0, "walk"), Selection("walk", 4.0, 5.0, "zombie")], t,
                                  {"global": np.exp(2 * t), "root_relative": np.exp(2 * t)}, falls_at=[])
    assert [(m["settle_s"], m["settled"]) for m in drifting] == [(None, False), (None, None)]
    sw = styles_summary(drifting, ["walk", "zombie"], RULE)["switches"]
    assert sw["never_settled"] == 1 and sw["settled_within_1s"] == 0.0 and sw["settle_s"] is None


def test_a_recovery_or_a_new_episode_is_not_a_change():
    segs = [Segment("walk", 0.0, 2.0), Segment("zombie", 2.0, 4.0), Segment("walk", 6.0, 6.0),    # recovery,
            Segment("zombie", 6.0, 9.0), Segment("stealthy", 9.0, 10.0), Segment("walk", 10.0, 12.0)]  # left at once
    sels = selections_from_segments(segs, restarts=[6.0, 10.0])
    assert [(s.skill, s.previous) for s in sels] == [("walk", None), ("zombie", "walk"), ("zombie", None),
                                                     ("stealthy", "zombie"), ("walk", None)]
