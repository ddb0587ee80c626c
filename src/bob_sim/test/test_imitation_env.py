"""The vectorized imitation environment."""
import numpy as np
import pytest

from bob_sim.envs.imitation import ImitationConfig, ImitationEnv


@pytest.fixture(scope="module")
def env():
    e = ImitationEnv(ImitationConfig(clip="walk", num_envs=8, seed=3, episode_start_s=20, episode_end_s=20))
    yield e
    e.close()


def test_observations_are_finite_and_sized(env):
    obs = env.reset()
    assert obs.shape == (8, env.num_obs) and np.all(np.isfinite(obs))


def test_zero_residual_tracks_the_reference_for_a_moment(env):
    env.reset_at(np.zeros(8, dtype=int))
    for _ in range(5):
        _, reward, done, info = env.step(np.zeros((8, 28)))
    # PD on the reference alone stays close at first: high pose reward, error of a few cm.
    assert not done.any()
    assert info["terms"]["pose"].mean() > 0.7
    assert info["tracking_error"]["root_relative"].mean() < 0.06
    assert np.all((0 < reward) & (reward <= 1))


def test_worlds_are_independent_and_reset_where_asked(env):
    obs = env.reset_at(np.array([0, 10, 20, 30, 0, 10, 20, 30]))
    np.testing.assert_allclose(obs[0], obs[4])
    assert not np.allclose(obs[0], obs[1])


def test_without_control_bob_falls_and_the_world_restarts(env):
    env.reset_at(np.zeros(8, dtype=int))
    fell = np.zeros(8, dtype=bool)
    for _ in range(120):
        # Push every joint to one end of its range: Bob crumples.
        _, _, done, info = env.step(np.full((8, 28), -3.0))
        fell |= info["fell"]
    assert fell.all()
    assert np.all(env.steps < 120)          # the fallen worlds were restarted


def test_nan_actions_are_counted_and_reset_not_propagated(env):
    env.reset()
    before = env.nan_resets
    actions = np.zeros((8, 28))
    actions[2, 5] = np.nan
    obs, reward, done, info = env.step(actions)
    assert info["nan"][2] and done[2] and env.nan_resets == before + 1
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))


def test_wrong_action_shape_is_an_error(env):
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((8, 27)))


def test_unknown_settings_are_refused():
    with pytest.raises(ValueError, match="unknown settings"):
        ImitationConfig.from_dict({"clip": "walk", "num_env": 8})


def test_strike_targets_sit_where_the_reference_kicks_and_hits_are_rewarded():
    cfg = ImitationConfig.from_dict({
        "clip": "spinkick", "num_envs": 16, "seed": 1, "episode_start_s": 20, "episode_end_s": 20,
        "strike": {"limb": "right_foot", "bodies": ["right_foot", "right_shin", "right_thigh"],
                   "distance": [0.45, 0.75], "bearing": 2.64, "angle": 0.5, "height": [1.3, 1.4],
                   "radius": 0.2, "min_speed": 1.5, "weight": 0.3}})
    env = ImitationEnv(cfg)
    try:
        obs = env.reset_at(np.zeros(16, dtype=int))
        assert obs.shape[1] == env.num_obs == env.obs_builder.size + 4
        assert np.all((env.strike.target[:, 2] >= 1.3) & (env.strike.target[:, 2] <= 1.4))
        hits = np.zeros(16, dtype=bool)
        for _ in range(env.ref.num_frames):
            _, reward, _, info = env.step(np.zeros((16, 28)))
            hits |= info["hit"]
            # After a hit the task term is maxed out.
            assert np.all(info["terms"]["strike"][env.strike.hit] == 1.0)
        # Open-loop PD on the reference already reaches some targets it was aimed at.
        assert 0 < hits.sum() < 16
    finally:
        env.close()


def test_a_looping_strike_gets_a_new_target_every_cycle_and_counts_misses():
    cfg = ImitationConfig.from_dict({
        "clip": "spinkick", "num_envs": 8, "seed": 2, "episode_start_s": 20, "episode_end_s": 20,
        "strike": {"distance": [0.45, 0.75], "bearing": 2.64, "height": [1.3, 1.4], "respawn_after_s": 0.3, "miss_after_s": 0.1,
                   "weight": 0.3, "weight_ramp_samples": 1000}})
    env = ImitationEnv(cfg)
    try:
        env.reset_at(np.zeros(8, dtype=int))
        first_strike, first_target = env.strike.strike_at.copy(), env.strike.target.copy()
        assert np.all(first_strike == env.strike.strike_frame)
        assert env.strike.weight(0) == 0.0 and env.strike.weight(500) == pytest.approx(0.15)
        hit, missed = np.zeros(8, int), np.zeros(8, int)
        paid_for_a_miss = False
        for _ in range(2 * env.ref.num_frames):
            strike_at = env.strike.strike_at.copy()
            _, _, _, info = env.step(np.zeros((8, 28)), auto_reset=False)
            hit += info["hit"]
            missed += info["missed"]
            late = (env.frame > strike_at + env.strike.miss_frames) & (env.strike.strike_at == strike_at)
            paid_for_a_miss |= bool(np.any(info["terms"]["strike"][late & ~env.strike.hit] > 0))
        assert not paid_for_a_miss
        # Two cycles: two strikes resolved per world, each a hit or a miss, and the
        # third target waits one cycle further on, somewhere else.
        assert np.all(hit + missed == 2)
        assert np.all(env.strike.strike_at == first_strike + 2 * env.ref.num_frames)
        assert not np.allclose(env.strike.target, first_target)
    finally:
        env.close()


def test_the_yaw_rotation_shortcut_matches_the_quaternion_rotation():
    from bob_sim.envs.rotations import quat_rotate, rotate_yaw, yaw_quat
    rng = np.random.default_rng(4)
    yaw, v = rng.uniform(-4, 4, 16), rng.normal(size=(16, 5, 3))
    q = np.broadcast_to(yaw_quat(yaw)[:, None, :], (16, 5, 4))
    np.testing.assert_allclose(rotate_yaw(yaw, v), quat_rotate(q, v), atol=1e-12)
    np.testing.assert_allclose(rotate_yaw(yaw, v[:, 0]), quat_rotate(yaw_quat(yaw), v[:, 0]), atol=1e-12)


def test_strike_targets_follow_bob_when_he_drifts_from_the_clip():
    from bob_sim.envs.rotations import quat_mul, rotate_yaw, yaw_quat
    cfg = ImitationConfig.from_dict({"clip": "spinkick", "num_envs": 2, "seed": 3,
                                     "strike": {"distance": [0.45, 0.75], "bearing": 2.64}})
    env = ImitationEnv(cfg)
    try:
        st, ref = env.strike, env.ref
        now, strike = np.array([5, 5]), np.array([st.strike_frame, st.strike_frame])
        on_ref = ref.root_pos[now], ref.root_quat[now]
        st.rng = np.random.default_rng(0)
        st._draw(np.arange(2), strike, now, *on_ref)
        expected = st.target.copy()
        # Bob 1 m off and turned 0.7 rad from where the clip is: the same draw, carried.
        turn, shift = 0.7, np.array([1.0, -2.0, 0.0])
        drifted = (on_ref[0] + shift, quat_mul(yaw_quat(np.full(2, turn)), on_ref[1]))
        st.rng = np.random.default_rng(0)
        st._draw(np.arange(2), strike, now, *drifted)
        carried = drifted[0] + rotate_yaw(np.full(2, turn), expected - on_ref[0])
        np.testing.assert_allclose(st.target[:, :2], carried[:, :2], atol=1e-9)
        np.testing.assert_allclose(st.target[:, 2], expected[:, 2])
    finally:
        env.close()


def test_a_reach_counts_a_slow_touch_that_a_strike_does_not():
    def touches(kind):
        env = ImitationEnv(ImitationConfig.from_dict({
            "clip": "deepmimic/punch", "num_envs": 1,
            "strike": {"kind": kind, "limb": "right_hand", "bodies": ["right_hand"], "radius": 0.2,
                       "forbidden": []}}))     # the guard holds the hand by the head
        try:
            env.reset_at(np.zeros(1, dtype=int))
            hand = env.layout.body_names.index("right_hand")
            env.strike.target[0] = env.world.sensors[0, env.world.sensor_layout.body_pos[hand]]   # on the hand, still
            _, _, _, info = env.step(np.zeros((1, 28)))
            return bool(info["hit"][0]), env.strike.miss_kinds([0])[0]
        finally:
            env.close()
    assert touches("reach")[0]
    hit, (kind, outside, speed) = touches("strike")
    # Not a hit, and the evaluation says why: inside the sphere, too slow.
    assert not hit and kind == "slow" and outside == 0.0 and speed < 1.5
    with pytest.raises(ValueError, match="kind"):
        ImitationEnv(ImitationConfig.from_dict({"clip": "walk", "num_envs": 1, "strike": {"kind": "grab"}}))


def test_the_limbs_surface_reaching_the_target_counts_as_the_simulator_counts_it():
    """The simulator's goal monitor measures surface distance (mj_geomDistance): the
    training task must too, or a foot would have to reach 3-5 cm deeper in training."""
    import mujoco
    env = ImitationEnv(ImitationConfig.from_dict({
        "clip": "deepmimic/punch", "num_envs": 1,
        "strike": {"kind": "reach", "limb": "right_hand", "bodies": ["right_hand"], "radius": 0.2,
                   "forbidden": []}}))
    try:
        env.reset_at(np.zeros(1, dtype=int))
        model = env.world.model
        data = mujoco.MjData(model)
        mujoco.mj_setState(model, data, env.world.state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(model, data)
        geom = next(g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body("right_hand").id)
        thick = model.geom_size[geom][0]
        # The hand capsule's centre 0.22 m from the target centre: its surface is inside the
        # 0.2 m sphere, its centre line is not.
        env.strike.target[0] = data.geom_xpos[geom] + np.array([0.2 + thick / 2, 0.0, 0.0])
        _, _, _, info = env.step(np.zeros((1, 28)))
        assert info["hit"][0]
    finally:
        env.close()


def test_a_target_the_torso_touches_first_fails_and_pays_nothing():
    env = ImitationEnv(ImitationConfig.from_dict({
        "clip": "deepmimic/punch", "num_envs": 1, "strike": {"limb": "right_hand", "bodies": ["right_hand"]}}))
    try:
        env.reset_at(np.zeros(1, dtype=int))
        torso = env.layout.body_names.index("torso")
        env.strike.target[0] = env.world.sensors[0, env.world.sensor_layout.body_pos[torso]]
        _, _, _, info = env.step(np.zeros((1, 28)))
        assert env.strike.failed[0] and not info["hit"][0]
        assert info["terms"]["strike"][0] == 0.0
        assert env.strike.pending_missed(env.frame)[0]          # an evaluation counts it as missed
        assert env.strike.miss_kinds([0])[0][0] == "touched"
    finally:
        env.close()


def test_transition_starts_hand_bob_over_as_a_switch_does():
    from bob_sim.envs.rotations import heading
    env = ImitationEnv(ImitationConfig.from_dict({
        "clip": "deepmimic/punch", "num_envs": 16, "seed": 5,
        "transitions": {"sources": [{"clip": "deepmimic/walk"}], "fraction": 1.0, "frames": [0, 16]}}))
    try:
        env.reset()
        assert np.all((env.frame >= 0) & (env.frame < 16))
        lay, a = env.layout, env.layout.root_qpos
        walk = env.transitions.sources[0]
        q = env.world.qpos
        for i in range(16):
            # Bob is in a pose of the walk (which one: the nearest to the punch's frame) ...
            joints = q[i, lay.qpos_idx]
            assert np.min(np.abs(walk.joint_pos - joints).max(axis=1)) < 1e-9
            # ... facing where the punch's reference faces, on its spot.
            f = env.frame[i]
            assert abs(np.remainder(heading(q[i, a + 3:a + 7]) - heading(env.ref.root_quat[f]) + np.pi,
                                    2 * np.pi) - np.pi) < 1e-9
            np.testing.assert_allclose(q[i, a:a + 2], env.ref.root_pos[f, :2], atol=1e-9)
        _, _, done, info = env.step(np.zeros((16, 28)))
        assert np.all(np.isfinite(env.world.state))
    finally:
        env.close()
    with pytest.raises(ValueError, match="sources"):
        ImitationConfig.from_dict({"clip": "walk", "transitions": {"fraction": 0.5}})


def test_transition_sources_are_a_clip_or_a_recorded_policy():
    from bob_sim.envs.transitions import HandoverStates
    with pytest.raises(ValueError, match="a clip or a policy"):
        ImitationConfig.from_dict({"clip": "walk", "transitions": {"sources": [{"frames": [0, 4]}]}})
    with pytest.raises(ValueError, match="a clip or a policy"):
        ImitationConfig.from_dict({"clip": "walk", "transitions": {"sources": [{"clip": "walk", "policy": "walk"}]}})
    cfg = ImitationConfig.from_dict({"clip": "deepmimic/punch", "num_envs": 4, "seed": 2,
                                     "transitions": {"sources": [{"policy": "walk", "frames": [3, 9]}],
                                                     "fraction": 1.0, "frames": [0, 16]}})
    with pytest.raises(ValueError, match="recorded first"):
        ImitationEnv(cfg)
    # A recorder's states are what Bob is handed over in: here the walk's frames 3-8, 5 cm lower.
    asked = []

    def record(source):
        asked.append(source)
        probe = ImitationEnv(ImitationConfig(clip="deepmimic/walk", num_envs=1))
        states = HandoverStates.from_track(probe.ref, range(3, 9))
        probe.close()
        states.root_pos = states.root_pos - [0.0, 0.0, 0.05]
        return states
    env = ImitationEnv(cfg, record_policy=record)
    try:
        assert [s.policy for s in asked] == ["walk"] and tuple(asked[0].frames) == (3, 9)
        env.reset()
        given = env.transitions.sources[0]
        q, lay = env.world.qpos, env.layout
        for i in range(4):
            k = np.argmin(np.abs(given.joint_pos - q[i, lay.qpos_idx]).max(axis=1))
            assert np.abs(given.joint_pos[k] - q[i, lay.qpos_idx]).max() < 1e-9
            assert q[i, lay.root_qpos + 2] == pytest.approx(given.root_pos[k, 2])
    finally:
        env.close()
    with pytest.raises(ValueError, match="no states"):
        ImitationEnv(cfg, record_policy=lambda s: HandoverStates.from_track(env.ref, []))


def test_a_target_curriculum_starts_on_the_clips_arc_and_widens_as_the_hit_rate_allows():
    cfg = ImitationConfig.from_dict({"clip": "spinkick", "num_envs": 4, "seed": 3, "strike": {
        "distance": [0.45, 0.75], "angle": 0.5, "bearing": 2.64,
        "curriculum": {"distance": [0.65, 0.75], "angle": 0.1, "promote_at": 0.8, "window": 100, "step": 0.5}}})
    env = ImitationEnv(cfg)
    try:
        st, ref = env.strike, env.ref
        now, strike = np.full(4, 5), np.full(4, st.strike_frame)
        anchor = ref.root_pos[st.strike_frame, :2]       # Bob on the clip, first cycle: no offset

        def drawn():
            out = []
            for _ in range(50):
                st._draw(np.arange(4), strike, now, ref.root_pos[now], ref.root_quat[now])
                out.append(np.linalg.norm(st.target[:, :2] - anchor, axis=1))
            return np.concatenate(out)

        def judge(hits, resolved, level=None):
            """Resolve targets one at a time (world 0's), drawn at `level` (default: the current)."""
            st.drawn_level[:] = st.level if level is None else level
            moved, none = False, np.zeros(4, dtype=bool)
            for i in range(resolved):
                one = np.arange(4) == 0
                moved |= st.score(one if i < hits else none, none, none if i < hits else one)
            return moved

        assert st.level == 0.0 and st.distribution() == ((0.65, 0.75), 0.1)
        d = drawn()
        assert d.min() >= 0.65 - 1e-9 and d.max() <= 0.75 + 1e-9 and np.all(st.drawn_level == 0.0)
        # Judged per window of resolved targets: 79 of 100 keeps the level, 85 of 100 moves it.
        assert not judge(50, 60) and not judge(29, 40) and st.level == 0.0
        assert judge(85, 100) and st.level == 0.5
        # Targets still out from before the promotion do not judge the new level.
        assert not judge(100, 100, level=0.0) and st.judged == [0, 0] and st.level == 0.5
        (lo, hi), angle = st.distribution()
        assert lo == pytest.approx(0.55) and hi == pytest.approx(0.75) and angle == pytest.approx(0.3)
        assert judge(90, 100) and st.level == 1.0 and st.distribution() == ((0.45, 0.75), 0.5)
        assert not judge(100, 100) and st.level == 1.0          # the stated distribution is the last
        d = drawn()
        assert d.min() >= 0.45 - 1e-9 and d.max() <= 0.75 + 1e-9 and d.min() < 0.55
        # The env scores what its steps resolve.
        st.level, st.judged = 0.0, [0, 0]
        env.reset()
        hits = resolved = 0
        for _ in range(90):
            _, _, _, info = env.step(np.zeros((4, env.num_actions)))
            hits += int(info["hit"].sum())
            resolved += int(info["hit"].sum() + info["missed"].sum() + info["target_open"].sum())
        assert resolved >= 4 and st.judged == [hits, resolved] and st.level == 0.0
    finally:
        env.close()
    with pytest.raises(ValueError, match="env.strike.curriculum"):
        ImitationConfig.from_dict({"clip": "spinkick", "strike": {"curriculum": {"speed": 1}}})


def test_a_world_whose_observation_is_not_finite_is_a_nan_episode(env):
    """A finite state can still observe as NaN (the training run that hit one crashed
    two iterations later with every weight NaN): it is reset and counted, like a NaN state."""
    env.reset()
    before = env.nan_resets
    build = env.obs_builder.build
    calls = []

    def once_nan(*args):
        obs = build(*args)
        if not calls:
            obs[3, 7] = np.nan
        calls.append(1)
        return obs
    env.obs_builder.build = once_nan
    try:
        obs, reward, done, info = env.step(np.zeros((8, 28)))
    finally:
        env.obs_builder.build = build
    assert info["nan"][3] and done[3] and not info["time_up"][3] and env.nan_resets == before + 1
    assert env.steps[3] == 0                                  # restarted
    assert np.all(np.isfinite(obs)) and reward[3] == 0.0 and not info["nan"][[0, 1, 2, 4]].any()


def test_transition_sources_share_the_handovers_by_their_weights():
    cfg = ImitationConfig.from_dict({"clip": "deepmimic/punch", "num_envs": 1, "seed": 4, "transitions": {
        "sources": [{"clip": "deepmimic/walk"}, {"clip": "deepmimic/spinkick", "frames": [0, 8], "weight": 3.0}],
        "fraction": 1.0, "frames": [0, 16]}})
    env = ImitationEnv(cfg)
    try:
        walk, kick = env.transitions.sources
        _, state = env.transitions.sample(400)
        from_kick = [np.abs(kick.joint_pos - j).max(axis=1).min() < 1e-12 for j in state["joint_pos"]]
        from_walk = [np.abs(walk.joint_pos - j).max(axis=1).min() < 1e-12 for j in state["joint_pos"]]
        assert all(a != b for a, b in zip(from_kick, from_walk))       # each from one source
        assert 0.68 < np.mean(from_kick) < 0.82                          # 3 to 1
    finally:
        env.close()
    with pytest.raises(ValueError, match="weight must be positive"):
        ImitationConfig.from_dict({"clip": "walk", "transitions": {"sources": [{"clip": "walk", "weight": 0}]}})


def test_a_new_reward_term_is_one_registered_function_and_a_config_entry():
    """The env's reward is its parts: a term registered by name (as a new file in
    envs/rewards/ does) is computed and weighted once a config names it, and no other
    module knows of it."""
    from bob_sim.envs.rewards import TERMS, reward_term

    @reward_term("test_upright")
    def upright(step, scale):
        return np.exp(-scale * (1.0 - step.bob["root_pos"][:, 2]) ** 2)

    try:
        weights = {"pose": 0.5, "test_upright": 0.5}
        env = ImitationEnv(ImitationConfig.from_dict({"clip": "walk", "num_envs": 2,
                                                      "reward": {"weights": weights,
                                                                 "scales": {"pose": 2.0, "test_upright": 3.0}}}))
        try:
            env.reset_at(np.zeros(2, dtype=int))
            _, reward, _, info = env.step(np.zeros((2, env.num_actions)))
            assert set(info["terms"]) == {"pose", "test_upright"}
            z = env.world.qpos[:, env.layout.root_qpos + 2]
            np.testing.assert_allclose(info["terms"]["test_upright"], np.exp(-3.0 * (1.0 - z) ** 2))
            np.testing.assert_allclose(reward, 0.5 * info["terms"]["pose"] + 0.5 * info["terms"]["test_upright"])
        finally:
            env.close()
        with pytest.raises(ValueError, match="unknown reward term 'no_such_term'"):
            ImitationEnv(ImitationConfig.from_dict({"clip": "walk", "num_envs": 1,
                                                    "reward": {"weights": {"no_such_term": 1.0}}}))
    finally:
        TERMS._parts.pop("test_upright", None)


def test_tasks_are_named_in_config_and_a_misspelt_one_or_setting_is_refused():
    cfg = ImitationConfig.from_dict({"clip": "punch", "num_envs": 1,
                                     "tasks": [{"kind": "reach", "limb": "right_hand", "bodies": ["right_hand"]}]})
    env = ImitationEnv(cfg)
    try:
        assert env.strike is not None and env.strike.cfg.kind == "reach"
        assert env.num_obs == env.obs_builder.size + 4
    finally:
        env.close()
    with pytest.raises(ValueError, match="unknown task 'navigat'"):
        ImitationConfig.from_dict({"clip": "walk", "tasks": [{"kind": "navigat"}]})
    with pytest.raises(ValueError, match="radiuss"):
        ImitationConfig.from_dict({"clip": "walk", "tasks": [{"kind": "strike", "radiuss": 0.2}]})
    with pytest.raises(ValueError, match="needs a kind"):
        ImitationConfig.from_dict({"clip": "walk", "tasks": [{"limb": "right_hand"}]})


def test_the_fall_rule_names_its_bodies():
    """DESIGN.md's fall (any body but the feet down) is a setting: with it, a world whose
    hand is on the floor has fallen; with the default (pelvis, torso, head) it has not."""
    def hand_down(fall_bodies):
        env = ImitationEnv(ImitationConfig.from_dict({"clip": "walk", "num_envs": 1, "fall_bodies": fall_bodies}))
        try:
            env.reset_at(np.zeros(1, dtype=int))
            s = env.world.sensor_layout
            hand = env.layout.body_names.index("right_hand")
            env.world.sensors[0, s.body_pos[hand, 2]] = 0.0
            return bool(env.fallen()[0])
        finally:
            env.close()
    assert hand_down("all_but_feet") and not hand_down(None)
    with pytest.raises(ValueError, match="unknown bodies"):
        hand_down(["right_paw"])


def _styles_env(hold_s=(0.3, 0.5), num_envs=8):
    cfg = ImitationConfig.from_dict({"num_envs": num_envs, "episode_start_s": 20.0,
                                     "selector": {"skill_set": "walk_styles", "hold_s": list(hold_s)}})
    return ImitationEnv(cfg, nthread=1)


def test_a_multi_clip_env_shows_the_selected_skill_as_a_one_hot_and_imitates_it():
    from bob_sim.envs.rotations import heading
    env = _styles_env()
    try:
        ref = env.reference
        assert ref.skill_set.skills == ("walk", "zombie_walk", "stealthy_walk")
        assert env.num_obs == env.obs_builder.size + 3
        obs = env.reset()
        np.testing.assert_array_equal(obs[:, -3:], np.eye(3)[ref.skill])
        # On a reset the world is in its selected clip's reference state: the reward is near 1.
        _, reward, _, info = env.step(np.zeros((8, env.num_actions)))
        assert info["tracking_error"]["root_relative"].max() < 0.03
        changed_any = False
        for _ in range(40):
            before = ref.skill.copy()
            obs, _, done, info = env.step(np.zeros((8, env.num_actions)))
            ch = info["selection_changed"]
            np.testing.assert_array_equal(obs[:, -3:], np.eye(3)[ref.skill])
            if ch.any():
                changed_any = True
                assert np.all(ref.skill[ch] != before[ch])
                # The new clip's reference is placed on Bob: same spot on the floor, same heading.
                cur, placed = env.bob_state(), ref.state()
                np.testing.assert_allclose(placed["root_pos"][ch, :2], cur["root_pos"][ch, :2], atol=1e-9)
                turn = np.angle(np.exp(1j * (heading(placed["root_quat"][ch]) - heading(cur["root_quat"][ch]))))
                np.testing.assert_allclose(turn, 0.0, atol=1e-9)
        assert changed_any
    finally:
        env.close()


def test_a_selection_is_held_for_its_drawn_time():
    env = _styles_env(hold_s=(100.0, 100.0), num_envs=4)
    try:
        env.reset()
        skills = env.reference.skill.copy()
        for _ in range(30):
            _, _, done, info = env.step(np.zeros((4, env.num_actions)))
            assert not info["selection_changed"].any()
        np.testing.assert_array_equal(env.reference.skill[~done], skills[~done])
    finally:
        env.close()


def test_a_bad_skill_set_or_selector_is_refused(tmp_path):
    with pytest.raises(ValueError, match="skill set"):
        ImitationConfig.from_dict({"selector": {"skill_set": "no_such_set"}})
    one = tmp_path / "one.yaml"
    one.write_text("skills:\n  - {name: walk, clip: deepmimic/walk}\n")
    with pytest.raises(ValueError, match="at least two skills"):
        ImitationConfig.from_dict({"num_envs": 1, "selector": {"skill_set": str(one)}})
    twice = tmp_path / "twice.yaml"
    twice.write_text("skills:\n  - {name: walk, clip: deepmimic/walk}\n  - {name: walk, clip: deepmimic/jog}\n")
    with pytest.raises(ValueError, match="repeated"):
        ImitationConfig.from_dict({"num_envs": 1, "selector": {"skill_set": str(twice)}})
    with pytest.raises(ValueError, match="hold_s"):
        ImitationConfig.from_dict({"selector": {"hold_s": [3.0, 1.0]}})
    with pytest.raises(ValueError, match="no strike"):
        ImitationConfig.from_dict({"selector": {}, "strike": {"limb": "right_foot"}})


def test_acrobatics_flips_are_entered_standing_and_left_only_once_landed():
    """Skill set acrobatics: a change that falls due mid-flip waits for the flip's cycle
    to end; a flip is taken up on its entry frames [0, 4) only; the stand takes over at once."""
    cfg = ImitationConfig.from_dict({"num_envs": 16, "episode_start_s": 20.0,
                                     "selector": {"skill_set": "acrobatics", "hold_s": [0.2, 0.3]}})
    env = ImitationEnv(cfg, nthread=1)
    try:
        ref = env.reference
        assert ref.skill_set.skills == ("stand", "backflip", "sideflip", "jump")
        flips = np.array([ref.skill_set.leave_rule(i) == "cycle_end" for i in range(4)])
        assert flips.tolist() == [False, True, True, True]
        env.reset()
        seen_flip_change = seen_stand_change = False
        for _ in range(150):
            before_skill, before_frame = ref.skill.copy(), ref.frame.copy()
            _, _, done, info = env.step(np.zeros((16, env.num_actions)))
            ch = info["selection_changed"] & ~done
            for w in np.flatnonzero(ch):
                was = before_skill[w]
                if flips[was]:
                    # Left at its cycle's end only: the step reached the cycle's last frame.
                    n = ref.num_frames[was]
                    assert (before_frame[w] + 1) % n == n - 1, (w, before_frame[w])
                    seen_flip_change = True
                else:
                    seen_stand_change = True
                if flips[ref.skill[w]]:
                    assert 0 <= ref.frame[w] < 4          # entered standing, before the crouch
            # A due change in a flip mid-air is held: hold ran out but nothing changed.
        assert seen_flip_change and seen_stand_change
    finally:
        env.close()


def test_a_skill_sets_entry_frames_and_leave_rule_are_checked(tmp_path):
    bad = tmp_path / "bad.yaml"
    for entry, reason in (("frames: [4, 2]", "frames must be"), ("leave: landed", "leave must be one of"),
                          ("enter: [0, 4]", "unknown keys")):
        bad.write_text(f"skills:\n  - {{name: stand, clip: deepmimic/stand}}\n"
                       f"  - {{name: backflip, clip: deepmimic/backflip, {entry}}}\n")
        with pytest.raises(ValueError, match=reason):
            ImitationConfig.from_dict({"num_envs": 1, "selector": {"skill_set": str(bad)}})
    bad.write_text("skills:\n  - {name: stand, clip: deepmimic/stand}\n"
                   "  - {name: backflip, clip: deepmimic/backflip, frames: [0, 900]}\n")
    with pytest.raises(ValueError, match="run past"):
        ImitationEnv(ImitationConfig.from_dict({"num_envs": 1, "selector": {"skill_set": str(bad)}}), nthread=1)


def test_the_navigate_task_is_one_file_and_a_config_entry():
    """envs/tasks/navigate.py, named in config: goals around Bob, DeepMimic's reward,
    the direction and distance in the observation, success within the radius."""
    cfg = ImitationConfig.from_dict({"clip": "walk", "num_envs": 4, "episode_start_s": 20.0,
                                     "tasks": [{"kind": "navigate", "distance": [2.0, 5.0], "radius": 0.5}]})
    env = ImitationEnv(cfg, nthread=1)
    try:
        nav = next(t for t in env.tasks if t.name == "navigate")
        obs = env.reset()
        assert env.num_obs == env.obs_builder.size + 3
        a = env.layout.root_qpos
        dist = np.linalg.norm(nav.goal - env.world.qpos[:, a:a + 2], axis=1)
        assert np.all((dist >= 2.0) & (dist <= 5.0))
        np.testing.assert_allclose(obs[:, -1], dist)
        np.testing.assert_allclose(np.linalg.norm(obs[:, -3:-1], axis=1), 1.0)
        # A goal under Bob's pelvis is reached at once, and pays the most.
        nav.goal[0] = env.world.qpos[0, a:a + 2]
        _, _, _, info = env.step(np.zeros((4, env.num_actions)))
        assert info["reached"][0] and not info["reached"][1:].any()
        assert info["terms"]["navigate"][0] > 0.99 > info["terms"]["navigate"][1:].max()
        # Too far from the goal: the episode fails.
        nav.goal[1] = env.world.qpos[1, a:a + 2] + [50.0, 0.0]
        _, _, done, info = env.step(np.zeros((4, env.num_actions)))
        assert done[1] and info["task_failed"][1] and not info["time_up"][1]
    finally:
        env.close()
