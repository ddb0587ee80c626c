"""The strike app's policy set `strike_anywhere` (issue 19): a right-hand strike goal in
the `world` or `bob` frame goes to the walk-and-strike prior (bob_policy.skills.strike_prior),
which walks Bob over and strikes; a `reference` goal and the other limbs' stay the
specialists'; the prior sees what its training env showed it (the target where the
simulator placed it, the hit flag once the simulator reported a hit); Bob goes back to
the walk once the goal ends; a folder that is not a complete walk-and-strike prior is
refused at start-up with the reason.

The prior is a strike_amp checkpoint trained for two tiny iterations (its weights are
all but random: these tests are about the plumbing, not about striking)."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from bob_policy.checkpoints.checkpoint import read_meta
from bob_policy.skills.manager import SkillState, StrikeInput
from bob_policy.skills.policy_sets import PolicySet, PolicySetError, load_policy_set
from bob_policy.skills.skill_controllers import load_skills
from bob_policy.skills.skill_loop import SkillLoop
from bob_policy.skills.strike_prior import SHIPPED, StrikePriorError, StrikePriorSkill, check_strike_prior
from bob_sim.core.tasks import EventType, GoalType
from bob_sim.envs.rotations import heading

ROOT = Path(__file__).resolve().parents[3]
CONFIGS = ROOT / "src/bob_policy/config/train"
DT = 1.0 / 30.0
# As test_strike_prior.py trains its tiny priors: two iterations of 32 samples, a few seconds.
TINY = ["--threads", "1", "--set", "env.num_envs=4", "--set", "ppo.steps_per_env=8", "--set", "run.max_samples=64",
        "--set", "ppo.actor_hidden=[32, 32]", "--set", "ppo.critic_hidden=[32, 32]",
        "--set", "run.adversarial.discriminator={hidden: [32, 32], minibatch: 64}"]


@pytest.fixture(scope="module")
def prior(tmp_path_factory):
    from bob_policy.training.train import main as train
    out = tmp_path_factory.mktemp("strike_prior")
    assert train([str(CONFIGS / "strike_amp.yaml"), "--out", str(out), *TINY]) == 0
    return out / "latest"


@pytest.fixture
def loop(prior):
    """The strike app's core with the set and the tiny prior, Bob walking for 0.5 s."""
    loop = SkillLoop(replace(load_policy_set("strike_anywhere"), recover_after_fall=0.0), prior=str(prior))
    loop.run(0.5)
    return loop


def _around(loop, forward: float, left: float, z: float = 1.3) -> np.ndarray:
    s = loop.state()
    h = float(heading(np.asarray(s.root_quat)[None])[0])
    return np.array([s.root_pos[0] + forward * np.cos(h) - left * np.sin(h),
                     s.root_pos[1] + forward * np.sin(h) + left * np.cos(h), z])


def _recording(controller) -> list:
    """The StrikeInputs the controller acts on, from now on."""
    seen, act = [], controller.act
    controller.act = lambda s, frame, placement, strike: (seen.append(strike), act(s, frame, placement, strike))[1]
    return seen


# -- the set ---------------------------------------------------------------------------------
def test_the_set_is_the_strike_sets_specialists_plus_a_prior_that_no_selection_names():
    pset, strike = load_policy_set("strike_anywhere"), load_policy_set("strike")
    assert pset.names == strike.names == ["walk", "spinkick", "punch"]
    assert pset.skills == strike.skills and pset.initial == "walk" and pset.return_after_strike
    assert pset.prior.policy == "" and pset.prior.name == "strike_prior"
    assert pset.prior.frames == ("world", "bob") and pset.prior.max_distance == 15.0
    assert strike.prior is None
    assert pset.skill("strike_prior").leave_frames is None          # no reference: nothing to leave on


@pytest.mark.parametrize("prior, message", [
    ({"name": "walk"}, "name 'walk' is a skill of the set already"),
    ({"frames": ["pelvis"]}, "frames must name some of"),
    ({"frames": []}, "frames must name some of"),
    ({"max_distance": 0}, "max_distance must be a distance"),
    ({"policy": "x", "colour": "red"}, r"prior: unknown keys \['colour'\]"),
    ("strike_app", "prior: expected a mapping"),
])
def test_a_bad_prior_section_says_why(prior, message):
    base = {"name": "s", "skills": [{"name": "walk", "use": ["walk"]}]}
    with pytest.raises(PolicySetError, match=message):
        PolicySet.from_dict({**base, "prior": prior})
    with pytest.raises(PolicySetError, match="not both"):
        PolicySet.from_dict({**base, "prior": {}, "approach": {"walk": "walk", "left": "walk", "right": "walk"}})


# -- which goals go to the prior --------------------------------------------------------------
def test_a_world_or_bob_goal_goes_to_the_prior_and_a_reference_goal_to_the_specialist(loop):
    m = loop.manager
    assert m.prior == "strike_prior" and isinstance(m.controllers["strike_prior"], StrikePriorSkill)
    assert loop.skills() == ["walk"]
    assert loop.goal("right_hand", _around(loop, 6.0, 2.0), goal_id="w", timeout=10.0) is None
    assert m.wanted == m.goal_skill == "strike_prior"
    assert loop.run(1.0, until=lambda: m.current == "strike_prior")
    # It follows no clip: its reference names none, and the simulator draws no ghost.
    ref = loop.references[-1]
    assert ref.skill == "strike_prior" and ref.clip == "" and not ref.hold_root and not ref.stand_in
    assert loop.sim.reference is None and loop.sim.root_mode == "free"
    # A `bob` goal is shown where the simulator placed it: 4 m ahead, 3 m to the right of Bob then.
    seen = _recording(m.controllers["strike_prior"])
    where = _around(loop, 4.0, -3.0)
    assert loop.goal("right_hand", (4.0, -3.0, 1.3), goal_id="b", timeout=10.0, frame="bob") is None
    loop.run(DT)
    assert m.goal_skill == "strike_prior" and np.allclose(seen[-1].target, where, atol=1e-9) and not seen[-1].hit
    # A `reference` goal (a script's, on the running skill's strike) and another limb's: the specialists'.
    assert loop.goal("right_hand", _around(loop, 0.6, 0.1), goal_id="r", frame="reference") is None
    assert m.goal_skill == m.wanted == "punch"
    assert loop.goal("right_foot", _around(loop, 6.0, 0.0), goal_id="k") is None
    assert m.goal_skill == m.wanted == "spinkick"
    # Farther than the prior's 15 m: refused with the reason, the goal before it given up.
    why = loop.goal("right_hand", _around(loop, 18.0, 0.0), goal_id="far")
    assert "farther than the 15 m the prior 'strike_prior' takes" in why and m.goal_skill == "spinkick"
    assert "farther than" in loop.goal("right_hand", (0.0, 16.0, 1.3), goal_id="far_bob", frame="bob")
    # Whose targets come from where the simulator placed them (the policy node waits for its GOAL_SET).
    placed = lambda limb, frame: m.placed_by_simulator(GoalType.STRIKE, limb, frame)  # noqa: E731
    assert placed("right_hand", "world") and placed("right_hand", "bob") and placed("right_foot", "bob")
    assert not placed("right_hand", "reference") and not placed("right_foot", "world")
    # The set without a prior (`strike`): the same world goal goes to the punch.
    plain = load_policy_set("strike")
    loop2 = SkillLoop(plain)
    loop2.run(0.2)
    assert loop2.goal("right_hand", _around(loop2, 6.0, 2.0)) is None and loop2.manager.wanted == "punch"


def test_a_selection_while_the_prior_runs_is_the_users_and_its_goal_is_left_to_the_simulator(loop):
    m = loop.manager
    loop.goal("right_hand", _around(loop, 8.0, 0.0), goal_id="w", timeout=4.0)
    assert loop.run(1.0, until=lambda: m.current == "strike_prior")
    assert m.select(name="punch") is None
    assert loop.run(3.0, until=lambda: m.current == "punch")      # through the walk (via_initial)
    assert m.goal is not None and m.goal.id == "w"              # still open: the simulator ends it
    # The punch is not shown the prior's target, 8 m away: it sees its own idle target.
    seen = _recording(m.controllers["punch"])
    loop.run(3 * DT)
    assert len(seen) == 3 and m.goal is not None
    assert all(np.linalg.norm(np.asarray(x.target)[:2] - loop.state().root_pos[:2]) < 2.0 for x in seen)
    assert loop.run(4.0, until=lambda: any(e.type == EventType.TIMEOUT and e.goal_id == "w" for _, e in loop.events))
    assert m.goal is None and m.wanted != "strike_prior"     # the timeout sends nobody back to the prior


# -- what the prior sees ----------------------------------------------------------------------
def test_the_prior_sees_and_acts_as_its_training_env_for_the_same_state_and_target(loop, prior):
    """The env built from the policy's own config (num_envs 1), its walk_strike part's target
    and hit flag set, against the manager's prior for the same physics state, placed target
    and flag: the same observation to 1e-9, and the env's PD targets for the same action."""
    from bob_policy.checkpoints.policy import policy_env_config
    from bob_sim.envs.imitation import ImitationEnv

    m = loop.manager
    c = m.controllers["strike_prior"]
    env = ImitationEnv(policy_env_config(read_meta(prior), num_envs=1, seed=5), nthread=1)
    try:
        env.reset()
        rng = np.random.default_rng(0)
        for _ in range(6):        # Bob moving, turned, off the origin
            env.step(0.3 * rng.standard_normal((1, env.num_actions)), auto_reset=False)
        part = next(t for t in env.tasks if t.name == "walk_strike")
        bob = env.bob_state()
        for target, hit in (((4.0, -7.0, 1.35), False), ((-2.0, 3.0, 1.2), True)):
            part.target[0], part.hit[0] = target, hit
            obs = env.observe()
            assert obs.shape[1] == c.size == read_meta(prior)["observation"]["size"]
            s = SkillState(1, 7, 0.2, bob["root_pos"][0], bob["root_quat"][0], bob["root_lin_vel"][0],
                           bob["root_ang_vel"][0], bob["joint_pos"][0], bob["joint_vel"][0], bob["body_pos"][0],
                           np.ones(2, bool), "g")
            np.testing.assert_allclose(c.observe(s, StrikeInput(np.array(target), hit)), obs[0], rtol=0, atol=1e-9)
        # ... and through the manager: the prior running, goal `g` placed there and in view.
        part.hit[0] = False
        loop.goal("right_hand", part.target[0], goal_id="g", timeout=20.0)
        assert loop.run(1.0, until=lambda: m.current == "strike_prior")
        m.place("g", part.target[0])
        s = replace(s, episode=m.episode, step=m.last_step + 1, time=m.last_time + DT)
        action = c.network.act(env.observe())
        got = m.step(s).targets
        _, _, _, info = env.step(action, auto_reset=False)
        np.testing.assert_allclose(got, info["pd_targets"][0], rtol=0, atol=1e-6)   # (float32 network)
        assert abs(float(heading(bob["root_quat"][0]))) > 0.05
    finally:
        env.close()


def test_the_target_is_where_the_simulator_placed_it_and_the_hit_flag_the_simulators(loop):
    m = loop.manager
    seen = _recording(m.controllers["strike_prior"])
    target = _around(loop, 5.0, 1.0)
    # Pursued by the manager but not taken by the simulator (no GOAL_SET, no state names it):
    m.set_goal(GoalType.STRIKE, target, 0.2, "right_hand", 0.0, 20.0, "g1")
    assert loop.run(1.0, until=lambda: m.current == "strike_prior")
    loop.run(3 * DT)
    assert all(not np.allclose(x.target, target) for x in seen)    # never shown ...
    assert seen[-1].hit                  # ... but Bob's own spot, flagged hit: nothing to strike
    # Watched by the simulator (the state names it) but its GOAL_SET not in yet: still not shown.
    loop.sim.set_goal(m.goal)
    loop.run(2 * DT)
    assert loop.state().goal_id == "g1" and not np.allclose(seen[-1].target, target)
    m.place("g1", target)
    loop.run(DT)
    assert np.allclose(seen[-1].target, target) and not seen[-1].hit
    # The simulator reports it hit: flagged from then on, the target kept, Bob wanted back on the walk ...
    m.on_event(EventType.HIT, "g1", "bob_sim")
    loop.sim.set_goal(None)
    loop.run(DT)
    assert np.allclose(seen[-1].target, target) and seen[-1].hit and m.wanted == "walk"
    # ... until the next goal is shown.
    nxt = _around(loop, -3.0, 4.0)
    assert loop.goal("right_hand", nxt, goal_id="g2", timeout=20.0) is None
    loop.run(DT)
    assert m.current == "strike_prior" and np.allclose(seen[-1].target, nxt) and not seen[-1].hit


def test_a_state_naming_a_goal_shown_as_placed_waits_for_its_goal_set(monkeypatch):
    from bob_policy.nodes import policy_node
    from bob_policy.nodes.policy_node import TaskSync
    clock = [100.0]
    monkeypatch.setattr(policy_node.time, "monotonic", lambda: clock[0])
    sync = TaskSync()
    sync.seen.update({"p", "w"})
    sync.placing.add("p")                    # the prior's: its message came, its GOAL_SET not yet
    assert sync.wait_for("p", None) == "goal" and sync.wait_for("w", None) == ""
    sync.placed.add("p")
    assert sync.wait_for("p", "p") == ""
    sync.placing.add("lost")
    sync.seen.add("lost")
    assert sync.wait_for("lost", None) == "goal"
    clock[0] += 2 * TaskSync.MAX_WAIT_S
    assert sync.wait_for("lost", None) == "late" and sync.wait_for("lost", None) == ""


def test_once_the_goal_ends_bob_goes_back_to_the_walk_matched_and_placed_on_him(loop):
    m = loop.manager
    assert loop.goal("right_hand", _around(loop, 7.0, -2.0), goal_id="t", timeout=1.0) is None
    assert loop.run(1.0, until=lambda: m.current == "strike_prior")
    assert loop.run(1.5, until=lambda: any(e.type == EventType.TIMEOUT and e.goal_id == "t" for _, e in loop.events))
    ended = loop.sim.time
    assert m.goal is None and m.wanted == "walk"
    # At a planted foot (Bob's own, on the floor), after min_run, max_wait at most.
    assert loop.run(1.5 + 2 * DT, until=lambda: m.current == "walk")
    assert loop.skills()[-3:] == ["walk", "strike_prior", "walk"] and loop.sim.time - ended <= 1.5 + 2 * DT
    # The walk's reference back, matched to Bob's pose and placed on him (the ghost again).
    ref = loop.references[-1]
    assert ref.skill == "walk" and ref.clip == "deepmimic/walk" and loop.sim.reference is not None
    s = loop.state()
    placed = loop.sim.reference_pose(ref.time)
    assert np.linalg.norm(placed.root_pos[:2] - s.root_pos[:2]) < 0.1
    assert any("'strike_prior' -> 'walk'" in line and "reference frame" in line for line in loop.log)


# -- folders refused at start-up -------------------------------------------------------------------
@pytest.mark.parametrize("case, reason", [
    ("missing", "no walk-and-strike prior"),
    ("a navigate prior", "not a walk-and-strike prior (its training env has dataset_starts 'navigate', tasks "
                         "['navigate']"),
    ("a specialist", "not a walk-and-strike prior"),
    ("discriminator missing", "discriminator file discriminator.safetensors is missing"),
    ("metadata corrupt", "corrupt metadata"),
    ("weights corrupt", "corrupt weights"),
    ("task corrupt", "its task: config.env.tasks[0].walk_strike: limb 'head' is not among bodies"),
])
def test_a_folder_that_is_not_a_complete_walk_and_strike_prior_is_refused_with_the_reason(prior, policy_copy, tmp_path,
                                                                                          case, reason):
    folder = {"missing": tmp_path / "nowhere", "a navigate prior": ROOT / "src/bob_policy/policies/navigate_amp",
              "a specialist": ROOT / "src/bob_policy/policies/walk"}.get(case)
    if case == "discriminator missing":
        folder = policy_copy(prior)
        (folder / "discriminator.safetensors").unlink()
    elif case == "metadata corrupt":
        folder = policy_copy(prior)
        (folder / "policy.json").write_text("{not json")
    elif case == "weights corrupt":
        folder = policy_copy(prior)
        (folder / "policy.safetensors").write_bytes(b"\x00not safetensors" * 8)
    elif case == "task corrupt":
        folder = policy_copy(prior, lambda meta: meta["config"]["env"]["tasks"][0].update(limb="head"))
    with pytest.raises(StrikePriorError) as err:
        load_skills(load_policy_set("strike_anywhere"), DT, log=lambda _: None, prior=str(folder))
    assert reason in str(err.value) and str(folder) in str(err.value)


def test_the_app_refuses_a_bad_prior_before_any_node_starts(prior, policy_copy, tmp_path):
    from bob_sim.apps.definitions import APPS
    app = APPS["strike"]
    nodes = {n.name: n for n in app.nodes({"policy_set": "strike_anywhere", "prior": str(prior)})}
    assert nodes["bob_policy"].parameters["prior"] == str(prior)
    assert nodes["bob_sim"].parameters["reference_clip"] == "deepmimic/walk"
    broken = policy_copy(prior)
    (broken / "discriminator.safetensors").unlink()
    with pytest.raises(ValueError, match="discriminator file discriminator.safetensors is missing"):
        app.nodes({"policy_set": "strike_anywhere", "prior": str(broken)})
    with pytest.raises(ValueError, match="policy set 'strike' has no prior"):
        app.nodes({"policy_set": "strike", "prior": str(prior)})
    if not any((ROOT / "src/bob_policy/policies" / name / "policy.json").exists() for name in SHIPPED):
        with pytest.raises(ValueError, match="no walk-and-strike prior is shipped yet.*strike_app or strike_amp.*"
                                             "prior:=PATH"):
            app.nodes({"policy_set": "strike_anywhere"})
    checked = check_strike_prior(prior)
    assert (checked.limb, checked.distance, checked.policy.kind) == ("right_hand", 15.0, "amp")
