"""The styles app's core, ROS-free: a multi-skill policy run by the skill manager as the
training env runs it (the observation with its one-hot, the actions, where a change
starts the new clip), selections refused with the reason, a policy of another skill set
refused, recognition of the clip nearest Bob's motion, and `./bob eval-styles`.

The policy is made here, warm-started from the shipped walk specialist with no training
(`./bob train ... --init walk --max-samples 0`): it walks as the walk does and falls
in the other styles, whatever multi-skill policy ships later."""
import json
import math

import numpy as np
import pytest
import yaml

from bob_description.model import load_bob
from bob_policy.checkpoints.checkpoint import read_meta
from bob_policy.checkpoints.library import policies_dir
from bob_policy.evaluation.recognition import ClipRecognizer
from bob_policy.evaluation.styles_eval import StylesEvalConfig, evaluate_styles, recognition
from bob_policy.skills.manager import SkillManager, SkillState
from bob_policy.skills.styles import StylesConfig, StylesError, check_skill_set, load_styles, start_clip
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.placement import Placement
from bob_sim.core.simulator import BobSimulator
from bob_sim.core.tasks import EventType
from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.matching import local_bodies
from bob_sim.envs.multi_clip import SkillSet
from bob_sim.envs.rotations import heading

DT = 1.0 / 30.0
SKILLS = ["walk", "zombie_walk", "stealthy_walk"]
CONFIG = "src/bob_policy/config/train/walk_styles.yaml"


@pytest.fixture(scope="module")
def styles_policy(tmp_path_factory):
    from pathlib import Path
    from bob_policy.training.train import main as train
    out = tmp_path_factory.mktemp("styles_policy")
    config = Path(__file__).resolve().parents[3] / CONFIG
    assert train([str(config), "--init", str(policies_dir() / "walk"), "--max-samples", "0", "--num-envs", "1",
                  "--out", str(out)]) in (0, None)
    return out / "latest"


def choosing(offset: int, skills: int = 3) -> np.random.Generator:
    """A generator whose first draw in MultiClipReference.after_step (the skill after the
    change: the one before plus 1..n-1) is `offset`: training's change, to a skill chosen here."""
    seed = next(s for s in range(100) if np.random.default_rng(s).integers(1, skills, 1)[0] == offset)
    return np.random.default_rng(seed)


def _state(env, w: int, step: int = 0, episode: int = 1, placement: Placement = Placement()) -> SkillState:
    cur = env.bob_state()
    p = placement
    return SkillState(episode, step, step * DT, p.point_to_world(cur["root_pos"][w]),
                      p.quat_to_world(cur["root_quat"][w]), p.vector_to_world(cur["root_lin_vel"][w]),
                      p.vector_to_world(cur["root_ang_vel"][w]), cur["joint_pos"][w].copy(), cur["joint_vel"][w].copy(),
                      p.point_to_world(cur["body_pos"][w]), np.ones(2, bool))


def _env(folder, n: int, seed: int = 2) -> ImitationEnv:
    from bob_policy.checkpoints.policy import policy_env_config
    return ImitationEnv(policy_env_config(read_meta(folder), num_envs=n, episode_start_s=100, episode_end_s=100,
                                          seed=seed))


def _set(tmp_path, entries, name="other") -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"name": name, "skills": [{"name": s, "clip": c} for s, c in entries]}))
    return str(path)


def test_a_policy_of_another_skill_set_is_refused_with_the_reason(styles_policy, tmp_path):
    meta = read_meta(styles_policy)
    assert check_skill_set(meta, SkillSet.load("walk_styles"), "p")["skills"] == SKILLS
    clips = meta["skill_set"]["clips"]
    swapped = _set(tmp_path, [(SKILLS[1], clips[1]), (SKILLS[0], clips[0]), (SKILLS[2], clips[2])], "swapped")
    with pytest.raises(StylesError, match=r"does not match the app's 'swapped'.*one-hot 0: policy walk"):
        start_clip(StylesConfig(policy=str(styles_policy), skill_set=swapped))
    other_clip = _set(tmp_path, [(SKILLS[0], clips[0]), (SKILLS[1], "deepmimic/jog"), (SKILLS[2], clips[2])])
    with pytest.raises(StylesError, match=r"one-hot 1: policy zombie_walk \(deepmimic/zombie_walk\), app "
                                          r"zombie_walk \(deepmimic/jog\)"):
        load_styles(StylesConfig(policy=str(styles_policy), skill_set=other_clip), DT)
    fewer = _set(tmp_path, [(SKILLS[0], clips[0]), (SKILLS[1], clips[1])], "fewer")
    with pytest.raises(StylesError, match="policy has 3 skills, app 2"):
        start_clip(StylesConfig(policy=str(styles_policy), skill_set=fewer))
    with pytest.raises(StylesError, match="not a multi-skill policy"):
        start_clip(StylesConfig(policy="walk"))
    with pytest.raises(StylesError, match="no multi-skill policy 'no_such_policy'"):
        start_clip(StylesConfig(policy="no_such_policy"))
    with pytest.raises(StylesError, match="initial skill 'fly'"):
        start_clip(StylesConfig(policy=str(styles_policy), initial="fly"))
    assert start_clip(StylesConfig(policy=str(styles_policy), initial="zombie_walk")) == clips[1]


def test_each_style_sees_its_one_hot_and_acts_as_in_training(styles_policy):
    pset, controllers, _ = load_styles(StylesConfig(policy=str(styles_policy)), DT, log=lambda _: None)
    assert pset.names == SKILLS and pset.switch.planted_foot is False
    env = _env(styles_policy, 9)
    obs = env.reset()
    skills = env.reference.skill.copy()
    assert set(skills) == {0, 1, 2}
    # Each world seen as the app sees it: placed elsewhere in the world, turned.
    p = Placement(0.0, 0.0, 0.8, np.array([1.5, -2.0, 0.0]))
    network = controllers["walk"].policy
    for w in range(env.num_envs):
        c = controllers[SKILLS[skills[w]]]
        assert c.policy is network                              # one network for every skill
        frame = int(env.reference.frame[w])
        placement = Placement(frame * DT, 0.0, p.yaw, p.offset)
        s = _state(env, w, placement=p)
        seen = c.observe(s, frame, placement)
        np.testing.assert_allclose(seen, obs[w], atol=1e-9)
        assert seen[-3:].tolist() == np.eye(3)[skills[w]].tolist()
        action = network.act(obs[w][None])[0]
        expected = np.clip(env.reference.next_joint_pos()[w] + env.cfg.action_scale * action, env.lo, env.hi)
        np.testing.assert_allclose(c.act(s, frame, placement, None), expected, atol=1e-9)


def test_a_change_starts_the_new_clip_where_training_would_and_the_ghost_shows_it(styles_policy):
    """Bob mid-walk, zombie_walk selected: the frame, heading and spot the skill manager
    gives the new reference are the training env's own change (MultiClipReference.after_step)
    from the same state, and the simulator's ghost on that reference is training's."""
    pset, controllers, resolved = load_styles(StylesConfig(policy=str(styles_policy)), DT, log=lambda _: None)
    model, layout, _ = load_bob()
    manager = SkillManager(pset, controllers, resolved, DT, layout.body_names)
    env = _env(styles_policy, 1)
    obs = env.reset_at(np.array([0]))              # on the walk (skill 0), its first frame
    first = manager.step(_state(env, 0, step=0))
    assert first.reference.skill == "walk" and first.reference.placement.unmoved
    for k in range(1, 25):                          # walking a while: the walk policy
        obs, _, done, _ = env.step(controllers["walk"].policy.act(obs))
        assert not done.any()
        manager.step(_state(env, 0, step=k))
    assert manager.select(name="zombie_walk") is None
    s = _state(env, 0, step=25)
    result = manager.step(s)
    ref = result.reference
    assert ref.skill == "zombie_walk" and ref.clip == "deepmimic/zombie_walk"
    assert [e.detail for e in result.events if e.type == EventType.SKILL_CHANGED] == ["zombie_walk"]
    # The training env's change from the same state.
    mc = env.reference
    mc.hold[:] = 1
    mc.focus = None               # the next skill as `choosing` says (the config draws it by failure)
    mc.after_step(choosing(1), env.bob_state())
    assert mc.skill[0] == 1 and mc.changed[0]
    frame = int(mc.frame[0])
    assert ref.placement.clip_time == pytest.approx(frame * DT)
    assert math.cos(ref.placement.yaw - mc.turn[0]) == pytest.approx(1.0)
    np.testing.assert_allclose(ref.placement.offset[:2], mc.shift[0, :2], atol=1e-9)
    # ... and the manager's next observation is the env's.
    targets = result.targets
    np.testing.assert_allclose(controllers["zombie_walk"].observe(s, manager.frame(s.time), manager.placement),
                               env.observe()[0], atol=1e-9)
    assert targets.shape == (layout.num_joints,)
    # The ghost the simulator shows on that reference (clip, placement): training's placed reference.
    sim = BobSimulator()
    sim.set_reference(load_clip(resolve_clip(ref.clip)), ref.placement)
    ghost = sim.reference_pose(s.time)
    placed = mc.state()
    np.testing.assert_allclose(ghost.root_pos, placed["root_pos"][0], atol=1e-6)
    assert math.cos(heading(ghost.root_quat) - heading(placed["root_quat"][0])) == pytest.approx(1.0)
    # Placed on Bob: the ghost's pelvis is where his is on the floor, facing his way.
    np.testing.assert_allclose(ghost.root_pos[:2], s.root_pos[:2], atol=1e-9)
    assert math.cos(heading(ghost.root_quat) - heading(s.root_quat)) == pytest.approx(1.0)


@pytest.mark.parametrize("kwargs, reason", [
    ({"one_hot": [1.0, 0.0]}, "one_hot has 2 entries; the policy set has 3 skills"),
    ({"one_hot": [1.0, 1.0, 0.0]}, "not one-hot"),
    ({"one_hot": [0.0, 0.5, 0.0]}, "not one-hot"),
    ({"one_hot": [math.nan, 1.0, 0.0]}, "NaN"),
    ({"name": "moonwalk"}, "unknown skill 'moonwalk'"),
    ({"index": 3}, "skill index 3 out of range 0-2"),
    ({"name": "walk", "index": 1}, "exactly one"),
])
def test_a_bad_selection_is_refused_with_the_reason_and_the_skill_kept(styles_policy, kwargs, reason):
    pset, controllers, resolved = load_styles(StylesConfig(policy=str(styles_policy)), DT, log=lambda _: None)
    manager = SkillManager(pset, controllers, resolved, DT, load_bob()[1].body_names)
    assert manager.select(index=2) is None and manager.wanted == "stealthy_walk"
    why = manager.select(**kwargs)
    assert reason in why and "keeping 'stealthy_walk'" in why
    assert manager.wanted == "stealthy_walk"
    assert [(e.type, reason in e.detail) for e in manager.pending] == [(EventType.REJECTED, True)]


def _window(track, start: int, length: int = 30) -> np.ndarray:
    idx = np.arange(start, start + length)
    i, _ = track.index(idx)
    off = track.offset(idx)
    return local_bodies(track.body_pos[i] + off[:, None], track.root_pos[i] + off, track.root_quat[i])


def test_the_clip_nearest_bobs_motion_is_recognised_and_a_wrong_style_counted_as_such(styles_policy):
    env = _env(styles_policy, 1)
    tracks = env.reference.tracks
    recognizer = ClipRecognizer(tracks)
    for c, t in enumerate(tracks):
        for start in (0, 11, t.num_frames - 3):        # any phase, across the loop's seam too
            bodies = _window(t, start)
            # Turned and moved: the measure is root-relative in Bob's heading frame.
            assert recognizer.nearest(bodies) == c
            assert recognizer.errors(bodies)[c] == pytest.approx(0.0, abs=1e-9)
    # Selected walk, performed zombie_walk: a miss, in the confusion matrix's row for walk.
    windows = [(0, recognizer.nearest(_window(tracks[0], 3))), (0, recognizer.nearest(_window(tracks[1], 3))),
               (2, recognizer.nearest(_window(tracks[2], 40)))]
    r = recognition(windows, SKILLS)
    assert r["fraction"] == pytest.approx(2 / 3) and r["confusion"]["counts"] == [[1, 1, 0], [0, 0, 0], [0, 0, 1]]
    assert r["per_skill"] == {"walk": 0.5, "zombie_walk": None, "stealthy_walk": 1.0}


def test_eval_styles_measures_skills_switches_and_recognition_deterministically(styles_policy):
    cfg = StylesEvalConfig(changes=8, worlds=4, seed=1)
    a = evaluate_styles(styles_policy, cfg, log=lambda _: None)
    b = evaluate_styles(styles_policy, cfg, log=lambda _: None)
    a.pop("wall_s"), b.pop("wall_s")
    assert a == b                                           # deterministic
    json.dumps(a)                                           # plain JSON: what eval-styles writes
    walk, zombie = a["per_skill"]["walk"], a["per_skill"]["zombie_walk"]
    # Warm-started from the walk specialist and not trained: it walks as the specialist does
    # (the same measure as its own ./bob eval) and falls in the other styles.
    assert walk["specialist"]["policy"] == "walk" and walk["specialist"]["ratio"] == pytest.approx(1.0, abs=0.1)
    assert walk["survival"] == 1.0 and walk["tracking_error_cm"]["root_relative"] < 2.0
    assert zombie["survival"] < 0.5 and zombie["tracking_error_cm"]["root_relative"] > 10.0
    # Played through (a loop: a whole cycle from where it started) without a fall.
    assert walk["completed"] == 1.0 and zombie["completed"] < 0.5 and zombie["completed_of"] > 0
    assert a["targets"]["walk.root_relative_cm"]["met"] and not a["targets"]["zombie_walk.root_relative_cm"]["met"]
    sw = a["switches"]
    changes = [m for m in a["selections"] if m["previous"] is not None]
    assert sw["changes"] == len(changes) >= cfg.changes
    assert sw["falls_within_window"] == sum(m["fell"] and m["fell_after_s"] <= 2.0 for m in changes)
    assert set(a["pairs"]) == {f"{x}->{y}" for x in SKILLS for y in SKILLS if x != y}
    assert sum(p["changes"] for p in a["pairs"].values()) == sw["changes"]
    rec = a["recognition"]
    assert rec["windows"] > 0 and rec["per_skill"]["walk"] == 1.0
    assert np.array(rec["confusion"]["counts"]).sum() == rec["windows"]


def test_acrobatics_in_the_app_a_flip_is_left_only_once_it_has_landed(tmp_path):
    """Skill set acrobatics: the stand hands over to a selected flip at once, on the
    flip's entry frames; a selection made mid-flip waits for the flip's cycle to end,
    as training's change does (MultiClipReference with leave: cycle_end)."""
    from pathlib import Path
    from bob_policy.training.train import main as train
    config = Path(__file__).resolve().parents[3] / "src/bob_policy/config/train/acrobatics.yaml"
    assert train([str(config), "--max-samples", "0", "--num-envs", "1", "--out", str(tmp_path)]) in (0, None)
    folder = tmp_path / "latest"
    pset, controllers, resolved = load_styles(StylesConfig(policy=str(folder), skill_set="acrobatics"), DT,
                                              log=lambda _: None)
    assert pset.initial == "stand" and pset.skill("backflip").leave_frames is not None
    model, layout, _ = load_bob()
    manager = SkillManager(pset, controllers, resolved, DT, layout.body_names)
    env = _env(folder, 1)
    env.reset_at(np.array([0]))                    # standing: skill 0, its first frame
    manager.step(_state(env, 0, step=0))
    assert manager.select(name="backflip") is None
    manager.step(_state(env, 0, step=1))
    assert manager.current == "backflip" and 0 <= manager.frame(DT) < 4
    n = controllers["backflip"].track.num_frames
    assert manager.select(name="stand") is None    # mid-flip: held
    left_on = None
    for k in range(2, 3 * n):
        on = int(controllers["backflip"].index(manager.frame(k * DT)))    # the flip's frame at this step
        manager.step(_state(env, 0, step=k))
        if manager.current == "stand":
            left_on = on
            break
    assert left_on == n - 1, (left_on, n)          # the cycle's last frame: landed
