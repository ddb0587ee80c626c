"""The navigate app headless in lock-step (`./bob demo --app navigate`, short): a script
sends navigate goals in both frames (one under Bob's feet, one that times out, one
replaced by the next, one off the floor) and this test sends a NaN goal while one is
open; the bag is recorded, evaluated (each goal's outcome, time, path, falls) and drawn.

The policy is a navigate_amp checkpoint written by the trainer with no training: its
random weights hold Bob's stand pose, and he falls about 2.7 s in (a FALL that ends the
goal open then), to be put back on his feet 2 s later (the app's recover_after_fall). The test is about the plumbing,
not about walking."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from bob_interfaces.msg import BobState, TaskEvent, TaskGoal

from bob_description.ros.tf import stamp_to_sec
from bob_sim.apps import demo
from bob_sim.bags.bag import read_bag
from bob_sim.bags.bag_view import bag_frames
from bob_sim.envs.rotations import heading
from bob_sim.nodes import topics

ROOT = Path(__file__).resolve().parents[1]
DURATION = 6.0
SCRIPT = {"actions": [
    {"at": 0.2, "navigate": {"id": "feet", "frame": "bob", "position": [0.0, 0.0]}},
    {"at": 0.4, "navigate": {"id": "quick", "frame": "bob", "position": [3.0, 0.0], "timeout": 0.5}},
    {"at": 1.0, "navigate": {"id": "ahead", "frame": "bob", "position": [4.0, 1.0]}},
    {"at": 1.4, "navigate": {"id": "corner", "frame": "world", "position": [5.0, 5.0], "radius": 0.6}},
    {"at": 1.6, "navigate": {"id": "off_floor", "frame": "world", "position": [70.0, 0.0]}}]}


@pytest.fixture(scope="module")
def navigate_policy(tmp_path_factory):
    from bob_policy.training.train import main as train
    out = tmp_path_factory.mktemp("navigate_policy")
    assert train([str(ROOT / "src/bob_policy/config/train/navigate_amp.yaml"), "--max-samples", "0",
                  "--num-envs", "1", "--out", str(out)]) in (0, None)
    return out / "latest"


@pytest.fixture(scope="module")
def run(navigate_policy, tmp_path_factory):
    """The demo on a thread (its app, bag, report and video); this test node sends a NaN
    goal once the simulator watches `corner`."""
    import threading
    from conftest import TestNode
    root = tmp_path_factory.mktemp("navigate_demo")
    script = root / "script.yaml"
    script.write_text(yaml.safe_dump(SCRIPT))
    out = root / "run"
    ros = TestNode()
    states, sent = [], {}
    ros.node.create_subscription(BobState, topics.STATE.name, states.append, topics.qos(topics.STATE))
    pub = ros.node.create_publisher(TaskGoal, topics.TASK_GOAL.name, topics.qos(topics.TASK_GOAL))
    status = {}
    app = threading.Thread(target=lambda: status.update(code=demo.main([
        "--app", "navigate", "--policy", str(navigate_policy), "--script", str(script), "--duration", str(DURATION),
        "--out", str(out), "--fps", "10"])))
    app.start()
    try:
        assert ros.spin_until(lambda: any(s.goal_id == "corner" for s in states), 120), "no state named corner"
        nan = TaskGoal(id="nan", type=TaskGoal.NAVIGATE, radius=0.5)
        nan.position.x, nan.position.y = math.nan, 1.0
        nan.header.frame_id = "world"
        pub.publish(nan)
        sent["nan"] = stamp_to_sec(states[-1].header.stamp)
        app.join(180)
    finally:
        ros.close()
    assert status.get("code") == 0
    return out, sent


def _events(bag):
    return [(round(stamp_to_sec(m.header.stamp), 6), m) for _, _, _, m in read_bag(bag, [topics.EVENTS.name])]


def _by(events, kind, goal_id):
    return [(t, e) for t, e in events if e.type == kind and e.goal_id == goal_id]


def test_scripted_goals_give_their_events_in_the_bag(run):
    out, _ = run
    events = _events(out / "bag")
    states = {round(stamp_to_sec(m.header.stamp), 6): m for _, _, _, m in read_bag(out / "bag", [topics.STATE.name])}
    for goal in ("feet", "quick", "ahead", "corner"):
        assert len(_by(events, TaskEvent.GOAL_SET, goal)) == 1, goal
    # Under his feet: reached on the step it is set, not an error.
    (t_set, _), = _by(events, TaskEvent.GOAL_SET, "feet")
    (t_ok, ok), = _by(events, TaskEvent.SUCCESS, "feet")
    assert t_ok == t_set and ok.source == "bob_sim"
    # Its own time limit: 0.5 s (+ at most a step).
    (t_set, quick_set), = _by(events, TaskEvent.GOAL_SET, "quick")
    (t_out, _), = _by(events, TaskEvent.TIMEOUT, "quick")
    assert quick_set.value == pytest.approx(0.5) and 0.5 - 1e-6 <= t_out - t_set <= 0.5 + 1 / 30 + 1e-6
    # `bob` frame: 4 m ahead and 1 m to the left of the pelvis heading, on the ground.
    (t_ahead, ahead), = _by(events, TaskEvent.GOAL_SET, "ahead")
    bob = max((s for t, s in states.items() if t <= t_ahead + 1e-9), key=lambda s: stamp_to_sec(s.header.stamp))
    q, p = bob.root_pose.orientation, bob.root_pose.position
    yaw = float(heading(np.array([q.w, q.x, q.y, q.z])))
    want = (p.x + 4 * math.cos(yaw) - math.sin(yaw), p.y + 4 * math.sin(yaw) + math.cos(yaw))
    assert (ahead.position.x, ahead.position.y, ahead.position.z) == pytest.approx((*want, 0.0), abs=2e-2)
    # The time limit the issue states: distance / 0.7 m/s + 5 s.
    assert ahead.value == pytest.approx(math.hypot(4.0, 1.0) / 0.7 + 5.0, abs=0.1)
    # A new goal while one is open replaces it, with an event that says so.
    (t_repl, repl), = [(t, e) for t, e in _by(events, TaskEvent.FAILED, "ahead")]
    assert repl.detail.startswith("replaced by goal 'corner'") and t_repl == _by(events, TaskEvent.GOAL_SET,
                                                                                 "corner")[0][0]
    # The states name the goal the simulator watches.
    assert {s.goal_id for s in states.values()} >= {"", "quick", "ahead", "corner"}


def test_nan_and_out_of_reach_goals_are_rejected_and_the_open_goal_kept(run):
    out, sent = run
    events = _events(out / "bag")
    states = [(round(stamp_to_sec(m.header.stamp), 6), m.goal_id) for _, _, _, m in
              read_bag(out / "bag", [topics.STATE.name])]
    for goal_id, reason in (("nan", "NaN"), ("off_floor", "beyond the floor's edge")):
        (t, e), = _by(events, TaskEvent.REJECTED, goal_id)
        assert reason in e.detail and "goal 'corner' stays open" in e.detail, e.detail
        assert not _by(events, TaskEvent.GOAL_SET, goal_id)
        # `corner` open before and after the refusal: not replaced, not ended by it.
        assert [g for s, g in states if s <= t][-1] == "corner"
        assert [g for s, g in states if s > t][0] == "corner"
    assert not _by(events, TaskEvent.FAILED, "corner")
    assert sent["nan"] <= [t for t, _ in _by(events, TaskEvent.REJECTED, "nan")][0] + 1e-6


def test_a_fall_ends_the_open_goal_and_bob_is_put_back_on_his_feet(run):
    out, _ = run
    events = _events(out / "bag")
    (t_fall, fall), = [(t, e) for t, e in events if e.type == TaskEvent.FALL]
    assert fall.goal_id == "corner" and "goal 'corner' failed" in fall.detail
    (t_up, _), = [(t, e) for t, e in events if e.type == TaskEvent.RESPAWN]
    assert t_up - t_fall == pytest.approx(2.0, abs=1 / 30 + 1e-6)


def test_the_goal_is_a_marker_and_the_view_draws_it(run):
    out, _ = run
    shown = []
    for _, _, _, msg in read_bag(out / "bag", [topics.MARKERS.name]):
        shown += [(m.ns, m.type, m.action, round(m.pose.position.x, 3), round(m.pose.position.y, 3), m.scale.x)
                  for m in msg.markers if m.ns in ("target", "goal_pole")]
    assert ("target", 3, 0, 5.0, 5.0, pytest.approx(1.2)) in shown        # the disc: 2 x its 0.6 m radius
    assert any(m[:3] == ("goal_pole", 3, 0) and m[3:5] == (5.0, 5.0) for m in shown)
    _, frames = bag_frames(out / "bag", fps=10)
    drawn = [mks for _, _, mks in frames if any(k[0] == "target" for k in mks)]
    assert drawn and all(mk.type == 3 for mks in drawn for k, mk in mks.items() if k[0] == "target")
    assert (out / "view" / "run.mp4").stat().st_size > 0


def test_eval_bag_reports_each_goal(run):
    out, _ = run
    report = json.loads((out / "report.json").read_text())
    nav = report["navigate"]
    got = {g["id"]: g for g in nav["list"]}
    assert [g["id"] for g in nav["list"]] == ["feet", "quick", "ahead", "corner"]
    assert {k: g["outcome"] for k, g in got.items()} == {"feet": "success", "quick": "timeout", "ahead": "replaced",
                                                        "corner": "fall"}
    assert got["feet"]["time_s"] == 0.0 and got["quick"]["time_s"] == pytest.approx(0.5, abs=0.04)
    assert got["corner"]["falls"] == 1 and got["corner"]["radius"] == pytest.approx(0.6)
    assert got["ahead"]["frame"] == "bob" and got["ahead"]["sent"] == [4.0, 1.0]
    assert all(g["path_m"] >= 0 for g in nav["list"]) and got["corner"]["path_m"] > 0.05
    assert nav["judged"] == 3 and nav["success"] == 1 and nav["falls"] == 1
    assert {r["id"] for r in nav["rejected"]} == {"nan", "off_floor"}
    assert (out / "navigate.png").stat().st_size > 10_000
    from bob_sim.evaluation.timeline import navigate_lines
    lines = navigate_lines(nav)
    assert lines[1].split()[:5] == ["feet", "bob", "0.00", "5.00", "success"]
