"""The strike app's ROS-free parts in bob_sim: placements, strike points, scripts, the
run timeline, and the refilled TF tree."""
import math

import numpy as np
import pytest

from bob_description.model import load_bob
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.placement import Placement
from bob_sim.core.script import Script, ScriptError, StrikeSpec, target_position
from bob_sim.core.simulator import BobSimulator
from bob_sim.core.strike_points import next_strike, strike_frame
from bob_sim.core.tasks import EventType, Goal, GoalType, place_strike
from bob_sim.core.world import StrikeConfig
from bob_sim.envs.reference import ReferenceTrack
from bob_sim.envs.rotations import heading
from bob_sim.evaluation.timeline import EventRecord, ReferenceRecord, skill_segments, strike_attempts, strike_summary


@pytest.fixture(scope="module")
def spinkick():
    model, layout, _ = load_bob()
    return ReferenceTrack.build(load_clip(resolve_clip("deepmimic/spinkick"), layout), model, layout, 1 / 30), layout


def test_a_placement_maps_a_clip_pose_onto_bob_and_back():
    rng = np.random.default_rng(1)
    clip_pos, bob_pos = rng.normal(size=3), rng.normal(size=3)
    clip_q, bob_q = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
    p = Placement.aligning(clip_pos, clip_q, bob_pos, bob_q, clip_time=0.7, start=3.0)
    placed = p.point_to_world(clip_pos)
    assert np.allclose(placed[:2], bob_pos[:2]) and placed[2] == pytest.approx(clip_pos[2])   # heights kept
    assert math.remainder(heading(p.quat_to_world(clip_q)) - heading(bob_q), 2 * math.pi) == pytest.approx(0, abs=1e-9)
    assert p.clip_time_at(3.5) == pytest.approx(1.2)
    back = p.inverse()
    assert np.allclose(back.point_to_world(placed), clip_pos) and back.clip_time_at(1.2) == pytest.approx(3.5)


def test_the_simulator_carries_the_root_on_a_placed_reference():
    walk = load_clip(resolve_clip("walk"))
    sim = BobSimulator(root_mode="reference", reference=walk)
    sim.reset("clip")
    p = Placement(clip_time=0.4, start=0.0, yaw=math.pi / 2, offset=np.array([3.0, 1.0, 0.0]))
    sim.set_reference(walk, p)
    sim.step(sim.reference_pose().joint_pos)
    pose = sim.reference_pose()
    clip_pose = sim.reference.sample(0.4 + sim.time)
    assert np.allclose(pose.root_pos, p.point_to_world(clip_pose.root_pos))
    assert np.allclose(sim.state().root_pos, pose.root_pos, atol=1e-6)
    with pytest.raises(ValueError, match="needs a reference clip"):
        sim.set_reference(None)
    sim.reset("clip")                                  # a new episode: the clip's own frame again
    assert sim.placement.unmoved and sim.placement.clip_time_at(1.0) == 1.0


def test_the_next_strike_is_where_the_placed_reference_kicks(spinkick):
    track, layout = spinkick
    foot = layout.body_names.index("right_foot")
    k = strike_frame(track, foot)
    assert 18 <= k <= 26                                 # the spinkick's kick, not its landing
    p = Placement(0.0, 10.0, 0.5, np.array([1.0, 2.0, 0.0]))
    when, pos = next_strike(track, p, foot, now=10.0)
    assert when == pytest.approx(10.0 + k / 30) and np.allclose(pos, p.point_to_world(track.body_pos[k, foot]))
    when2, pos2 = next_strike(track, p, foot, now=10.0, lead=when - 10.0 + 0.01)   # that one is too close now
    assert when2 == pytest.approx(when + track.num_frames / 30)
    assert np.allclose(pos2, p.point_to_world(track.body_pos[k, foot] + track.cycle_offset))


SCRIPT = {"actions": [
    {"at": 2.0, "strike": {"id": "k1", "limb": "right_foot", "frame": "reference", "skill": "spinkick",
                           "lead": 0.3}},
    {"at": 1.0, "select": "spinkick"},
    {"at": 3.0, "select": {"one_hot": [0, 1]}},
    {"at": 4.0, "strike": {"id": "k2", "limb": "right_foot", "frame": "bob", "position": [0.6, 0.0, 1.35]}},
    {"at": 5.0, "clear": True}]}


def test_a_script_sends_each_action_once_in_time_order_and_waits_for_its_skill():
    s = Script.from_dict(SCRIPT)
    assert s.due(0.5) == []
    assert [a.describe() for _, a in s.due(1.0)] == ["select {'name': 'spinkick'}"]
    s.mark_sent(0)
    assert [a.kind for _, a in s.due(3.0, skill="walk")] == ["select"]           # k1 waits for spinkick
    assert [a.kind for _, a in s.due(3.0, skill="spinkick")] == ["strike", "select"]
    for n, _ in s.due(9.0, skill="spinkick"):
        s.mark_sent(n)
    assert s.done


@pytest.mark.parametrize("action, message", [
    ({"select": "walk"}, "needs `at`"),
    ({"at": 1, "select": "walk", "clear": True}, "exactly one"),
    ({"at": "soon", "select": "walk"}, "must be a number"),
    ({"at": 1, "select": {"colour": 1}}, "select is a skill name"),
    ({"at": 1, "strike": {"limb": "right_foot", "frame": "moon"}}, "frame 'moon'"),
    ({"at": 1, "strike": {"limb": "right_foot", "position": [1, 2]}}, r"\[x, y, z\]"),
    ({"at": 1, "strike": {"limb": "right_foot", "radius": float("nan")}}, "finite"),
    ({"at": 1, "strike": {"limb": "right_foot", "speed": 3}}, "unknown keys")])
def test_a_bad_script_says_which_action_and_why(action, message):
    with pytest.raises(ScriptError, match=message):
        Script.from_dict({"actions": [action]})


def test_the_shipped_demo_script_loads():
    s = Script.load("strike_demo")
    assert len(s.actions) >= 8 and {a.kind for a in s.actions} == {"select", "strike"}
    with pytest.raises(ScriptError, match="no script"):
        Script.load("no_such_script")


def test_targets_in_each_frame():
    world = StrikeSpec("w", "right_foot", "world", (1.0, 2.0, 1.3))
    pos, at = target_position(world, 2.0)
    assert np.allclose(pos, (1.0, 2.0, 1.3)) and at == 2.0
    bob = StrikeSpec("b", "right_foot", "bob", (0.6, 0.0, 1.35))
    half_turn = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))          # facing +y
    assert np.allclose(target_position(bob, 0.0, (1.0, 1.0, 0.9), half_turn)[0], (1.0, 1.6, 1.35))
    ref = StrikeSpec("r", "right_foot", "reference", (0.0, 0.0, 0.1), lead=0.3)
    strike_in = lambda seconds: (lambda limb, now, lead: (now + seconds, np.array([2.0, 0.0, 1.2])))  # noqa: E731
    pos, at = target_position(ref, 5.0, strike=strike_in(0.8))
    assert np.allclose(pos, (2.0, 0.0, 1.3)) and at == pytest.approx(5.5)         # in effect 0.3 s before
    assert target_position(ref, 5.0, strike=strike_in(0.25))[1] == 5.0
    with pytest.raises(ScriptError, match="no strike"):
        target_position(ref, 5.0, strike=lambda *a: None)


def test_a_strike_goal_in_the_bob_frame_is_placed_as_a_scripts_bob_target_when_it_takes_effect():
    root, facing_y = (1.0, 1.0, 0.9), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
    goal = lambda frame: Goal.checked(GoalType.STRIKE, (0.6, 0.2, 1.35), 0.2, "right_hand", 0, 0, "p",  # noqa: E731
                                      StrikeConfig(), frame=frame)
    placed = place_strike(goal("bob"), root, facing_y)
    assert placed.frame == "world" and np.allclose(placed.position, (0.8, 1.6, 1.35))
    spec = StrikeSpec("p", "right_hand", "bob", (0.6, 0.2, 1.35))
    assert np.allclose(placed.position, target_position(spec, 0.0, root, facing_y)[0], atol=1e-12)
    for frame in ("world", "reference"):            # world coordinates already
        assert np.array_equal(place_strike(goal(frame), root, facing_y).position, (0.6, 0.2, 1.35))


def _events(*rows):
    return [EventRecord(t, int(kind), "bob_sim" if kind != EventType.SKILL_CHANGED else "bob_policy", gid, detail,
                        value) for t, kind, gid, detail, value in rows]


def test_the_timeline_and_strike_attempts_of_a_run():
    E = EventType
    events = _events((0.0, E.SKILL_CHANGED, "", "walk", 0), (1.0, E.SKILL_CHANGED, "", "spinkick", 0),
                     (1.5, E.GOAL_SET, "k1", "strike", 0), (1.8, E.HIT, "k1", "right_foot hit", 2.5),
                     (2.5, E.SKILL_CHANGED, "", "walk", 0), (3.0, E.GOAL_SET, "k2", "strike", 0),
                     (4.0, E.GOAL_SET, "k3", "strike", 0), (4.2, E.FAILED, "k3", "torso touched", 0),
                     (5.0, E.GOAL_SET, "k4", "strike", 0), (6.0, E.TIMEOUT, "k4", "", 0),
                     (7.0, E.GOAL_SET, "n1", "navigate", 0), (8.0, E.GOAL_SET, "k5", "strike", 0),
                     (8.5, E.FALL, "", "", 0))
    refs = [ReferenceRecord(1.0, "spinkick", "clip_tracking:deepmimic/spinkick", True, "deepmimic/spinkick")]
    segments = skill_segments(events, refs, end=9.0)
    assert [(s.skill, s.start, s.end, s.stand_in) for s in segments] == [
        ("walk", 0.0, 1.0, False), ("spinkick", 1.0, 2.5, True), ("walk", 2.5, 9.0, False)]
    attempts = strike_attempts(events, segments, {"k1": ("right_foot", (1.0, 0.0, 1.3))})
    assert [(a.id, a.outcome) for a in attempts] == [("k1", "hit"), ("k2", "replaced"), ("k3", "failed"),
                                                     ("k4", "timeout"), ("k5", "open")]
    hit = attempts[0]
    assert hit.time_to_hit == pytest.approx(0.3) and hit.skill == "spinkick" and hit.stand_in and hit.limb == "right_foot"
    summary = strike_summary(attempts)
    assert summary["attempts"] == 5 and summary["hits"] == 1 and summary["hit_rate"] == pytest.approx(0.2)
    assert summary["time_to_hit_s"]["mean"] == pytest.approx(0.3) and summary["hits_by_stand_ins"] == 1


def test_the_refilled_tf_tree_is_robot_state_publishers():
    from bob_description.kinematics import UrdfKinematics
    from bob_description.model import default_urdf_path
    from bob_description.ros.tf import TfTree, quat_to_matrix, stamp

    kin = UrdfKinematics(default_urdf_path().read_text())
    rng = np.random.default_rng(2)
    q, root_q = rng.uniform(-1, 1, len(kin.movable)), rng.normal(size=4)
    root_q /= np.linalg.norm(root_q)
    root = np.eye(4)
    root[:3, 3], root[:3, :3] = (0.1, 0.2, 0.9), quat_to_matrix(root_q)
    expected = [("world", kin.root, root)] + kin.joint_transforms(dict(zip(kin.movable, q)))
    tree = TfTree(kin, kin.movable, "reference/")
    for _ in range(2):                                   # refilled, not rebuilt
        edges = tree.edges((0.1, 0.2, 0.9), root_q, q, stamp(1.5))
    assert len(edges) == len(expected)
    for msg, (parent, child, mat) in zip(edges, expected):
        t, r = msg.transform.translation, msg.transform.rotation
        got = np.eye(4)
        got[:3, 3], got[:3, :3] = (t.x, t.y, t.z), quat_to_matrix((r.w, r.x, r.y, r.z))
        assert msg.child_frame_id == "reference/" + child and np.allclose(got, mat, atol=1e-12)
        assert msg.header.frame_id == ("world" if parent == "world" else "reference/" + parent)
        assert msg.header.stamp.sec == 1 and msg.header.stamp.nanosec == 500_000_000


def test_placing_bob_on_the_reference_mid_run_hands_over_to_full_physics():
    walk = load_clip(resolve_clip("walk"))
    sim = BobSimulator(root_mode="fixed", reference=walk)
    sim.reset("default")
    sim.set_reference(walk, Placement(0.5, 0.0, 1.0, np.array([2.0, 0.0, 0.0])))
    for _ in range(10):
        sim.step(np.zeros(sim.num_joints))
    sim.set_root_mode("free")
    sim.place_on_reference()
    s, ref = sim.state(), sim.reference_pose()
    assert np.allclose(s.root_pos, ref.root_pos) and np.allclose(s.joint_pos, ref.joint_pos)
    assert np.allclose(s.root_lin_vel, ref.root_lin_vel) and np.allclose(s.joint_vel, ref.joint_vel)


def test_the_clip_alone_is_judged_by_the_strike_rule():
    from bob_sim.envs.imitation import ImitationConfig
    from bob_sim.envs.strike_reference import OUTCOMES, reference_outcomes

    def outcomes(clip, **strike):
        cfg = ImitationConfig.from_dict({"clip": clip, "strike": {"bearing": 2.70, **strike}})
        return reference_outcomes(cfg, targets=60, seed=1)

    # On the pelvis's own spot at the strike: the pelvis touches it first, every time.
    _, o = outcomes("deepmimic/spinkick", distance=[0.0, 0.01], height=[0.95, 1.0])
    assert set(o) == {"touched"}
    # Three metres off: nothing comes near.
    _, o = outcomes("deepmimic/spinkick", distance=[3.0, 3.1])
    assert set(o) == {"wide"}
    # The kick's task: the near targets stand where its torso passes, the far ones do not.
    kick = dict(distance=[0.45, 0.75], angle=0.5, respawn_after_s=0.6)
    drawn, o = outcomes("deepmimic/spinkick", **kick)
    assert set(o) <= set(OUTCOMES) and "hit" in o
    assert outcomes("deepmimic/spinkick", **kick)[1] == o          # the same seed, the same targets
    o = np.array(o)
    near, far = drawn < 0.55, drawn >= 0.65
    assert (o[near] == "touched").mean() > 0.4 and not (o[far] == "touched").any()
    # A one-shot clip: the punch's own arm reaches most of its targets, fast enough.
    _, o = outcomes("deepmimic/punch", limb="right_hand", bodies=["right_hand", "right_forearm"], bearing=0.25,
                    distance=[0.45, 0.65], height=[1.2, 1.4])
    assert o.count("hit") / len(o) > 0.8
    with pytest.raises(ValueError, match="no strike task"):
        reference_outcomes(ImitationConfig(clip="deepmimic/walk"))
