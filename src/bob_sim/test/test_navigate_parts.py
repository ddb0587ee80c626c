"""The navigate app's ROS-free parts in bob_sim: the goal rules (bob_sim.core.navigation),
goals placed and judged by the simulator's monitor (bob_sim.core.tasks), `navigate` script
actions (bob_sim.core.script) and each goal's outcome from a run's events (bob_sim.evaluation.timeline)."""
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.navigation import NavigateRules, goal_in_world, reach_problem
from bob_sim.core.script import NavigateSpec, Script, ScriptError, scripts_dir
from bob_sim.core.simulator import BobSimulator
from bob_sim.core.tasks import REPLACED, Event, EventType, Goal, GoalError, GoalType, place_navigate
from bob_sim.core.world import StrikeConfig
from bob_sim.envs.rotations import yaw_quat
from bob_sim.evaluation.timeline import EventRecord, navigate_goals, navigate_lines, navigate_summary


def test_the_rules_time_limit_frames_and_reach():
    rules = NavigateRules()
    assert rules.time_limit(7.0) == pytest.approx(15.0)          # 7 m / 0.7 m/s + 5 s
    assert rules.radius == 0.5
    # `bob`: x forward, y left of the pelvis heading, from the pelvis, on the ground.
    facing_y = yaw_quat(np.array(math.pi / 2))
    np.testing.assert_allclose(goal_in_world("bob", (2.0, 1.0), (1.0, 1.0, 0.9), facing_y), [0.0, 3.0, 0.0],
                               atol=1e-12)
    np.testing.assert_allclose(goal_in_world("world", (2.0, 1.0), (1.0, 1.0, 0.9), facing_y), [2.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="frame 'reference'"):
        goal_in_world("reference", (0.0, 0.0), (0, 0, 0), (1, 0, 0, 0))
    assert "beyond the floor's edge" in reach_problem((61.0, 0.0), (0, 0, 0), 60.0, 50.0)
    assert "more than 50 m" in reach_problem((40.0, 40.0), (-20.0, 0.0, 0.9), 60.0, 50.0)
    assert reach_problem((30.0, -20.0), (0.0, 0.0, 0.9), 60.0, 50.0) == ""


def _navigate(position, frame="world", radius=0.5, timeout=0.0, goal_id="g"):
    return Goal.checked(GoalType.NAVIGATE, (*position, 0.0), radius, "", 0.0, timeout, goal_id, StrikeConfig(),
                        frame=frame)


def test_a_goal_is_placed_when_it_takes_effect_with_its_time_limit():
    bob, facing_y = np.array([1.0, 1.0, 0.9]), yaw_quat(np.array(math.pi / 2))
    g = place_navigate(_navigate((3.0, 4.0), "bob"), bob, facing_y, NavigateRules(), 60.0)
    np.testing.assert_allclose(g.position, [-3.0, 4.0, 0.0], atol=1e-12)
    assert g.frame == "world" and g.timeout == pytest.approx(5.0 / 0.7 + 5.0)
    assert place_navigate(_navigate((3.0, 4.0), timeout=8.0), bob, facing_y, NavigateRules(), 60.0).timeout == 8.0
    with pytest.raises(GoalError, match="unreachable: beyond the floor"):
        place_navigate(_navigate((0.0, 59.5), "bob"), bob, yaw_quat(np.array(0.0)), NavigateRules(), 60.0)
    with pytest.raises(GoalError, match="more than 20 m"):
        place_navigate(_navigate((25.0, 0.0)), bob, facing_y, NavigateRules(max_distance=20.0), 60.0)
    # A message's frame: `bob` is for navigate and strike goals; NaN is refused as for every goal.
    with pytest.raises(GoalError, match="frame 'bob' is not 'world'"):
        Goal.checked(GoalType.REACH, (0.5, 0, 1.3), 0.2, "right_foot", 0, 0, "k", StrikeConfig(), frame="bob")
    with pytest.raises(GoalError, match=r"frame 'pelvis' is not one of \['world', 'bob', 'reference'\]"):
        Goal.checked(GoalType.STRIKE, (0.5, 0, 1.3), 0.2, "right_foot", 0, 0, "k", StrikeConfig(), frame="pelvis")
    with pytest.raises(GoalError, match="frame 'pelvis'"):
        _navigate((1.0, 0.0), "pelvis")
    with pytest.raises(GoalError, match="NaN"):
        _navigate((math.nan, 0.0))


def test_the_monitor_judges_success_at_once_falls_and_replacements():
    sim = BobSimulator(root_mode="free", reference=load_clip(resolve_clip("bvh/fair_stand_wave_idle")))
    sim.reset("clip")
    s = sim.state()
    rules = NavigateRules()
    under = place_navigate(_navigate((0.0, 0.0), "bob", goal_id="feet"), s.root_pos, s.root_quat, rules, 60.0)
    sim.set_goal(under)
    events = sim.goals.navigate_started(sim.data, sim.time)
    assert [(e.type, e.goal_id) for e in events] == [(EventType.SUCCESS, "feet")] and sim.goals.goal is None
    ahead = place_navigate(_navigate((3.0, 0.0), "bob", goal_id="ahead"), s.root_pos, s.root_quat, rules, 60.0)
    sim.set_goal(ahead)
    assert sim.goals.navigate_started(sim.data, sim.time) == []           # 3 m away: open
    assert sim.goals.update(sim.data, sim.time + ahead.timeout - 0.01) == []
    # A goal that takes its place ends it, saying so ...
    other = _navigate((1.0, 1.0), goal_id="other")
    ended = sim.goals.replaced_by(other, sim.time + 1.0)
    assert [(e.type, e.goal_id) for e in ended] == [(EventType.FAILED, "ahead")]
    assert ended[0].detail.startswith(REPLACED) and "'other'" in ended[0].detail
    # ... and a fall ends an open one, the FALL naming it; without one a FALL is Bob's alone.
    fall = Event(EventType.FALL, "a body other than the feet touched the floor")
    assert sim.goals.fell(fall).goal_id == "ahead" and sim.goals.goal is None
    assert sim.goals.fell(fall) == fall and sim.goals.replaced_by(other, 0.0) == []
    sim.set_goal(ahead)
    (timeout,) = sim.goals.update(sim.data, sim.time + ahead.timeout)
    assert timeout.type == EventType.TIMEOUT and timeout.goal_id == "ahead"


def test_navigate_script_actions_and_their_defaults():
    script = Script.from_dict({"actions": [
        {"at": 2.0, "navigate": {"id": "g1", "frame": "bob", "position": [8.0, -3.0], "radius": 0.5, "timeout": 20}},
        {"at": 1.0, "navigate": {"position": [1, 2]}}]})
    first, second = script.actions
    assert first.kind == "navigate" and first.navigate == NavigateSpec("goal@1", (1.0, 2.0), "world", 0.5, 0.0)
    assert second.navigate == NavigateSpec("g1", (8.0, -3.0), "bob", 0.5, 20.0)
    assert "navigate g1" in second.describe()
    assert [a.navigate.id for _, a in script.due(2.0)] == ["goal@1", "g1"]
    shipped = Script.load(str(scripts_dir() / "navigate_demo.yaml"))
    assert len({a.navigate.id for a in shipped.actions}) == len(shipped.actions) == 5


@pytest.mark.parametrize("navigate, message", [
    ({"position": [1, 2], "speed": 1.0}, "unknown keys ['speed']"),
    ({"position": [1, 2], "frame": "reference"}, "frame 'reference' is not one of ['world', 'bob']"),
    ({"position": [1, 2, 0]}, "position must be [x, y]"),
    ({"position": "ahead"}, "position must be [x, y]"),
    ({"position": [".nan", 2]}, "position must be finite"),
    ({"position": [1, 2], "radius": 0}, "radius must be > 0"),
    ({"position": [1, 2], "timeout": -1}, "timeout must be >= 0"),
    ({"position": [1, 2], "id": False}, "id must be a name"),
    ("somewhere", "expected a mapping"),
])
def test_a_bad_navigate_action_is_refused_at_load_with_the_reason(navigate, message, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"actions": [{"at": 1.0, "navigate": navigate}]}).replace("'.nan'", ".nan"))
    with pytest.raises(ScriptError, match="action 0: navigate") as err:
        Script.load(str(path))
    assert message in str(err.value)


def test_a_navigate_id_used_twice_is_refused():
    with pytest.raises(ScriptError, match=r"ids \['g'\] are used more than once"):
        Script.from_dict({"actions": [{"at": 1.0, "navigate": {"id": "g", "position": [1, 0]}},
                                      {"at": 2.0, "navigate": {"id": "g", "position": [2, 0]}}]})


def test_each_goal_outcome_time_and_path_from_the_run_events():
    set_ = EventType.GOAL_SET
    events = [EventRecord(0.2, set_, "bob_sim", "feet", "navigate", 5.0, (0.0, 0.0, 0.0)),
              EventRecord(0.2, EventType.SUCCESS, "bob_sim", "feet", "reached", 0.0),
              EventRecord(1.0, set_, "bob_sim", "walk", "navigate", 9.3, (3.0, 0.0, 0.0)),
              EventRecord(4.0, EventType.SUCCESS, "bob_sim", "walk", "reached", 3.0),
              EventRecord(5.0, set_, "bob_sim", "far", "navigate", 20.0, (0.0, 12.0, 0.0)),
              EventRecord(6.0, EventType.FAILED, "bob_sim", "far", f"{REPLACED} by goal 'next'"),
              EventRecord(6.0, set_, "bob_sim", "next", "navigate", 9.0, (-3.0, 0.0, 0.0)),
              EventRecord(7.0, EventType.FALL, "bob_sim", "next", "fell"),
              EventRecord(8.0, set_, "bob_sim", "last", "navigate", 9.0, (30.0, 0.0, 0.0)),
              EventRecord(8.0, set_, "bob_sim", "k1", "strike", 0.0, (0.5, 0.0, 1.3))]   # not a navigate goal
    # Bob walks 3 m along x from t = 1 to 4, then stands.
    path = [(t, min(max(t - 1.0, 0.0), 3.0), 0.0) for t in np.arange(0.0, 9.01, 0.5)]
    goals = navigate_goals(events, path, end=9.0, sent={"walk": ("bob", (3.0, 0.0), 0.5)})
    assert [(g.id, g.outcome) for g in goals] == [("feet", "success"), ("walk", "success"), ("far", REPLACED),
                                                  ("next", "fall"), ("last", "open")]
    walk = goals[1]
    assert walk.frame == "bob" and walk.time_s == pytest.approx(3.0) and walk.path_m == pytest.approx(3.0)
    assert walk.distance_m == pytest.approx(3.0) and walk.final_distance_m == pytest.approx(0.0)
    assert goals[3].falls == 1 and goals[0].time_s == 0.0
    summary = navigate_summary(goals, [{"id": "nan", "reason": "goal has a NaN"}])
    # Judged: success, success, fall; the replaced ones were not the policy's to end.
    assert summary["judged"] == 3 and summary["success"] == 2 and summary["falls"] == 1
    assert summary["outcomes"]["replaced"] == 1 and summary["outcomes"]["open"] == 1
    assert summary["bands"]["close"]["goals"] == 4 and summary["bands"]["far"]["goals"] == 1
    assert goals[4].ended_at is None and goals[4].time_s == pytest.approx(1.0)
    lines = navigate_lines(summary)
    assert len(lines) == 1 + 5 + 1 + 1 and lines[2].split()[:5] == ["walk", "bob", "3.00", "9.30", "success"]


def test_the_launch_file_runs_the_app_definition():
    from bob_sim.apps.definitions import APPS
    launch = Path(__file__).resolve().parents[1] / "launch" / "app_navigate.launch.py"
    assert 'launch_description(APPS["navigate"])' in launch.read_text() and "navigate" in APPS


@pytest.mark.parametrize("app,args,message", [
    ("navigate", {"recover_after_fall": "soon"}, "recover_after_fall:=soon: a number of seconds >= 0"),
    ("navigate", {"max_goal_distance": "0"}, "max_goal_distance:=0: a number of metres > 0"),
    ("navigate", {"max_goal_distance": "inf"}, "max_goal_distance:=inf: a number of metres > 0"),
    ("styles", {"recover_after_fall": "-1"}, "recover_after_fall:=-1: a number of seconds >= 0"),
    ("styles", {"recover_after_fall": "nan"}, "recover_after_fall:=nan: a number of seconds >= 0"),
])
def test_an_app_refuses_a_number_argument_that_is_not_one_before_any_node_starts(app, args, message):
    from bob_sim.apps.definitions import APPS
    with pytest.raises(ValueError, match=re.escape(message)):
        APPS[app].nodes(args)
