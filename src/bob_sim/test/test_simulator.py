"""The simulator core: PD tracking, falls, goals, and refusing bad input."""
import numpy as np
import pytest

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.simulator import BobSimulator, CommandError
from bob_sim.core.tasks import EventType, Goal, GoalError, GoalType
from bob_sim.core.world import WorldConfig


@pytest.fixture(scope="module")
def walk():
    return load_clip(resolve_clip("walk"))


def track(sim, seconds):
    """Feed the reference one control step ahead; return per-step joint and body errors."""
    joint_err, body_err, events = [], [], []
    for _ in range(int(round(seconds / sim.control_dt))):
        events += sim.step(sim.reference_pose(sim.time + sim.control_dt).joint_pos)
        ref = sim.reference_pose()
        s = sim.state()
        joint_err.append(np.abs(s.joint_pos - ref.joint_pos).mean())
        # Reference body positions by forward kinematics of the reference pose.
        body_err.append(np.linalg.norm(s.body_pos - reference_bodies(sim, ref), axis=1).mean())
    return np.array(joint_err), np.array(body_err), events


def reference_bodies(sim, ref):
    import mujoco
    data = mujoco.MjData(sim.model)
    a = sim.layout.root_qpos
    data.qpos[a:a + 3], data.qpos[a + 3:a + 7] = ref.root_pos, ref.root_quat
    data.qpos[sim.layout.qpos_idx] = ref.joint_pos
    mujoco.mj_kinematics(sim.model, data)
    return data.xpos[sim.layout.body_ids]


def test_pd_tracking_with_the_root_held_follows_the_walk(walk):
    sim = BobSimulator(root_mode="reference", reference=walk)
    sim.reset("clip")
    joint_err, body_err, events = track(sim, 4.0)
    # Stated tracking: mean joint error under 5 deg and mean body error under 6 cm over 3 cycles.
    assert np.degrees(joint_err.mean()) < 5.0
    assert body_err.mean() < 0.06
    assert not any(e.type == EventType.FALL for e in events)


def test_without_a_policy_bob_falls_and_it_is_reported_once(walk):
    sim = BobSimulator(root_mode="free", reference=walk)
    sim.reset("clip")
    _, _, events = track(sim, 3.0)
    falls = [e for e in events if e.type == EventType.FALL]
    assert len(falls) == 1
    assert sim.state().fallen


def test_standing_targets_hold_bob_up_for_a_while():
    sim = BobSimulator(root_mode="free")
    rest = np.zeros(sim.num_joints)
    events = []
    for _ in range(30):
        events += sim.step(rest)
    assert not events and sim.state().root_pos[2] > 0.8


@pytest.mark.parametrize("bad, message", [
    (np.zeros(27), "27 joint targets"),
    (np.full(28, np.nan), "NaN"),
    ([0.0] * 27 + [float("inf")], "NaN/inf"),
])
def test_bad_commands_are_refused_and_change_nothing(bad, message):
    sim = BobSimulator()
    before = (sim.time, sim.step_count, sim.data.qpos.copy())
    with pytest.raises(CommandError, match=message):
        sim.step(bad)
    assert (sim.time, sim.step_count) == before[:2]
    np.testing.assert_array_equal(sim.data.qpos, before[2])
    sim.step(np.zeros(28))          # and the simulation goes on
    assert sim.step_count == 1


def test_unknown_reset_modes_and_bad_phases_are_refused(walk):
    sim = BobSimulator(reference=walk)
    with pytest.raises(ValueError, match="unknown reset mode"):
        sim.reset("teleport")
    with pytest.raises(ValueError, match="phase"):
        sim.reset("clip", phase=1.5)
    no_ref = BobSimulator()
    with pytest.raises(ValueError, match="needs a clip"):
        no_ref.reset("clip")


@pytest.mark.parametrize("kwargs, message", [
    (dict(position=(np.nan, 0, 1)), "NaN"),
    (dict(position=(500, 0, 1)), "unreachable"),
    (dict(position=(1, 0, 9)), "height"),
    (dict(limb="tail"), "unknown limb"),
    (dict(radius=0.0), "radius"),
    (dict(type=7), "unknown goal type"),
])
def test_bad_goals_are_refused_with_a_reason(kwargs, message):
    args = dict(type=GoalType.STRIKE, position=(0.5, 0, 1.3), radius=0.2, limb="right_foot", min_speed=0.0,
                timeout=0.0, goal_id="g")
    args.update(kwargs)
    with pytest.raises(GoalError, match=message):
        Goal.checked(args["type"], args["position"], args["radius"], args["limb"], args["min_speed"],
                     args["timeout"], args["goal_id"], WorldConfig.load().strike)


def goal(kind, position, limb="right_foot", radius=0.1, min_speed=0.0, timeout=0.0):
    return Goal.checked(kind, position, radius, limb, min_speed, timeout, "g1", WorldConfig.load().strike)


def test_a_swinging_foot_hits_a_target_on_its_path(walk):
    sim = BobSimulator(root_mode="reference", reference=walk)
    sim.reset("clip")
    # Where the right foot will be mid-swing (from the clip), slightly ahead of its path.
    foot = walk.body_names.index("right_foot")
    frame = int(np.argmax(np.linalg.norm(walk.body_pos[1:, foot] - walk.body_pos[:-1, foot], axis=1)))
    target = walk.body_pos[frame, foot] + np.array([0.05, 0, 0.0])
    sim.set_goal(goal(GoalType.STRIKE, target, min_speed=0.5))
    _, _, events = track(sim, walk.duration)
    hits = [e for e in events if e.type == EventType.HIT]
    assert len(hits) == 1 and hits[0].value >= 0.5 and hits[0].goal_id == "g1"


def test_strike_needs_speed_and_times_out(walk):
    sim = BobSimulator(root_mode="fixed")
    foot = sim.state().body_pos[sim.layout.body_names.index("right_foot")]
    # The foot rests inside the target but never moves toward it: no hit, then a timeout.
    sim.set_goal(goal(GoalType.STRIKE, foot, min_speed=1.5, radius=0.15, timeout=0.5))
    events = []
    for _ in range(20):
        events += sim.step(np.zeros(28))
    assert [e.type for e in events] == [EventType.TIMEOUT]


def test_the_state_names_the_goal_watched_in_its_step_and_none_once_it_ended():
    sim = BobSimulator(root_mode="fixed")
    assert sim.state().goal_id == ""
    foot = sim.state().body_pos[sim.layout.body_names.index("right_foot")]
    sim.set_goal(goal(GoalType.STRIKE, foot + [2.0, 0, 0], timeout=0.1))
    assert sim.state().goal_id == "g1"
    while not any(e.type == EventType.TIMEOUT for e in sim.step(np.zeros(28))):
        assert sim.state().goal_id == "g1"
    assert sim.state().goal_id == ""


def test_torso_touching_a_strike_target_fails_it():
    sim = BobSimulator(root_mode="fixed")
    torso = sim.state().body_pos[sim.layout.body_names.index("torso")]
    sim.set_goal(goal(GoalType.STRIKE, torso + [0, 0, 0.1], radius=0.1))
    events = sim.step(np.zeros(28))
    assert [e.type for e in events] == [EventType.FAILED] and "torso" in events[0].detail


def test_reach_and_navigate_report_success(walk):
    sim = BobSimulator(root_mode="reference", reference=walk)
    sim.reset("clip")
    sim.set_goal(goal(GoalType.NAVIGATE, (1.0, 0.0, 0.0), radius=0.3))
    _, _, events = track(sim, 2.0)
    assert [e.type for e in events] == [EventType.SUCCESS]
