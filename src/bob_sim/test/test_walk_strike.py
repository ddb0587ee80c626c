"""The walk-and-strike task (envs/tasks/walk_strike.py, issue 19): targets 1-15 m around
Bob, the target in the heading frame and a hit flag, DeepMimic's strike reward, the
strike rule (right hand or forearm at >= 1.5 m/s; pelvis, torso or head first fails),
and a target's life (hit, missed, failed), on an env with no reference (dataset_starts)."""
import numpy as np
import pytest

from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
from bob_sim.envs.rotations import heading, rotate_yaw

PUNCH = 4                       # skill set strike: walk, walk_turn_left, walk_turn_right, stand, punch


def make(num_envs=2, seed=0, **settings):
    cfg = ImitationConfig.from_dict({
        "dataset_starts": "strike", "action_mode": "absolute", "action_scale": 1.0, "reward": {"weights": {}},
        "num_envs": num_envs, "seed": seed, "episode_start_s": 20.0, "episode_end_s": 20.0,
        "tasks": [{"kind": "walk_strike", **settings}]})
    env = ImitationEnv(cfg, nthread=1)
    return env, next(t for t in env.tasks if t.name == "walk_strike")


@pytest.fixture(scope="module")
def env():
    e, part = make(num_envs=256, seed=4)
    yield e, part
    e.close()


def root(env):
    a = env.layout.root_qpos
    return env.world.qpos[:, a:a + 3], env.world.qpos[:, a + 3:a + 7]


def put(env, i, state, velocity_scale=1.0, root_vel=None):
    """World i in `state` (one row of a start state: the root's angular velocity in the
    body frame), its velocities scaled, or the stand keyframe moving at `root_vel`."""
    m, lay = env.world.model, env.layout
    a, v = lay.root_qpos, lay.root_qvel
    qpos, qvel = np.zeros(m.nq), np.zeros(m.nv)
    if state is None:
        qpos[:] = m.key("stand").qpos
        qvel[v:v + 3] = root_vel
    else:
        qpos[a:a + 3], qpos[a + 3:a + 7], qpos[lay.qpos_idx] = state["root_pos"], state["root_quat"], state["joint_pos"]
        qvel[v:v + 3], qvel[v + 3:v + 6] = state["root_lin_vel"], state["root_ang_vel"]
        qvel[lay.qvel_idx] = state["joint_vel"]
        qvel *= velocity_scale
    env.world.set_pose(i, qpos, qvel)


def hold(env):
    """Absolute PD targets at each world's current joint angles."""
    return env.world.qpos[:, env.layout.qpos_idx].copy()


def sensed(env, name, what="body_pos"):
    b = env.layout.body_names.index(name)
    return env.world.sensors[:, getattr(env.world.sensor_layout, what)[b]]


def test_targets_are_drawn_1_to_15_m_around_the_pelvis_in_any_bearing_at_1_2_to_1_4_m(env):
    e, part = env
    e.reset()
    pos, _ = root(e)
    delta = part.target[:, :2] - pos[:, :2]
    dist = np.linalg.norm(delta, axis=1)
    assert dist.min() >= 1.0 and dist.max() <= 15.0
    assert dist.min() < 2.0 and dist.max() > 14.0 and 7.0 < dist.mean() < 9.0        # U[1, 15]: mean 8
    assert np.all((part.target[:, 2] >= 1.2) & (part.target[:, 2] <= 1.4))
    bearing = np.arctan2(delta[:, 1], delta[:, 0])
    assert np.histogram(bearing, bins=4, range=(-np.pi, np.pi))[0].min() > 40           # all four quadrants
    # The distribution is configuration: farther targets, as for the unseen-distance test.
    far, far_part = make(num_envs=16, **{"distance": [25.0, 30.0], "height": [1.3, 1.3]})
    try:
        far.reset()
        d = np.linalg.norm(far_part.target[:, :2] - root(far)[0][:, :2], axis=1)
        assert np.all((d >= 25.0) & (d <= 30.0)) and np.all(far_part.target[:, 2] == 1.3)
        assert np.all(far_part.left == np.round((d / 0.7 + 5.0) / far.world.control_dt))   # the time limit
    finally:
        far.close()


def test_bad_settings_are_refused_by_name():
    for settings, match in (({"distanse": [1, 2]}, "unknown settings"), ({"distance": [5, 1]}, "distance"),
                            ({"radius": 0.0}, "radius"), ({"far_weight": 0.8}, "far_weight"),
                            ({"bodies": ["left_hand"]}, "limb 'right_hand' is not among bodies")):
        with pytest.raises(ValueError, match=match):
            ImitationConfig.from_dict({"clip": "walk", "tasks": [{"kind": "walk_strike", **settings}]})
    with pytest.raises(ValueError, match="unknown bodies.*right_fist"):
        make(**{"bodies": ["right_hand", "right_fist"]})


def test_the_observation_is_the_target_as_a_navigate_goal_its_height_and_the_hit_flag(env):
    e, part = env
    e.reset()
    assert e.num_obs == e.obs_builder.size + 5       # no reference: Bob's own state, then the task's five
    pos, quat = root(e)
    yaw = heading(quat)
    # A target 3 m ahead of Bob, 1 m to his left, 1.3 m high, whichever way he faces.
    ahead = np.stack([np.full(len(yaw), 3.0), np.full(len(yaw), 1.0), np.zeros(len(yaw))], axis=1)
    part.target[:] = pos + rotate_yaw(yaw, ahead)
    part.target[:, 2] = 1.3
    part.hit[:] = False
    part.hit[::2] = True
    obs = e.observe()[:, -5:]
    d = np.hypot(3.0, 1.0)
    np.testing.assert_allclose(obs[:, :2], np.tile([3.0 / d, 1.0 / d], (len(yaw), 1)), atol=1e-9)
    np.testing.assert_allclose(obs[:, 2], d, atol=1e-9)
    np.testing.assert_allclose(obs[:, 3], 1.3 - pos[:, 2], atol=1e-12)
    assert np.all(obs[::2, 4] == 1.0) and np.all(obs[1::2, 4] == 0.0)
    assert np.ptp(yaw) > 3.0                          # the worlds do face all ways
    # The first three are the navigate task's goal columns, so a navigation policy
    # warm-starts this task (--init) seeing the target as its goal.
    from bob_sim.envs.tasks.navigate import goal_observation
    np.testing.assert_allclose(obs[:, :3], goal_observation(part.target, pos, quat), atol=1e-12)


@pytest.mark.parametrize("settings, cap", [({}, 15.0), ({"seen_distance": 10.0}, 10.0),
                                           ({"distance": [1.0, 8.0]}, 8.0)])
def test_a_target_beyond_the_cap_is_seen_at_it_in_its_direction(settings, cap):
    """The distance column saturates at seen_distance (by default the farthest target
    drawn), so a far target (25-30 m, never drawn in training) reads as one at the cap."""
    e, part = make(num_envs=3, seed=1, **settings)
    try:
        e.reset()
        pos, quat = root(e)
        yaw = heading(quat)
        ahead = np.array([[5.0, 0.0, 0.0], [20.0, 0.0, 0.0], [0.0, -28.0, 0.0]])
        part.target[:] = pos + rotate_yaw(yaw, ahead)
        part.target[:, 2] = 1.3
        obs = e.observe()[:, -5:]
        np.testing.assert_allclose(obs[:, 2], np.minimum([5.0, 20.0, 28.0], cap), atol=1e-9)
        np.testing.assert_allclose(obs[2, :2], [0.0, -1.0], atol=1e-9)      # the direction is kept
    finally:
        e.close()


@pytest.mark.parametrize("kind", ["walk_strike", "navigate"])
def test_a_seen_distance_that_is_not_a_distance_is_refused_by_name(kind):
    from bob_sim.envs.tasks import parse_task
    with pytest.raises(ValueError, match=rf"env.tasks\[0\].{kind}: seen_distance -1.0: expected a distance > 0"):
        parse_task({"kind": kind, "seen_distance": -1.0}, "env.tasks[0]")


def reward_now(env, part):
    """The task's reward for the worlds' current (constructed) states: the control
    step's physics steps all read as the state now."""
    env.world.substep_sensors[:] = env.world.sensors[:, None, :]
    return part.reward(env, env.step_state())


def test_the_reward_far_near_and_after_a_hit_is_deepmimics():
    env, part = make(num_envs=3)
    try:
        env.reset()
        for i in range(3):
            put(env, i, None, root_vel=[0.6, 0.0, 0.0])   # standing, the whole body moving at 0.6 m/s along x
        pos, _ = root(env)
        # World 0: 6 m ahead (far). World 1: 1 m ahead (near). World 2: near, already hit.
        part.target[:] = pos + np.array([[6.0, 0.0, 0.4], [1.0, 0.0, 0.4], [1.0, 0.0, 0.4]])
        part.hit[:] = [False, False, True]
        out = reward_now(env, part)
        r_vel = np.exp(-4.0 * (1.0 - 0.6) ** 2)                              # v* = 1 m/s, 0.6 toward it
        far = 0.3 * (0.7 * np.exp(-0.5 * (6.0 - 1.4) ** 2) + 0.3 * r_vel)
        bodies = np.stack([sensed(env, "right_hand")[1], sensed(env, "right_forearm")[1]])
        toward = 0.6 / 1.5                                                    # every body moves at 0.6 m/s
        r_near = max(0.2 * np.exp(-2.0 * np.sum((part.target[1] - b) ** 2)) + 0.8 * toward ** 2 for b in bodies)
        np.testing.assert_allclose(out.reward, [far, 0.3 + 0.3 * r_near, 1.0], rtol=1e-9)
        assert out.weight == 1.0 and not out.events["hit"].any()
        # Beyond 1.4 m the far term, however close the hand: 1.5 m ahead.
        part.target[1] = pos[1] + [1.5, 0.0, 0.4]
        part.hit[:] = False
        far_15 = 0.3 * (0.7 * np.exp(-0.5 * 0.1 ** 2) + 0.3 * r_vel)
        np.testing.assert_allclose(reward_now(env, part).reward[1], far_15, rtol=1e-9)
    finally:
        env.close()


def punch_state(env):
    """Bob in DeepMimic's punch at the frame its right hand moves fastest."""
    track = env.reference.tracks[PUNCH]
    hand = env.layout.body_names.index("right_hand")
    k = int(np.argmax(np.linalg.norm(np.diff(track.body_pos[:, hand], axis=0), axis=1)))
    state = env.reference.start_state({"frame": np.array([k]), "skill": np.array([PUNCH])})
    return {key: v[0] for key, v in state.items()}


def test_a_fast_right_hand_hits_a_slow_one_or_the_torso_first_does_not():
    env, part = make(num_envs=3, respawn_s=[0.1, 0.1])
    try:
        judged(env, part, punch_state(env))
    finally:
        env.close()


def judged(env, part, state):
    env.reset()
    for i, scale in enumerate((1.0, 0.1, 1.0)):      # fast, slow (a tenth of the punch's speeds), fast
        put(env, i, state, velocity_scale=scale)
    hand, v = sensed(env, "right_hand"), sensed(env, "right_hand", "body_linvel")
    speed = np.linalg.norm(v, axis=1)
    assert speed[0] > 3.0 and speed[1] < 1.0        # the rule's 1.5 m/s between them
    # The target 12 cm ahead of the hand along its motion: the hand is inside the sphere.
    part.target[:2] = hand[:2] + 0.12 * v[:2] / speed[:2, None]
    part.target[2] = sensed(env, "torso")[2]          # world 2: on the torso, the hand well away from it
    assert np.linalg.norm(part.target[2] - hand[2]) > 0.4
    part.left[:] = 1000
    obs, reward, done, info = env.step(hold(env))
    assert info["hit"].tolist() == [True, False, False]
    assert info["failed"].tolist() == [False, False, True]
    assert info["terms"]["walk_strike"][0] == 1.0 and info["terms"]["walk_strike"][2] == 0.0
    # The failed target is a miss, replaced at once; the episode goes on.
    assert info["missed"].tolist() == [False, False, True] and not done.any()
    assert not part.hit[2] and np.linalg.norm(part.target[2] - sensed(env, "torso")[2]) > 0.5
    assert obs[0, -1] == 1.0 and obs[2, -1] == 0.0   # the hit flag
    # A hit pays 1 for the rest of its life (respawn_s 0.1 s: 3 steps, the hit's the first),
    # then a new target.
    hit_target = part.target[0].copy()
    for _ in range(1):
        obs, _, _, info = env.step(hold(env))
        assert info["terms"]["walk_strike"][0] == 1.0 and obs[0, -1] == 1.0 and not info["missed"][0]
    obs, _, _, info = env.step(hold(env))
    assert obs[0, -1] == 0.0 and not np.allclose(part.target[0], hit_target) and not info["missed"][0]


def test_a_torso_touch_in_the_same_physics_step_as_the_hit_fails_it():
    env, part = make(num_envs=1, radius=1.0)          # the same hit, the torso inside the sphere too
    try:
        env.reset()
        put(env, 0, punch_state(env))
        hand, v = sensed(env, "right_hand")[0], sensed(env, "right_hand", "body_linvel")[0]
        part.target[0] = hand + 0.12 * v / np.linalg.norm(v)
        _, _, _, info = env.step(hold(env))
        assert info["failed"][0] and not info["hit"][0]
    finally:
        env.close()


def test_a_target_not_hit_in_time_is_missed_and_replaced():
    env, part = make(num_envs=2, distance=[1.0, 1.0], time_limit_speed=10.0, time_limit_s=0.1)
    try:
        env.reset()
        limit = int(np.round((1.0 / 10.0 + 0.1) / env.world.control_dt))      # 6 steps
        assert np.all(part.left == limit)
        first = part.target.copy()
        missed = []
        for _ in range(limit):
            _, _, done, info = env.step(hold(env))
            missed.append(info["missed"].copy())
        assert not np.any(missed[:-1]) and missed[-1].all() and not np.any(info["failed"])
        assert not done.any() and np.all(np.linalg.norm(part.target - first, axis=1) > 1e-6)
    finally:
        env.close()


def test_an_episode_ended_by_a_fall_on_an_open_target_counts_it_as_open():
    env, part = make(num_envs=2)
    try:
        env.reset()
        m, lay = env.world.model, env.layout
        a = lay.root_qpos
        qpos = m.key("stand").qpos.copy()
        qpos[a + 2] = 0.05                             # lying on his back on the floor
        qpos[a + 3:a + 7] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]
        env.world.set_pose(0, qpos, np.zeros(m.nv))
        _, _, done, info = env.step(hold(env))
        assert info["fell"][0] and done[0] and info["target_open"][0]
        assert not info["target_open"][1] and not info["missed"].any()
    finally:
        env.close()


@pytest.mark.parametrize("ends", [False, True])
def test_a_failed_target_ends_the_episode_only_when_set_and_never_a_held_one(ends):
    e, part = make(num_envs=4, seed=2, fail_ends_episode=ends)
    try:
        e.reset()
        part.hit[:] = False
        part.failed[:] = [True, True, False, False]
        part.held[:] = [False, True, False, True]
        assert part.failure(e).tolist() == ([True, False, False, False] if ends else [False] * 4)
    finally:
        e.close()
