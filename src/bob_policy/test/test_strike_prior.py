"""Walk and strike with an adversarial prior (issue 19): the skill set, the AMP and APP
configs (they load, and two iterations of each train), and the punch specialist's
state-action pairs recorded in its own strike env."""
from dataclasses import asdict
from pathlib import Path

import numpy as np

from bob_policy.adversarial.features import state_size
from bob_policy.checkpoints.checkpoint import read_history, read_meta
from bob_policy.training.train import TrainConfig, main
from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.multi_clip import SkillSet

CONFIGS = Path(__file__).resolve().parent.parent / "config" / "train"
TINY = ["--threads", "1", "--set", "env.num_envs=4", "--set", "ppo.steps_per_env=8", "--set", "run.max_samples=64",
        "--set", "ppo.actor_hidden=[32, 32]", "--set", "ppo.critic_hidden=[32, 32]",
        "--set", "run.adversarial.discriminator={hidden: [32, 32], minibatch: 64}"]


def test_the_strike_dataset_is_navigates_clips_and_the_punch():
    strike, navigate = SkillSet.load("strike"), SkillSet.load("navigate")
    assert strike.skills == navigate.skills + ("punch",)
    assert strike.clips == navigate.clips + ("deepmimic/punch",)


def test_the_amp_and_app_configs_differ_only_in_the_discriminators_input():
    amp, app = (TrainConfig.load(CONFIGS / f"strike_{k}.yaml") for k in ("amp", "app"))
    for cfg, kind in ((amp, "amp"), (app, "app")):
        assert cfg.name == f"strike_{kind}" and cfg.env.dataset_starts == "strike"
        assert cfg.env.action_mode == "absolute" and not cfg.env.reward.weights
        (task, settings), = cfg.env.task_entries()
        assert task == "walk_strike"
        assert (settings.distance, settings.height, settings.radius) == ((1.0, 15.0), (1.2, 1.4), 0.2)
        assert settings.bodies == ("right_hand", "right_forearm") and settings.min_speed == 1.5
        assert cfg.run.max_samples == 60e6 and cfg.run.adversarial.kind == kind
        assert cfg.run.adversarial.dataset == "strike" and cfg.run.adversarial.style_weight == 0.5
    assert app.run.adversarial.experts == {"walk": "walk", "walk_turn_left": "walk_turn_left",
                                           "walk_turn_right": "walk_turn_right", "stand": "stand",
                                           "punch": "punch_strike"}
    assert asdict(amp.env) == asdict(app.env) and asdict(amp.ppo) == asdict(app.ppo)
    a, b = asdict(amp.run), asdict(app.run)
    for d in (a, b):
        d["adversarial"] = {k: v for k, v in d["adversarial"].items() if k not in ("kind", "experts", "noise", "record_episodes",
                                                                               "record_seconds")}
    assert a == b


def _trains_two_iterations(tmp_path, kind, *extra):
    out = tmp_path / kind
    assert main([str(CONFIGS / f"strike_{kind}.yaml"), "--out", str(out), *TINY, *extra]) == 0
    meta = read_meta(out / "latest")
    assert [r["iteration"] for r in read_history(out / "latest")] == [1, 2]
    assert meta["adversarial"]["kind"] == kind and (out / "latest" / "discriminator.safetensors").exists()
    assert meta["config"]["env"]["tasks"][0]["kind"] == "walk_strike"
    cfg = TrainConfig.load(CONFIGS / f"strike_{kind}.yaml", ("env.num_envs=1",))
    env = ImitationEnv(cfg.env, nthread=1)
    try:   # Bob's own state and the target's five numbers: nothing of a reference
        assert meta["observation"]["size"] == env.num_obs == env.obs_builder.size + 5
    finally:
        env.close()


def test_strike_amp_trains(tmp_path):
    _trains_two_iterations(tmp_path, "amp")


def test_strike_app_trains_with_the_punch_specialist(tmp_path):
    # The stand specialist is still training (not shipped yet): the walk stands in for it here.
    _trains_two_iterations(tmp_path, "app", "--set", "run.adversarial.experts={walk: walk, walk_turn_left: "
                           "walk_turn_left, walk_turn_right: walk_turn_right, stand: walk, punch: punch_strike}",
                           "--set", "run.adversarial.record_episodes=8", "--set", "run.adversarial.record_seconds=1.0")


def test_the_punch_specialist_is_recorded_in_its_strike_env_until_each_episode_ends():
    from bob_policy.adversarial.dataset import record_policy_pairs
    from bob_policy.checkpoints.library import resolve_policy
    from bob_policy.checkpoints.policy import policy_env_config
    pairs = record_policy_pairs("punch_strike", noise=0.4, episodes=4, seconds=4.0, nthread=1)
    assert pairs.shape[1] == state_size(28) + 28 and np.all(np.isfinite(pairs))
    # The punch is one-shot (2.1 s): a world's episode ends at the clip's end, and its
    # pairs with it; none is recorded of Bob holding the clip's last frame after it.
    cfg = policy_env_config(read_meta(resolve_policy("punch_strike")), num_envs=4, seed=0,
                            episode_start_s=4.0, episode_end_s=4.0)
    env = ImitationEnv(cfg, nthread=1)
    try:
        assert env.strike is not None and env.num_obs == env.obs_builder.size + 4   # it sees its target
        env.reset()
        left = env.ref.num_frames - 1 - env.frame       # steps to each world's clip end
    finally:
        env.close()
    assert np.ptp(left) > 5                              # the worlds end at different steps
    assert 0.8 * left.sum() <= len(pairs) <= left.sum()



def test_a_navigation_policy_warm_starts_the_strike_walking_to_the_target():
    """--init navigate_amp: the strike policy's observations extend the navigator's (the
    target's first three numbers are its goal's), so at the start it acts as the
    navigator does toward a goal where the target is, whatever the height and hit flag."""
    import torch
    from bob_policy.checkpoints.checkpoint import warm_start
    from bob_policy.checkpoints.library import resolve_policy
    from bob_policy.checkpoints.policy import LoadedPolicy
    from bob_policy.ppo.networks import ActorCritic
    cfg = TrainConfig.load(CONFIGS / "strike_amp.yaml", ("env.num_envs=4",))
    env = ImitationEnv(cfg.env, nthread=1)
    try:
        env.reset()
        obs = env.observe()
        p = cfg.ppo
        model = ActorCritic(env.num_obs, env.num_actions, p.actor_hidden, p.critic_hidden, p.init_std)
        folder = resolve_policy("navigate_amp")
        n = warm_start(model, folder, env.num_obs, list(env.layout.joint_names),
                       {"mode": cfg.env.action_mode, "action_scale": cfg.env.action_scale})
        assert n == env.num_obs - 2 == env.obs_builder.size + 3
        navigator = LoadedPolicy(folder, n, list(env.layout.joint_names), threads=1)
        obs[:, -2] = 0.7                  # a height and a hit flag the navigator never saw
        obs[::2, -1] = 1.0
        with torch.no_grad():
            ours = model.act(torch.as_tensor(obs, dtype=torch.float32), deterministic=True).numpy()
        np.testing.assert_allclose(ours, navigator.act(obs[:, :n]), atol=1e-5)
    finally:
        env.close()
