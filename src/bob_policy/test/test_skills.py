"""Skills at run time, ROS-free: policy sets, selections, the skill manager driving the
simulator core, and the strike policy's observation against the training env's."""
import math
from dataclasses import replace

import numpy as np
import pytest
import yaml

from bob_policy.skills.manager import SelectionError, SkillManager, SkillState, StrikeInput, parse_selection
from bob_policy.skills.policy_sets import PolicySet, PolicySetError, SkillSpec, load_policy_set, resolve_skill
from bob_policy.skills.skill_controllers import PolicySkill, load_skills
from bob_policy.skills.skill_loop import SkillLoop
from bob_sim.core.placement import Placement
from bob_sim.core.strike_points import next_strike
from bob_sim.core.tasks import EventType, GoalType
from bob_sim.envs.rotations import heading

DT = 1.0 / 30.0

# Clip-tracking only, so the tests do not depend on which policies are trained yet.
STAND_INS = {
    "name": "stand_ins", "initial": "walk",
    "skills": [
        {"name": "walk", "use": ["no_such_walk_policy", "clip_tracking:deepmimic/walk"]},
        {"name": "spinkick", "use": ["clip_tracking:deepmimic/spinkick"], "strike": "right_foot"},
        {"name": "step", "use": ["clip_tracking:deepmimic/walk"], "strike": "left_foot"},
    ]}


@pytest.mark.parametrize("name", ["strike", "strike_kick_stand_in", "strike_approach"])
def test_the_shipped_policy_sets_load_and_their_policies_resolve(name):
    pset = load_policy_set(name)
    assert pset.names[:2] == ["walk", "spinkick"] and pset.initial == "walk"
    assert pset.skill("spinkick").strike == "right_foot" and pset.skill("punch").frames == (0, 16)
    # Every shipped policy a set names is there: nothing falls back for want of a file.
    for spec in pset.skills:
        r = resolve_skill(spec)
        assert not r.notes, (spec.name, r.notes)
        assert r.stand_in == (r.kind == "clip_tracking")


@pytest.mark.parametrize("change, message", [
    ({"skills": []}, "no skills"),
    ({"initial": "fly"}, "initial skill 'fly'"),
    ({"colour": "red"}, "unknown keys"),
    ({"skills": [{"name": "a", "use": ["x"]}, {"name": "a", "use": ["y"]}]}, "repeat"),
    ({"skills": [{"name": "a"}]}, "needs a name and a `use` list"),
    ({"switch": {"max_wiat": 1}}, "switch: unknown keys"),
    ({"recover_after_fall": -1}, "recover_after_fall must be"),
    ({"recover_after_fall": "soon"}, "recover_after_fall must be"),
    ({"skills": [{"name": "a", "use": ["x"], "leave_speed_error": 0}]}, "leave_speed_error must be a speed"),
    ({"skills": [{"name": "a", "use": ["x"], "resync_drift": "far"}]}, "resync_drift must be a distance"),
    ({"approach": {"walk": "walk", "left": "walk"}}, r"approach: needs the skills \['right'\]"),
    ({"approach": {"walk": "walk", "left": "walk", "right": "fly"}}, "approach: right 'fly' is not a skill of the set"),
    ({"approach": {"walk": "walk", "left": "spinkick", "right": "walk"}}, "left 'spinkick' is not a walking skill"),
    ({"approach": {"walk": "walk", "left": "walk", "right": "walk", "band_deg": 200}}, "band_deg must be a number"),
    ({"approach": {"walk": "walk", "left": "walk", "right": "walk", "reach": "near"}}, "reach must be a number"),
    ({"approach": {"walk": "walk", "left": "walk", "right": "walk", "speed": 2}}, "approach: unknown keys"),
])
def test_a_bad_policy_set_says_why(change, message):
    with pytest.raises(PolicySetError, match=message):
        PolicySet.from_dict({**STAND_INS, **change})


def test_a_policy_set_that_extends_another_states_only_what_differs(tmp_path):
    base, variant = load_policy_set("strike"), load_policy_set("strike_kick_stand_in")
    assert base.skill("spinkick").use[0] == "spinkick_strike"
    kick, base_kick = variant.skill("spinkick"), base.skill("spinkick")
    assert variant.name == "strike_kick_stand_in" and kick.use == ("clip_tracking:deepmimic/spinkick",)
    # A skill's keys the variant names are its own; the others are the base's.
    assert kick.leave_frames == (0, 8) and base_kick.leave_frames == (3, 5)
    assert (kick.strike, kick.leave_speed_error) == (base_kick.strike, base_kick.leave_speed_error) == ("right_foot", 0.3)
    assert [s for s in variant.skills if s.name != "spinkick"] == [s for s in base.skills if s.name != "spinkick"]
    assert (variant.initial, variant.switch, variant.recover_after_fall) == (base.initial, base.switch,
                                                                            base.recover_after_fall)
    # A new skill is added after the base's; a loop of extends is refused.
    (tmp_path / "plus.yaml").write_text(yaml.safe_dump({
        "extends": "strike", "name": "plus", "skills": [{"name": "step", "use": ["clip_tracking:deepmimic/walk"]}]}))
    assert load_policy_set(str(tmp_path / "plus.yaml")).names == base.names + ["step"]
    (tmp_path / "a.yaml").write_text(yaml.safe_dump({"extends": str(tmp_path / "b.yaml"), "name": "a"}))
    (tmp_path / "b.yaml").write_text(yaml.safe_dump({"extends": str(tmp_path / "a.yaml"), "name": "b"}))
    with pytest.raises(PolicySetError, match="extends .* again"):
        load_policy_set(str(tmp_path / "a.yaml"))


def test_a_missing_policy_falls_back_to_its_stand_in():
    r = resolve_skill(SkillSpec("walk", ("no_such_walk_policy", "clip_tracking:deepmimic/walk")))
    assert r.kind == "clip_tracking" and r.stand_in and r.clip == "deepmimic/walk"
    assert "no_such_walk_policy" in r.notes[0]
    with pytest.raises(PolicySetError, match="no_such_clip"):
        resolve_skill(SkillSpec("x", ("no_such_policy", "clip_tracking:no_such_clip")))


@pytest.mark.parametrize("name, index, one_hot, expected", [
    ("spinkick", -1, [], "spinkick"), ("", 2, [], "step"), ("", -1, [0, 1.0, 0], "spinkick")])
def test_a_selection_names_one_skill(name, index, one_hot, expected):
    assert parse_selection(name, index, one_hot, ["walk", "spinkick", "step"]) == expected


@pytest.mark.parametrize("name, index, one_hot, message", [
    ("", -1, [], "exactly one"), ("walk", 1, [], "exactly one"), ("fly", -1, [], "unknown skill"),
    ("", 3, [], "out of range"), ("", -2, [], "out of range"), ("", -1, [1, 0], "2 entries"),
    ("", -1, [1, 1, 0], "not one-hot"), ("", -1, [0.5, 0, 0], "not one-hot"),
    ("", -1, [math.nan, 1, 0], "not one-hot")])
def test_a_bad_selection_is_refused_with_the_reason(name, index, one_hot, message):
    with pytest.raises(SelectionError, match=message):
        parse_selection(name, index, one_hot, ["walk", "spinkick", "step"])


# -- the manager driving the simulator core -----------------------------------------------
Loop = SkillLoop


@pytest.fixture(scope="module")
def loop_set():
    return PolicySet.from_dict(STAND_INS)


def test_a_selection_switches_phase_matched_and_placed_on_bob(loop_set):
    loop = Loop(loop_set)
    loop.run(0.5)
    assert loop.skills() == ["walk"] and loop.references[0].placement.unmoved
    assert any("no_such_walk_policy" in p for p in loop.problems)
    before = loop.state()
    assert loop.manager.select("spinkick") is None
    assert loop.run(1.5, until=lambda: loop.manager.current == "spinkick")
    ref = loop.references[-1]
    assert ref.skill == "spinkick" and ref.stand_in is True and ref.controller == "clip_tracking:deepmimic/spinkick"
    # The new reference starts where Bob is (the state it switched on), facing where he faces.
    at = loop.last_state
    placed = loop.sim.reference_pose(ref.time)
    assert at.time == pytest.approx(ref.time)
    assert np.linalg.norm(placed.root_pos[:2] - at.root_pos[:2]) < 1e-9
    assert abs(math.remainder(heading(placed.root_quat) - heading(at.root_quat), 2 * math.pi)) < 1e-9
    assert at.time - before.time < 1.0 + 1e-6          # at a planted foot, or after max_wait at most


def test_a_strike_goal_on_the_reference_path_is_hit_and_bob_goes_back(loop_set):
    loop = Loop(loop_set)
    loop.manager.select("spinkick")
    loop.run(1.0, until=lambda: loop.manager.current == "spinkick")
    foot = loop.sim.layout.body_names.index("right_foot")
    track = loop.controllers["spinkick"].track
    # Sent shortly before the strike, where the reference's foot will be (as a script does).
    while True:
        when, position = next_strike(track, loop.manager.placement, foot, loop.sim.time, 0.1)
        if when - loop.sim.time <= 0.3:
            break
        loop.run(DT)
    assert loop.goal("right_foot", position) is None
    loop.run(1.0, until=lambda: any(e.type == EventType.HIT for _, e in loop.events))
    hits = [e for _, e in loop.events if e.type == EventType.HIT]
    assert len(hits) == 1 and hits[0].goal_id == "g1" and hits[0].value >= 1.5
    loop.run(1.5, until=lambda: loop.manager.current == "walk")
    assert loop.skills() == ["walk", "spinkick", "walk"]


def test_a_strike_goal_selects_the_skill_of_its_limb_and_same_clip_skills_keep_the_reference(loop_set):
    loop = Loop(loop_set)
    loop.run(0.3)
    placement = loop.manager.placement
    assert loop.goal("left_foot", (5.0, 0.0, 0.1)) is None
    assert loop.manager.wanted == "step"
    loop.run(1.0, until=lambda: loop.manager.current == "step")
    assert loop.manager.placement is placement and "same reference clip" in loop.log[-1]


def test_bad_input_is_refused_and_the_skill_kept(loop_set):
    loop = Loop(loop_set)
    loop.run(0.2)
    assert "unknown skill" in loop.manager.select("fly")
    assert "not one-hot" in loop.manager.select(one_hot=[1, 1, 0])
    assert "no available skill" in loop.goal("right_hand", (0.5, 0, 1.2))
    assert "NaN" in loop.goal("right_foot", (math.nan, 0, 1.3))      # the simulator says so with an event
    assert "unreachable" in loop.goal("right_foot", (1e3, 0, 1.3))
    loop.run(0.2)
    rejected = [e.detail for _, e in loop.events if e.type == EventType.REJECTED]
    assert len(rejected) == 3 and loop.manager.current == loop.manager.wanted == "walk"


def test_a_new_episode_starts_on_the_initial_skill_again(loop_set):
    loop = Loop(loop_set)
    loop.manager.select("spinkick")
    loop.run(1.5, until=lambda: loop.manager.current == "spinkick")
    loop.manager.select("walk")          # and then the simulator restarts: episode and steps from 0
    loop.sim.reset("clip")
    loop.run(0.1)
    assert loop.manager.current == "walk" and loop.references[-1].episode == loop.sim.episode
    assert loop.references[-1].step == 0 and loop.skills()[-1] == "walk"
    assert any(line.startswith(f"episode {loop.sim.episode}") for line in loop.log)


def test_a_fallen_bob_is_put_back_on_his_feet_and_walks_on():
    """Shoved over while walking (the shipped walk policy), Bob lies for
    `recover_after_fall` s, then the walk restarts where he lies and he walks on."""
    pset = PolicySet.from_dict({"name": "recovering", "initial": "walk", "recover_after_fall": 1.0,
                                "skills": [{"name": "walk", "use": ["walk"]},
                                           {"name": "stroll", "use": ["walk"]}]})
    loop = Loop(pset)
    assert loop.resolved["walk"].kind == "policy"
    loop.run(1.0)
    loop.sim.data.qvel[loop.sim.layout.root_qvel + 1] += 6.0      # a 6 m/s shove sideways
    assert loop.run(3.0, until=lambda: any(e.type == EventType.FALL for _, e in loop.events))
    fell_at = next(t for t, e in loop.events if e.type == EventType.FALL)
    # A skill selected while he lies is switched to only once he is back on his feet.
    loop.manager.select("stroll")
    assert loop.run(2.0, until=lambda: any(e.type == EventType.RESPAWN for _, e in loop.events))
    back_at, back = next((t, e) for t, e in loop.events if e.type == EventType.RESPAWN)
    assert back.detail == "walk" and back_at - fell_at == pytest.approx(1.0, abs=2 * DT)
    respawned = [r for r in loop.references if r.respawn]
    assert len(respawned) == 1 and respawned[0].skill == "walk" and respawned[0].time == pytest.approx(back_at)
    # Put on the walk's reference where he lay: his pelvis on its root, upright, facing his heading.
    s = loop.state()
    assert np.linalg.norm(s.root_pos[:2] - np.asarray(back.position)[:2]) < 0.3
    # (one control step after he was put on it)
    assert np.linalg.norm(loop.sim.reference_pose().root_pos - s.root_pos) < 0.03 and s.root_pos[2] > 0.7
    # The skill selected while he lay followed once he was on his feet (here at once).
    assert loop.manager.current == "stroll" or loop.run(1.0, until=lambda: loop.manager.current == "stroll")
    assert [t >= back_at - 1e-9 for t, e in loop.events
            if e.type == EventType.SKILL_CHANGED and e.detail == "stroll"] == [True]
    loop.manager.select("walk")
    assert loop.run(1.0, until=lambda: loop.manager.current == "walk")
    falls = sum(e.type == EventType.FALL for _, e in loop.events)
    loop.run(4.0)
    assert sum(e.type == EventType.FALL for _, e in loop.events) == falls      # and walks on
    assert loop.state().root_pos[2] > 0.7


# -- the strike policy's observation is the training env's ------------------------------------
@pytest.fixture(scope="module")
def strike_policy(tmp_path_factory):
    import torch

    from bob_policy.checkpoints.checkpoint import save_checkpoint
    from bob_policy.ppo.networks import ActorCritic
    from bob_policy.training.train import TrainConfig, policy_metadata
    from bob_sim.envs.imitation import ImitationEnv

    root = tmp_path_factory.mktemp("strike_policy")
    cfg_path = root / "tiny_strike.yaml"
    cfg_path.write_text(yaml.safe_dump({
        "name": "tiny_strike", "env": {"clip": "deepmimic/spinkick", "num_envs": 1, "action_scale": 0.2,
                                       "strike": {"limb": "right_foot", "distance": [0.45, 0.75],
                                                  "bearing": 2.64}},
        "ppo": {"actor_hidden": [32, 32], "critic_hidden": [32, 32]}, "run": {"seed": 3}}))
    cfg = TrainConfig.load(cfg_path)
    env = ImitationEnv(cfg.env)
    torch.manual_seed(0)
    model = ActorCritic(env.num_obs, env.num_actions, (32, 32), (32, 32))
    with torch.no_grad():
        for p in model.actor.parameters():      # actions that matter, not the near-zero initial ones
            p.normal_(0.0, 0.3)
    folder = save_checkpoint(root / "policy", model, policy_metadata(cfg, env))
    return folder, env


def test_a_strike_policy_sees_and_acts_as_in_training(strike_policy):
    from bob_description.model import load_bob
    folder, env = strike_policy
    model, layout, _ = load_bob()
    skill = PolicySkill(folder, model, layout, DT)
    assert skill.takes_strike and skill.policy.meta["observation"]["size"] == skill.obs.size + 4
    frame = 9
    obs_env = env.reset_at(np.array([frame]))[0]
    cur = env.bob_state()
    target, hit = env.strike.target[0].copy(), bool(env.strike.hit[0])
    # The same moment seen in a world where the clip was placed elsewhere, turned:
    p = Placement(frame * DT, 4.0, 1.1, np.array([2.0, -1.0, 0.0]))
    s = SkillState(1, 120, 4.0, p.point_to_world(cur["root_pos"][0]), p.quat_to_world(cur["root_quat"][0]),
                   p.vector_to_world(cur["root_lin_vel"][0]), p.vector_to_world(cur["root_ang_vel"][0]),
                   cur["joint_pos"][0], cur["joint_vel"][0], p.point_to_world(cur["body_pos"][0]), np.ones(2, bool))
    strike = StrikeInput(p.point_to_world(target), hit)
    np.testing.assert_allclose(skill.observe(s, frame, p, strike), obs_env, atol=1e-9)
    # ... and its PD targets are the training env's: next reference frame + scaled action, clipped.
    action = skill.policy.act(obs_env[None])[0]
    i_next, _ = env.ref.index(np.array([frame + 1]))
    expected = np.clip(env.ref.joint_pos[i_next[0]] + env.cfg.action_scale * action, env.lo, env.hi)
    np.testing.assert_allclose(skill.act(s, frame, p, strike), expected, atol=1e-9)
    with pytest.raises(ValueError, match="strike input"):
        skill.observe(s, frame, p, None)


def test_a_strike_policy_with_no_goal_is_shown_the_target_training_would_show(strike_policy):
    """No goal open (a kick selected by /skill_select alone): the target training would
    draw for the next strike, in the middle of its distribution, kept until training
    would replace it; training never showed the policy no target at all."""
    from bob_description.model import load_bob
    from bob_sim.envs.rotations import heading
    folder, env = strike_policy
    model, layout, _ = load_bob()
    skill = PolicySkill(folder, model, layout, DT)
    env.reset_at(np.array([0]))
    cur = env.bob_state()
    root_pos, root_quat = cur["root_pos"][0], cur["root_quat"][0]
    target, at = skill.idle_target(None, 0, root_pos, root_quat)
    k, n, ref = env.strike.strike_frame, env.ref.num_frames, env.ref
    assert at == k
    # Bob stands on the reference: the target is 0.6 m (the middle of 0.45-0.75) from
    # where the reference pelvis will be at the strike, on the bearing, 1.35 m high.
    anchor = root_pos + (ref.root_pos[k] - ref.root_pos[0])
    off = target[:2] - anchor[:2]
    assert np.linalg.norm(off) == pytest.approx(0.6) and target[2] == pytest.approx(1.35)
    turn = np.arctan2(off[1], off[0]) - heading(ref.root_quat[0]) - 2.64
    assert np.cos(turn) == pytest.approx(1.0)
    # The training env's own (random) target sits around the same spot.
    assert 0.45 <= np.linalg.norm(env.strike.target[0, :2] - anchor[:2]) <= 0.75
    # Kept until training would replace it (respawn_after_s after the strike), then the next strike's.
    respawn = env.strike.respawn_frames
    assert skill.idle_target((target, at), k + respawn, root_pos, root_quat)[1] == k
    assert skill.idle_target((target, at), k + respawn + 1, root_pos, root_quat)[1] == k + n


def test_a_policy_that_does_not_load_is_passed_over_with_the_reason(strike_policy, tmp_path):
    import shutil
    folder, _ = strike_policy
    broken = tmp_path / "broken"
    broken.mkdir()
    shutil.copy(folder / "policy.json", broken / "policy.json")          # metadata, but no weights
    pset = PolicySet.from_dict({"name": "b", "skills": [
        {"name": "kick", "use": [str(broken), "clip_tracking:deepmimic/spinkick"], "strike": "right_foot"},
        {"name": "gone", "use": ["no_such_policy", "clip_tracking:no_such_clip"]}]})
    controllers, resolved, problems = load_skills(pset, DT, log=lambda _: None)
    assert resolved["kick"].kind == "clip_tracking" and resolved["kick"].stand_in
    assert any("no weights" in p for p in problems) and any("'gone' left out" in p for p in problems)
    assert set(controllers) == {"kick"}
    with pytest.raises(PolicySetError, match="no policy set 'no_such_set'"):
        load_policy_set("no_such_set")



def test_a_clip_tracking_skill_asks_for_its_root_to_be_carried_and_a_policy_does_not(strike_policy):
    folder, _ = strike_policy
    pset = PolicySet.from_dict({"name": "mixed", "initial": "walk", "skills": [
        {"name": "walk", "use": ["clip_tracking:deepmimic/walk"]},
        {"name": "kick", "use": [str(folder)], "strike": "right_foot"}]})
    loop = Loop(pset)
    loop.run(0.3)
    assert loop.references[-1].hold_root
    loop.manager.select("kick")
    loop.run(1.0, until=lambda: loop.manager.current == "kick")
    assert loop.references[-1].skill == "kick" and not loop.references[-1].hold_root
    assert loop.handovers == [loop.references[-1].time]          # the command waited for the handed-over state


def test_a_one_shot_skill_is_left_only_once_its_motion_is_done():
    pset = PolicySet.from_dict({
        "name": "punching", "initial": "walk",
        "skills": [{"name": "walk", "use": ["clip_tracking:deepmimic/walk"]},
                   {"name": "punch", "use": ["clip_tracking:deepmimic/punch"], "strike": "right_hand",
                    "frames": [0, 16], "leave_frames": [36, 65]}]})
    loop = Loop(pset)
    loop.manager.select("punch")
    assert loop.run(1.5, until=lambda: loop.manager.current == "punch")
    loop.manager.select("walk")             # at once: the punch has not been thrown yet
    assert loop.run(2.0, until=lambda: loop.manager.current == "walk")
    left_at = loop.manager.frame(loop.last_state.time)     # the walk's frame now; the punch's was:
    punch = [r for r in loop.references if r.skill == "punch"][-1]
    punch_frame = (loop.last_state.time - punch.time) / DT + punch.placement.clip_time_at(punch.time) / DT
    assert punch_frame >= 36 - 1e-6 and left_at >= 0
    # Unasked, it goes back to the walk from there too, not at the clip's end (frame 64).
    loop.manager.select("punch")
    assert loop.run(2.0, until=lambda: loop.manager.current == "punch")
    punch = loop.references[-1]
    assert loop.run(2.5, until=lambda: loop.manager.current == "walk")
    frame = (loop.last_state.time - punch.time + punch.placement.clip_time_at(punch.time)) / DT
    assert 36 - 1e-6 <= frame < 64              # leave_frames, then a planted foot: before the clip ends
    with pytest.raises(PolicySetError, match="leave_frames"):
        PolicySet.from_dict({"name": "x", "skills": [{"name": "a", "use": ["walk"], "leave_frames": [5, 5]}]})


class Stumbling(SkillLoop):
    """The loop, with Bob's root velocity as the manager sees it off by `push` (m/s)."""
    push = np.zeros(3)

    def state(self) -> SkillState:
        s = super().state()
        return replace(s, root_lin_vel=np.asarray(s.root_lin_vel) + self.push)


def _left_kick_on(loop) -> float:
    """The kick's reference frame (within its cycle) on the step the walk took over."""
    kick = [r for r in loop.references if r.skill == "spinkick"][-1]
    frame = round((loop.last_state.time - kick.time + kick.placement.clip_time_at(kick.time)) / DT)
    return frame % loop.controllers["spinkick"].track.num_frames


def test_a_skill_off_its_reference_is_held_until_bob_moves_as_it_does_at_most_max_hold():
    pset = PolicySet.from_dict({
        "name": "kicking", "initial": "walk", "switch": {"max_hold": 3.0},
        "skills": [{"name": "walk", "use": ["clip_tracking:deepmimic/walk"]},
                   {"name": "spinkick", "use": ["clip_tracking:deepmimic/spinkick"], "strike": "right_foot",
                    "leave_frames": [3, 5], "leave_speed_error": 0.3}]})
    loop = Stumbling(pset)

    def kick_then_ask_for_walk(push) -> float:
        loop.manager.select("spinkick")
        assert loop.run(2.0, until=lambda: loop.manager.current == "spinkick")
        loop.push = np.asarray(push, float)
        loop.manager.select("walk")
        return loop.last_state.time

    # Moving as its reference does (a stand-in's carried root), the kick is left on its window.
    kick_then_ask_for_walk([0.0, 0.0, 0.0])
    assert loop.run(1.5, until=lambda: loop.manager.current == "walk")
    assert 3 <= _left_kick_on(loop) < 5
    # 1 m/s off its reference: held over its leave window, cycle after cycle ...
    kick_then_ask_for_walk([1.0, 0.0, 0.0])
    assert not loop.run(2.0, until=lambda: loop.manager.current == "walk")     # over 1.5 cycles
    # ... until Bob moves as it does again, then on its window.
    loop.push = np.zeros(3)
    assert loop.run(1.5, until=lambda: loop.manager.current == "walk")
    assert 3 <= _left_kick_on(loop) < 5
    # Never back on it: left all the same, on its window once max_hold has passed.
    asked = kick_then_ask_for_walk([0.0, 1.0, 0.0])
    assert loop.run(5.0, until=lambda: loop.manager.current == "walk")
    waited = loop.last_state.time - asked
    assert 3.0 - DT <= waited < 3.0 + 1.3 and 3 <= _left_kick_on(loop) < 5


def test_between_two_strike_skills_bob_walks_first_for_min_run():
    skills = [{"name": "walk", "use": ["clip_tracking:deepmimic/walk"]},
              {"name": "spinkick", "use": ["clip_tracking:deepmimic/spinkick"], "strike": "right_foot"},
              {"name": "punch", "use": ["clip_tracking:deepmimic/punch"], "strike": "right_hand", "frames": [0, 16]}]
    for via, expected in ((True, ["walk", "spinkick", "walk", "punch"]), (False, ["walk", "spinkick", "punch"])):
        loop = Loop(PolicySet.from_dict({"name": "x", "initial": "walk", "skills": skills,
                                         "switch": {"via_initial": via, "min_run": 0.5}}))
        loop.manager.select("spinkick")
        assert loop.run(2.0, until=lambda: loop.manager.current == "spinkick")
        loop.manager.select("punch")
        assert loop.run(3.0, until=lambda: loop.manager.current == "punch")
        assert loop.skills() == expected
        starts = [t for t, e in loop.events if e.type == EventType.SKILL_CHANGED]
        assert min(b - a for a, b in zip(starts[1:], starts[2:])) >= 0.5 - 1e-6     # each ran min_run
    with pytest.raises(PolicySetError, match="via_initial must be true or false"):
        PolicySet.from_dict({"name": "x", "skills": skills, "switch": {"via_initial": "yes"}})


def test_a_walk_that_drifts_off_its_reference_has_it_placed_on_him_again_phase_kept():
    """The shipped walk, its reference 15 cm from Bob (he is moved aside): at his next
    planted foot the reference is placed on him again, its phase unchanged, with no
    SKILL_CHANGED (the skill goes on), and he walks on."""
    pset = PolicySet.from_dict({"name": "walking", "initial": "walk",
                                "skills": [{"name": "walk", "use": ["walk"], "resync_drift": 0.1}]})
    loop = SkillLoop(pset)
    assert loop.resolved["walk"].kind == "policy"
    loop.run(1.0)
    placed = len(loop.references)
    loop.sim.data.qpos[loop.sim.layout.root_qpos + 1] += 0.15
    before = loop.manager.placement
    assert loop.run(1.0, until=lambda: len(loop.references) > placed)
    ref, s = loop.references[-1], loop.last_state
    assert ref.skill == "walk" and not ref.respawn and loop.skills()[-1] == "walk"
    assert not [e for t, e in loop.events if e.type == EventType.SKILL_CHANGED and t > 0.5]
    track = loop.controllers["walk"].track
    frame = loop.manager.frame(s.time)
    assert ref.placement.clip_time_at(s.time) == pytest.approx(before.clip_time_at(s.time))
    i = frame % track.num_frames
    root = ref.placement.point_to_world(track.root_pos[i] + track.offset(np.array([frame]))[0])
    assert np.linalg.norm((root - s.root_pos)[:2]) < 1e-6
    assert abs(heading(ref.placement.quat_to_world(track.root_quat[i])) - heading(s.root_quat)) < 1e-6
    loop.run(3.0)
    assert not any(e.type == EventType.FALL for _, e in loop.events) and loop.state().root_pos[2] > 0.7


def test_the_switch_evaluation_counts_each_switch_and_strike(tmp_path):
    from bob_policy.evaluation.switch_eval import evaluate_switches
    path = tmp_path / "stand_ins.yaml"
    path.write_text(yaml.safe_dump({**STAND_INS, "skills": STAND_INS["skills"][:2]}))
    r = evaluate_switches(str(path), strikes=2, walk_s=1.0, seed=1, log=lambda _: None)
    assert r["stand_ins"] == ["walk", "spinkick"] and r["strikes"]["spinkick"]["targets"] == 2
    there, back = r["switches"]["walk -> spinkick"], r["switches"]["spinkick -> walk"]
    assert there["switches"] == back["switches"] == 2
    # Stand-ins carry their root and track their reference: a target on its path is hit.
    assert r["strikes"]["spinkick"]["hits"] >= 1 and r["falls"] == 0
    assert there["fell_after_s"] == back["fell_after_s"] == []


def test_an_input_that_comes_before_the_state_it_was_sent_on_applies_after_that_state():
    """The policy node's EarlyInputs: a selection (stamped with the state it was sent on)
    or a goal for now (stamped 1 us after it) applies to the state after that one,
    whether it reached the policy node before that state or after."""
    from bob_policy.nodes.policy_node import EarlyInputs

    def applied_on(sent_on, arrives_after):
        """The state (index) an input sent on state `sent_on` applies to, arriving after
        the policy node answered state `arrives_after`."""
        early = EarlyInputs(DT)
        for k in range(arrives_after + 1):
            assert early.due(k * DT) == []
        if not early.hold(sent_on, "x"):
            return arrives_after + 1                    # at once: from the next state answered
        for k in range(arrives_after + 1, arrives_after + 5):
            if early.due(k * DT) == ["x"]:
                return k
    for stamp in (10 * DT, 10 * DT + 1e-6):            # a selection; a goal for now
        assert applied_on(stamp, arrives_after=9) == 11         # before state 10 was answered: held
        assert applied_on(stamp, arrives_after=10) == 11        # after: at once
    early = EarlyInputs(DT)
    early.answered = 10 * DT
    assert not early.hold(50.0, "far ahead")                    # a goal for later, a wall-clock stamp
    assert not early.hold(10 * DT + 0.3, "scheduled")          # a goal 0.3 s ahead selects its skill at once
    # A new episode's first state (time went back), sent on before this node answered it.
    assert early.hold(0.0, "new episode")
    assert early.due(0.0) == [] and early.due(DT) == ["new episode"]
    # Never held longer than a control step past its stamp (a state it waited for was skipped).
    early.answered = 20 * DT
    assert early.hold(21 * DT, "skipped")
    assert early.due(23 * DT) == ["skipped"]
    # A goal stamped for the next state, held, applies on the state that names it (the
    # simulator watches it from there), not a step later.
    from bob_interfaces.msg import TaskGoal
    early = EarlyInputs(DT)
    early.answered = 10 * DT
    goal = TaskGoal(id="kick1")
    assert early.hold(11 * DT, goal)
    assert early.take_goal("") == [] and early.take_goal("other") == [] and early.take_goal("kick1") == [goal]
    assert early.due(11 * DT) == [] and early.due(12 * DT) == []


def test_a_state_waits_for_the_goal_it_names_and_for_the_end_of_the_goal_it_no_longer_names(monkeypatch):
    from bob_policy.nodes import policy_node
    from bob_policy.nodes.policy_node import TaskSync
    clock = [100.0]
    monkeypatch.setattr(policy_node.time, "monotonic", lambda: clock[0])
    sync = TaskSync()
    assert sync.wait_for("", None) == ""                     # no goal anywhere
    assert sync.wait_for("kick1", None) == "goal"            # the simulator has it, this node not yet
    sync.seen.add("kick1")
    assert sync.wait_for("kick1", "kick1") == ""             # now both: answered, and it is watched
    assert sync.wait_for("", "kick1") == "end"               # the simulator ended it; its event is on its way
    assert sync.wait_for("", None) == ""                     # the event came: the node pursues none
    sync.seen.update({"a", "b"})
    assert sync.wait_for("a", "a") == ""
    assert sync.wait_for("b", "a") == ""                     # replaced by another: no end event to wait for
    # A goal named, never received: waited for MAX_WAIT_S of wall clock, later states included.
    assert sync.wait_for("lost", None) == "goal"
    clock[0] += TaskSync.MAX_WAIT_S / 2
    assert sync.wait_for("lost", None) == "goal"
    clock[0] += TaskSync.MAX_WAIT_S
    assert sync.wait_for("lost", None) == "late"
    assert sync.wait_for("lost", None) == ""                 # and not again


def _approach_loop():
    from dataclasses import replace
    from bob_policy.skills.skill_loop import SkillLoop
    loop = SkillLoop(replace(load_policy_set("strike_approach"), recover_after_fall=0.0))
    loop.run(1.0)
    return loop


def _around(loop, forward: float, left: float, z: float = 1.3) -> np.ndarray:
    s = loop.state()
    h = float(heading(np.asarray(s.root_quat)[None])[0])
    return np.array([s.root_pos[0] + forward * np.cos(h) - left * np.sin(h),
                     s.root_pos[1] + forward * np.sin(h) + left * np.cos(h), z])


def test_a_strike_goal_out_of_reach_is_walked_over_to_turning_toward_it_then_struck():
    """strike_approach: a target 4 m behind Bob is turned toward (the way to it is more
    than band_deg off his heading), and struck by the punch once he is there; a set
    without `approach` sends the same goal to the punch at once."""
    loop = _approach_loop()
    m = loop.manager
    assert m.approach is not None
    target = _around(loop, -4.0, 0.5)
    assert loop.goal("right_hand", target, goal_id="behind", timeout=20.0) is None
    assert m.wanted == "walk"                   # nothing switches before the next state
    loop.run(1.0 / 30)
    assert m.wanted in ("turn_left", "turn_right")
    struck = loop.run(20.0, until=lambda: m.current == "punch")
    assert struck, "the punch never took over"
    s = loop.state()
    assert np.linalg.norm(target[:2] - s.root_pos[:2]) < 2.0       # he walked over first
    ran = loop.skills()
    assert ran.index("punch") > max(ran.index("turn_left") if "turn_left" in ran else -1,
                                    ran.index("turn_right") if "turn_right" in ran else -1)
    strike = load_policy_set("strike")
    plain = SkillManager(strike, {k: m.controllers[k] for k in strike.names},
                         {k: m.resolved[k] for k in strike.names}, m.dt, loop.sim.layout.body_names,
                         world_strike=loop.sim.config.strike)
    plain.set_goal(GoalType.STRIKE, target, 0.2, "right_hand", 0.0, 20.0, "behind")
    assert plain.wanted == "punch" and plain.approach is None


def test_a_selection_while_bob_walks_over_stops_the_walking_over():
    loop = _approach_loop()
    m = loop.manager
    loop.goal("right_hand", _around(loop, -6.0, 0.0), goal_id="far", timeout=30.0)
    loop.run(0.2)
    assert m.wanted in ("turn_left", "turn_right")
    assert m.select(name="walk") is None
    loop.run(2.0)
    assert m.wanted == "walk" and m.current == "walk" and m.goal is not None   # the goal stays open


def test_the_approach_evaluation_judges_each_goal_by_the_simulators_events():
    from bob_policy.evaluation.approach_eval import evaluate_approach
    r = evaluate_approach(goals=3, distance=(3.0, 6.0), seed=2, log=lambda _: None)
    assert r["summary"]["goals"] == 3 and len(r["goals"]) == 3
    assert {g["outcome"] for g in r["goals"]} <= {"hit", "fall", "failed", "timeout", "open"}
    assert all(3.0 <= g["distance_m"] <= 6.0 for g in r["goals"])
    counted = r["summary"]["hit"]["count"] + r["summary"]["fall"]["count"] + r["summary"]["failed"] + r["summary"]["timeout"]
    assert counted == 3
    with pytest.raises(ValueError, match="strikes with 'left_foot'"):
        evaluate_approach(goals=1, limb="left_foot", log=lambda _: None)
