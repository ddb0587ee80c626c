"""The navigate app's policy side (bob_policy.skills.navigate): the policy node sees exactly what
the training env shows a navigate policy and sends the env's PD targets; a folder that
is not a complete navigate policy is refused at load with the reason; which goal the
policy is shown; when a fallen Bob is put back on his feet.

The policy is a navigate_amp checkpoint written by the trainer with no training (its
weights are random: these tests are about the plumbing, not about walking)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from bob_policy.skills.navigate import (SHIPPED, FallRecovery, GoalInView, NavigateController, NavigateError,
                                 check_navigate_policy, resolve_navigate)
from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
from bob_sim.envs.rotations import heading

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def navigate_policy(tmp_path_factory):
    from bob_policy.training.train import main as train
    out = tmp_path_factory.mktemp("navigate_policy")
    assert train([str(ROOT / "src/bob_policy/config/train/navigate_amp.yaml"), "--max-samples", "0",
                  "--num-envs", "1", "--out", str(out)]) in (0, None)
    return out / "latest"


def test_the_node_sees_and_acts_as_the_training_env(navigate_policy):
    """The policy node's own path: a BobState of the env's state (what the simulator
    publishes), the node's `observation`, the controller's observation and targets."""
    from bob_policy.nodes.policy_node import observation
    from bob_sim.nodes.ros_convert import state_msg
    from bob_sim.core.simulator import SimState

    policy = check_navigate_policy(navigate_policy)
    node = NavigateController(policy)
    cfg = ImitationConfig.from_dict({**policy.meta["config"]["env"], "num_envs": 3, "seed": 4})
    env = ImitationEnv(cfg, nthread=1)
    try:
        rng = np.random.default_rng(0)
        obs = env.reset()
        for _ in range(4):        # somewhere along an episode, Bob moving, turned, off the origin
            obs, _, _, _ = env.step(0.3 * rng.standard_normal((3, env.num_actions)), auto_reset=False)
        assert obs.shape[1] == node.size == policy.meta["observation"]["size"]
        bob = env.bob_state()
        # World 0's goal 28 m off (the far set's, never drawn in training): it is seen at
        # the cap, 15 m (the farthest goal training draws), by the env and the node alike.
        env.tasks[0].hold_goals(np.array([0]), bob["root_pos"][:1, :2] + [[28.0 * math.cos(1.0), 28.0 * math.sin(1.0)]])
        obs, goals = env.observe(), env.tasks[0].goal
        assert node.cap == 15.0 and obs[0, -1] == pytest.approx(15.0) and obs[1:, -1].max() < 15.0
        assert np.abs(heading(bob["root_quat"])).max() > 0.2        # turned: the heading frame matters
        n_bodies = len(env.layout.body_names)
        actions = node.network.act(obs)
        for i in range(3):
            s = SimState(time=1.5, step=4, episode=1, root_pos=bob["root_pos"][i], root_quat=bob["root_quat"][i],
                         root_lin_vel=bob["root_lin_vel"][i], root_ang_vel=bob["root_ang_vel"][i],
                         joint_pos=bob["joint_pos"][i], joint_vel=bob["joint_vel"][i], body_pos=bob["body_pos"][i],
                         body_quat=bob["body_quat"][i], body_lin_vel=np.zeros((n_bodies, 3)),
                         body_ang_vel=np.zeros((n_bodies, 3)), body_contact=np.zeros(n_bodies, bool),
                         com=np.zeros(3), com_vel=bob["com_vel"][i], fallen=False, goal_id="g")
            o = observation(state_msg(s, env.layout.joint_names, env.layout.body_names))
            np.testing.assert_allclose(node.observe(o, goals[i]), obs[i], rtol=0, atol=1e-9)
            # (the network runs in float32: observations equal to 1e-9 act alike to 1e-6)
            np.testing.assert_allclose(node.act(o, goals[i]), node.targets(actions[i]), rtol=0, atol=1e-6)
        # The targets are the env's own absolute PD targets for the same actions.
        _, _, _, info = env.step(actions, auto_reset=False)
        np.testing.assert_allclose(node.targets(actions), info["pd_targets"], rtol=0, atol=1e-12)
    finally:
        env.close()


def test_a_complete_navigate_policy_loads(navigate_policy):
    policy = check_navigate_policy(navigate_policy)
    assert policy.kind == "amp" and policy.dataset == "navigate" and policy.action_scale == 1.0
    assert policy.start_clip() == policy.clips[policy.skills.index("stand")]
    assert policy.start_clip("walk") == "deepmimic/walk"
    with pytest.raises(NavigateError, match="start skill 'fly' is not one of"):
        policy.start_clip("fly")


def _corrupt(path: Path) -> None:
    path.write_bytes(b"\x00not safetensors" * 8)


@pytest.mark.parametrize("case, reason", [
    ("discriminator missing", "discriminator file discriminator.safetensors is missing"),
    ("discriminator corrupt", "discriminator: "),
    ("discriminator of another network", "does not fit this network"),
    ("dataset missing", "its dataset: skill set 'no_such_set'"),
    ("dataset clip corrupt", "not a readable clip file"),
    ("not a navigate policy", "not a navigate policy"),
    ("residual actions", "a navigate policy's are absolute"),
    ("no adversarial prior", "names no adversarial prior"),
    ("metadata corrupt", "corrupt metadata"),
    ("weights corrupt", "corrupt weights"),
])
def test_an_incomplete_or_corrupt_policy_is_refused_at_load_with_the_reason(navigate_policy, policy_copy, tmp_path, case,
                                                                           reason):
    def dataset(path):
        def edit(meta):
            meta["config"]["env"]["dataset_starts"] = meta["adversarial"]["dataset"] = str(path)
        return edit

    folder = navigate_policy
    if case == "discriminator missing":
        folder = policy_copy(navigate_policy)
        (folder / "discriminator.safetensors").unlink()
    elif case == "discriminator corrupt":
        folder = policy_copy(navigate_policy)
        _corrupt(folder / "discriminator.safetensors")
    elif case == "discriminator of another network":
        folder = policy_copy(navigate_policy, lambda m: m["config"]["run"]["adversarial"]["discriminator"].update(hidden=[64, 32]))
    elif case == "dataset missing":
        folder = policy_copy(navigate_policy, dataset("no_such_set"))
    elif case == "dataset clip corrupt":
        bad = tmp_path / "bad.clip.npz"
        _corrupt(bad)
        skills = tmp_path / "set.yaml"
        skills.write_text(yaml.safe_dump({"name": "broken", "skills": [{"name": "walk", "clip": "deepmimic/walk"},
                                                                       {"name": "stand", "clip": str(bad)}]}))
        folder = policy_copy(navigate_policy, dataset(skills))
    elif case == "not a navigate policy":
        folder = ROOT / "src/bob_policy/policies/walk"
    elif case == "residual actions":
        folder = policy_copy(navigate_policy, lambda m: m["config"]["env"].update(action_mode="residual"))
    elif case == "no adversarial prior":
        folder = policy_copy(navigate_policy, lambda m: m.pop("adversarial"))
    elif case == "metadata corrupt":
        folder = policy_copy(navigate_policy)
        (folder / "policy.json").write_text("{not json")
    elif case == "weights corrupt":
        folder = policy_copy(navigate_policy)
        _corrupt(folder / "policy.safetensors")
    with pytest.raises(NavigateError) as err:
        NavigateController(check_navigate_policy(folder))
    assert reason in str(err.value) and str(folder) in str(err.value)


def test_the_app_refuses_a_policy_before_any_node_starts_and_says_how_to_pass_one(navigate_policy, policy_copy, tmp_path):
    from bob_sim.apps.definitions import APPS
    app = APPS["navigate"]
    nodes = {n.name: n for n in app.nodes({"policy": str(navigate_policy), "record": str(tmp_path / "bag")})}
    assert nodes["bob_policy"].parameters["controller"] == "navigate"
    assert nodes["bob_sim"].parameters["publish_reference"] is False          # nothing to imitate: no ghost
    assert nodes["bob_sim"].parameters["reference_clip"] == "bvh/fair_stand_wave_idle"
    with pytest.raises(ValueError, match="not a navigate policy"):
        app.nodes({"policy": "walk"})
    broken = policy_copy(navigate_policy)
    (broken / "discriminator.safetensors").unlink()
    with pytest.raises(ValueError, match="discriminator file discriminator.safetensors is missing"):
        app.nodes({"policy": str(broken)})
    with pytest.raises(ValueError, match="no navigate policy 'nowhere'.*policy:=PATH"):
        app.nodes({"policy": "nowhere"})
    if not any((ROOT / "src/bob_policy/policies" / name / "policy.json").exists() for name in SHIPPED):
        with pytest.raises(NavigateError, match="no navigate policy is shipped yet.*navigate_app or navigate_amp.*"
                                                "policy:=PATH"):
            resolve_navigate("")
    bad_script = tmp_path / "bad.yaml"
    bad_script.write_text(json.dumps({"actions": [{"at": 1, "navigate": {"position": [1, 2], "frame": "moon"}}]}))
    with pytest.raises(ValueError, match="frame 'moon'"):
        app.nodes({"policy": str(navigate_policy), "script": str(bad_script)})


def test_the_goal_in_view_is_the_simulators_and_bob_stands_where_none_is_open():
    view = GoalInView()
    pelvis = np.array([1.0, 2.0, 0.9])
    np.testing.assert_array_equal(view.goal(1, "", pelvis), [1.0, 2.0])         # none yet: where he stands
    np.testing.assert_array_equal(view.goal(1, "", pelvis + 0.3), [1.0, 2.0])   # ... kept, not followed
    view.place("g1", (5.0, -1.0, 0.0))
    np.testing.assert_array_equal(view.goal(1, "g1", pelvis), [5.0, -1.0])
    # The simulator no longer names it (reached, timed out, fell): a goal where the pelvis is then.
    np.testing.assert_array_equal(view.goal(1, "", np.array([4.8, -0.9, 0.9])), [4.8, -0.9])
    # A goal the simulator never set (refused) is not shown; a new episode starts afresh.
    np.testing.assert_array_equal(view.goal(1, "nan", pelvis), [4.8, -0.9])
    np.testing.assert_array_equal(view.goal(2, "", pelvis), [1.0, 2.0])


def test_a_fallen_bob_is_put_back_on_his_feet_after_the_delay_once_per_state():
    r = FallRecovery(2.0)
    assert not r.due(1, 10, 1.0, True) and not r.due(1, 40, 2.9, True)
    assert r.due(1, 70, 3.0, True)
    assert not r.due(1, 70, 3.0, True)        # that state again (no respawn came): answered as it is
    assert not r.due(1, 71, 3.03, False) and not r.due(1, 72, 3.06, True)
    assert not FallRecovery(0.0).due(1, 500, 100.0, True)
    with pytest.raises(NavigateError, match="recover_after_fall"):
        FallRecovery(math.nan)
