"""PPO training, checkpoints (no pickle) and deterministic evaluation, on tiny budgets."""
import json
import math

import numpy as np
import pytest
import torch
import yaml

from bob_policy.checkpoints.checkpoint import CheckpointError, check_compatible, load_into, read_meta
from bob_policy.checkpoints.policy import LoadedPolicy
from bob_policy.evaluation.policy_eval import evaluate
from bob_policy.ppo.networks import ActorCritic, Normalizer
from bob_policy.training.train import TrainConfig, Trainer


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("train")
    config = root / "tiny.yaml"
    config.write_text(yaml.safe_dump({
        "name": "tiny", "env": {"clip": "walk", "num_envs": 8},
        "ppo": {"steps_per_env": 16, "epochs": 2, "num_minibatches": 2, "actor_hidden": [32, 32],
                "critic_hidden": [32, 32]},
        "run": {"max_samples": 256, "seed": 5, "checkpoint_every": 1, "torch_threads": 1}}))
    out = root / "run"
    Trainer(TrainConfig.load(config), out).train("test")
    return config, out


def test_training_writes_a_checkpoint_with_its_metadata(tiny_run):
    _, out = tiny_run
    meta = read_meta(out / "latest")
    assert meta["training"]["samples"] == 256 and meta["training"]["seed"] == 5
    assert meta["action"]["joint_names"][0] == "chest_y" and len(meta["action"]["joint_names"]) == 28
    assert meta["clip"]["name"] == "walk" and meta["observation"]["size"] > 100
    assert (out / "latest" / "policy.safetensors").exists() and (out / "latest" / "optimizer.safetensors").exists()
    assert not list(out.rglob("*.pt")) and not list(out.rglob("*.pkl"))


def test_resume_continues_the_counters(tiny_run):
    config, out = tiny_run
    cfg = TrainConfig.load(config)
    cfg.run.max_samples = 512
    before = read_meta(out / "latest")["training"]
    Trainer(cfg, out, resume=True).train("test resume")
    after = read_meta(out / "latest")["training"]
    assert after["samples"] == 512 and after["iterations"] == before["iterations"] * 2
    assert after["wall_s"] >= before["wall_s"]


def test_a_resume_keeps_the_adapted_rate_unless_a_set_names_one(tiny_run, tmp_path):
    config, out = tiny_run
    adapted = read_meta(out / "latest")["training"]["learning_rate"]
    kept = Trainer(TrainConfig.load(config), tmp_path / "kept", resume=out / "latest")
    told = Trainer(TrainConfig.load(config, ("ppo.learning_rate=2e-6",)), tmp_path / "told", resume=out / "latest")
    assert kept.ppo.learning_rate == pytest.approx(adapted) and adapted != pytest.approx(2e-6)
    assert told.ppo.learning_rate == pytest.approx(2e-6)
    assert told.ppo.optimizer.param_groups[0]["lr"] == pytest.approx(2e-6)
    kept.env.close(), told.env.close()


def test_resume_from_another_folder_goes_on_from_its_state(tiny_run, tmp_path):
    config, out = tiny_run
    cfg = TrainConfig.load(config)
    before = read_meta(out / "latest")["training"]
    cfg.run.max_samples = before["samples"] + 128
    Trainer(cfg, tmp_path / "next", resume=out / "latest").train("test resume-from")
    after = read_meta(tmp_path / "next" / "latest")["training"]
    assert after["samples"] == before["samples"] + 128 and after["iterations"] == before["iterations"] + 1
    # Weights only (no optimizer state) or another clip's policy: refused, not silently restarted.
    weights_only = tmp_path / "weights_only"
    weights_only.mkdir()
    for f in ("policy.json", "policy.safetensors"):
        (weights_only / f).write_bytes((out / "latest" / f).read_bytes())
    with pytest.raises(CheckpointError, match="optimizer"):
        Trainer(cfg, tmp_path / "x", resume=weights_only)
    cfg.env.clip = "deepmimic/punch"
    with pytest.raises(CheckpointError, match="trained on clip"):
        Trainer(cfg, tmp_path / "y", resume=out / "latest")


def test_a_mismatched_policy_is_refused(tiny_run):
    _, out = tiny_run
    meta = read_meta(out / "latest")
    with pytest.raises(CheckpointError, match="observations"):
        check_compatible(meta, meta["observation"]["size"] + 1, meta["action"]["joint_names"], "x")
    with pytest.raises(CheckpointError, match="joints"):
        check_compatible(meta, meta["observation"]["size"], meta["action"]["joint_names"][:-2], "x")
    with pytest.raises(CheckpointError, match="does not fit|weights"):
        load_into(ActorCritic(meta["observation"]["size"], 28, (64, 64), (64, 64)), out / "latest")


def test_corrupt_and_missing_checkpoints_are_clear_errors(tiny_run, tmp_path):
    _, out = tiny_run
    with pytest.raises(CheckpointError, match="no checkpoint"):
        read_meta(tmp_path / "nothing")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "policy.json").write_text((out / "latest" / "policy.json").read_text())
    (bad / "policy.safetensors").write_bytes(b"\x00" * 64)
    meta = read_meta(bad)
    with pytest.raises(CheckpointError, match="corrupt weights"):
        LoadedPolicy(bad, meta["observation"]["size"], meta["action"]["joint_names"])
    (bad / "policy.json").write_text("{ not json")
    with pytest.raises(CheckpointError, match="corrupt metadata"):
        read_meta(bad)


def test_a_loaded_policy_refuses_nan_observations(tiny_run):
    _, out = tiny_run
    meta = read_meta(out / "latest")
    policy = LoadedPolicy(out / "latest", meta["observation"]["size"], meta["action"]["joint_names"])
    with pytest.raises(ValueError, match="NaN"):
        policy.act(np.full(meta["observation"]["size"], np.nan))


def test_evaluation_is_deterministic_and_reports_the_measures(tiny_run):
    _, out = tiny_run
    a = evaluate(out / "latest", episodes=4, seconds=1.0)
    b = evaluate(out / "latest", episodes=4, seconds=1.0)
    assert a["tracking_error_cm"] == b["tracking_error_cm"] and a["survival"] == b["survival"]
    assert 0 <= a["survival"]["rate"] <= 1 and a["tracking_error_cm"]["root_relative"] > 0


def test_normalizer_matches_numpy_statistics():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.0, size=(1000, 4)).astype(np.float32)
    norm = Normalizer(4)
    for chunk in np.split(data, 10):
        norm.update(torch.from_numpy(chunk))
    np.testing.assert_allclose(norm.mean.numpy(), data.mean(0), rtol=1e-4)
    np.testing.assert_allclose(norm.var.numpy(), data.var(0), rtol=1e-3)
    bad = torch.from_numpy(data[:5].copy())
    bad[2, 1] = float("nan")
    bad[4, 0] = float("inf")
    mean = norm.mean.clone()
    norm.update(bad)                    # the finite rows count, the others not
    assert torch.isfinite(norm.mean).all() and torch.isfinite(norm.var).all() and not torch.equal(norm.mean, mean)


def _rollout(model, tweak=None, reward_shift: float = 0.0):
    """4 steps of 8 worlds of 6 observations acted on by `model`, random rewards, returns
    computed; `tweak(t, log_prob)` may spoil a step's log-probabilities."""
    from bob_policy.ppo.storage import RolloutStorage
    storage = RolloutStorage(4, 8, 6, 3)
    for t in range(4):
        obs = torch.randn(8, 6)
        with torch.no_grad():
            action, log_prob, value = model.act(obs)
        if tweak is not None:
            tweak(t, log_prob)
        storage.add(obs, action, log_prob, value, torch.randn(8) + reward_shift, torch.zeros(8))
    storage.compute_returns(torch.zeros(8), 0.95, 0.95)
    return storage


def test_a_minibatch_that_is_not_finite_is_skipped_not_learned_from():
    from bob_policy.ppo.algorithm import PPO, PPOConfig
    torch.manual_seed(0)
    model = ActorCritic(6, 3, (16,), (16,))
    ppo = PPO(model, PPOConfig(epochs=1, num_minibatches=2, learning_rate=1e-3))

    def overflow(t, log_prob):
        if t == 2:
            log_prob[5] = -1e4          # an action the policy "could not have taken": its ratio overflows
    storage = _rollout(model, overflow)
    rate = ppo.learning_rate
    stats = ppo.update(storage)
    assert 1 <= stats["skipped_minibatches"] <= 2
    assert stats["learning_rate"] >= rate        # a skipped minibatch's (infinite) KL does not cut the rate
    assert all(torch.isfinite(p).all() for p in model.parameters())


def test_a_rollout_valued_in_one_pass_gives_the_returns_of_one_valued_step_by_step():
    from bob_policy.ppo.storage import RolloutStorage
    torch.manual_seed(0)
    steps, worlds = 6, 5
    obs, values = torch.randn(steps, worlds, 3), torch.randn(steps, worlds)
    rewards, last = torch.rand(steps, worlds), torch.randn(worlds)
    dones = (torch.rand(steps, worlds) < 0.3).float()
    time_up = dones * (torch.rand(steps, worlds) < 0.5).float()
    by_step, at_once = RolloutStorage(steps, worlds, 3, 2), RolloutStorage(steps, worlds, 3, 2)
    for t in range(steps):
        # the old way: the value known while acting, the time-up bootstrap added to the reward
        by_step.add(obs[t], torch.zeros(worlds, 2), torch.zeros(worlds), values[t],
                    rewards[t] + 0.95 * values[t] * time_up[t], dones[t])
        at_once.add(obs[t], torch.zeros(worlds, 2), torch.zeros(worlds), None, rewards[t], dones[t], time_up[t])
    at_once.set_values(values.reshape(-1))
    for s in (by_step, at_once):
        s.compute_returns(last, 0.95, 0.9)
    assert torch.allclose(by_step.returns, at_once.returns) and torch.allclose(by_step.advantages, at_once.advantages)
    assert time_up.any()                 # the bootstrap was exercised
    plain = RolloutStorage(steps, worlds, 3, 2)
    for t in range(steps):
        plain.add(obs[t], torch.zeros(worlds, 2), torch.zeros(worlds), values[t], rewards[t], dones[t])
    plain.compute_returns(last, 0.95, 0.9)
    assert not torch.allclose(plain.returns, at_once.returns)


def test_a_critic_warmup_update_moves_the_critic_and_nothing_of_the_actor():
    from bob_policy.ppo.algorithm import PPO, PPOConfig
    torch.manual_seed(0)
    model = ActorCritic(6, 3, (16,), (16,))
    ppo = PPO(model, PPOConfig(epochs=2, num_minibatches=2, learning_rate=1e-3))
    storage = _rollout(model, reward_shift=3.0)
    before = {k: v.clone() for k, v in model.state_dict().items()}
    rate = ppo.learning_rate
    ppo.update(storage, critic_only=True)
    after = model.state_dict()
    moved = {k for k in before if not torch.equal(before[k], after[k])}
    assert moved and all(k.startswith("critic.") for k in moved), moved
    assert ppo.learning_rate == rate             # no KL to read: the schedule stands still
    ppo.update(storage)
    assert any(not torch.equal(before[k], model.state_dict()[k]) for k in before if k.startswith("actor."))


def test_a_strike_policy_warm_started_from_imitation_acts_like_it(tiny_run, tmp_path):
    _, out = tiny_run
    from bob_policy.checkpoints.checkpoint import warm_start
    meta = read_meta(out / "latest")
    n, joints = meta["observation"]["size"], meta["action"]["joint_names"]
    source = ActorCritic(n, 28, (32, 32), (32, 32))
    load_into(source, out / "latest")
    target = ActorCritic(n + 4, 28, (32, 32), (32, 32))
    assert warm_start(target, out / "latest", n + 4, joints) == n
    obs = torch.randn(5, n)
    extra = torch.cat([obs, torch.randn(5, 4)], dim=1)
    with torch.no_grad():
        assert torch.allclose(target.act(extra, deterministic=True), source.act(obs, deterministic=True))
        assert torch.allclose(target.value(extra), source.value(obs))
    with pytest.raises(CheckpointError, match="cannot start"):
        warm_start(ActorCritic(n - 1, 28, (32, 32), (32, 32)), out / "latest", n - 1, joints)
    with pytest.raises(CheckpointError, match="needs"):
        warm_start(ActorCritic(n + 4, 28, (64, 64), (32, 32)), out / "latest", n + 4, joints)
    own = {"mode": meta["action"]["mode"], "action_scale": meta["action"]["action_scale"]}
    assert warm_start(ActorCritic(n, 28, (32, 32), (32, 32)), out / "latest", n, joints, own) == n
    for other in ({**own, "mode": "absolute"}, {**own, "action_scale": 2 * own["action_scale"]}):
        with pytest.raises(CheckpointError, match="other PD targets"):
            warm_start(ActorCritic(n, 28, (32, 32), (32, 32)), out / "latest", n, joints, other)


def test_a_strike_evaluation_counts_every_target_once(tmp_path):
    """Looping clip: one target per kick, so 2.6 s episodes resolve one to three
    targets each, every one a hit or a miss."""
    from bob_policy.checkpoints.checkpoint import save_checkpoint
    from bob_policy.training.train import policy_metadata
    from bob_sim.envs.imitation import ImitationEnv
    config = tmp_path / "strike.yaml"
    config.write_text(yaml.safe_dump({
        "name": "tiny_strike", "env": {"clip": "deepmimic/spinkick", "num_envs": 2, "action_scale": 0.2,
                                       "strike": {"distance": [0.45, 0.75], "bearing": 2.64}},
        "ppo": {"actor_hidden": [16], "critic_hidden": [16]}, "run": {"seed": 3}}))
    cfg = TrainConfig.load(config)
    env = ImitationEnv(cfg.env)
    folder = save_checkpoint(tmp_path / "policy", ActorCritic(env.num_obs, 28, (16,), (16,)), policy_metadata(cfg, env))
    env.close()
    result = evaluate(folder, episodes=6, seconds=2.6)
    s = result["strike"]
    assert 6 <= s["targets"] <= 18 and 0 <= s["hits"] <= s["targets"]
    assert s["hit_rate"] == pytest.approx(s["hits"] / s["targets"])
    m = s["misses"]         # every miss has a reason
    assert m["wide"] + m["slow"] + m["touched"] + m["fell"] == s["targets"] - s["hits"]
    bands = s["by_distance"]        # every target in one band of its drawn distance
    assert [b["distance_m"] for b in bands] == [[0.45, 0.55], [0.55, 0.65], [0.65, 0.75]]
    assert sum(b["targets"] for b in bands) == s["targets"] and sum(b["hits"] for b in bands) == s["hits"]
    for kind in ("wide", "slow", "touched", "fell"):
        assert sum(b[kind] for b in bands) == m[kind]
    assert result == evaluate(folder, episodes=6, seconds=2.6)      # deterministic, targets included
    # Every episode starts at least 0.5 s before its first strike (frame 22 at 30 Hz), so
    # its first target is shown as early as the later ones; --all-phases: the whole cycle.
    assert max(result["start_frames"]) <= 22 - 15
    assert max(evaluate(folder, episodes=6, seconds=0.5, all_phases=True)["start_frames"]) > 22


def test_handover_states_are_the_policys_own_and_train_a_follower(tiny_run, tmp_path, capsys):
    """A transition source that is a policy: its rollout states on the given frames,
    recorded by the trainer, become the follower's episode starts."""
    from bob_policy.training.handover import record_handover_states
    from bob_sim.envs.transitions import TransitionSource
    _, out = tiny_run
    states = record_handover_states(TransitionSource(policy=str(out / "latest"), frames=(0, 10), seconds=1.0),
                                    episodes=8, seed=1)
    assert len(states) > 0 and states.body_pos.shape == (len(states), 15, 3)
    assert np.all(np.isfinite(states.joint_pos)) and np.all(states.root_pos[:, 2] > 0.3)
    # Bob's state under the policy, not the clip's: no state is a reference frame.
    from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
    probe = ImitationEnv(ImitationConfig(clip="walk", num_envs=1))
    ref = probe.ref
    probe.close()
    gap = np.abs(states.joint_pos[:, None, :] - ref.joint_pos[None]).max(-1).min(-1)
    assert np.all(gap > 1e-6)
    # Shorter than the warm-up: nothing to hand over from, and the env says so.
    with pytest.raises(ValueError, match="no states"):
        follower = tmp_path / "follower.yaml"
        follower.write_text(yaml.safe_dump({
            "name": "follower", "env": {"clip": "deepmimic/punch", "num_envs": 4, "transitions": {
                "sources": [{"policy": str(out / "latest"), "seconds": 0.1}], "fraction": 1.0}},
            "ppo": {"steps_per_env": 8, "epochs": 1, "num_minibatches": 1, "actor_hidden": [16],
                    "critic_hidden": [16]},
            "run": {"max_samples": 32, "seed": 2, "torch_threads": 1}}))
        Trainer(TrainConfig.load(follower), tmp_path / "none")
    follower.write_text(follower.read_text().replace("seconds: 0.1", "seconds: 1.0"))
    Trainer(TrainConfig.load(follower), tmp_path / "run").train("test")
    assert "handover states from policy" in capsys.readouterr().out
    assert read_meta(tmp_path / "run" / "latest")["training"]["samples"] == 32


def test_a_source_is_recorded_as_the_app_starts_it(tiny_run, tmp_path, monkeypatch):
    """The punch always begins with a switch in the app: its recording episodes all
    start as its own transition starts (from the walk); a looping source does where
    it says so (`switched_in`)."""
    import bob_policy.training.handover as handover
    from bob_policy.checkpoints.checkpoint import save_checkpoint
    from bob_policy.training.train import policy_metadata
    from bob_sim.envs.imitation import ImitationEnv
    from bob_sim.envs.transitions import TransitionSource
    config = tmp_path / "punch.yaml"
    config.write_text(yaml.safe_dump({
        "name": "tiny_punch", "env": {"clip": "deepmimic/punch", "num_envs": 2, "transitions": {
            "sources": [{"clip": "deepmimic/walk"}], "frames": [0, 16], "fraction": 0.3}},
        "ppo": {"actor_hidden": [16], "critic_hidden": [16]}, "run": {"seed": 3}}))
    cfg = TrainConfig.load(config)
    env = ImitationEnv(cfg.env)
    folder = save_checkpoint(tmp_path / "punch", ActorCritic(env.num_obs, 28, (16,), (16,)), policy_metadata(cfg, env))
    env.close()
    seen = []

    class Watched(ImitationEnv):
        def __init__(self, cfg, **kw):
            seen.append(cfg)
            super().__init__(cfg, **kw)
    monkeypatch.setattr(handover, "ImitationEnv", Watched)
    states = handover.record_handover_states(TransitionSource(policy=str(folder), frames=(20, 40), seconds=1.0),
                                             episodes=4)
    assert seen[0].transitions.fraction == 1.0 and seen[0].transitions.frames == [0, 16]
    assert len(states) > 0
    handover.record_handover_states(TransitionSource(policy=str(folder), frames=(20, 40), seconds=1.0),
                                    episodes=4, depth=0)
    assert seen[1].transitions is None       # one level deep only
    # A source can say how the app starts it: this one-shot policy as if it ran long.
    handover.record_handover_states(TransitionSource(policy=str(folder), frames=(20, 40), seconds=1.0,
                                                     switched_in=False), episodes=4)
    assert seen[2].transitions is None
    # ... and a looping one as the app leaves it, one cycle after a switch to it.
    config.write_text(yaml.safe_dump({
        "name": "tiny_kick", "env": {"clip": "deepmimic/spinkick", "num_envs": 2, "transitions": {
            "sources": [{"clip": "deepmimic/walk"}], "fraction": 0.3}},
        "ppo": {"actor_hidden": [16], "critic_hidden": [16]}, "run": {"seed": 3}}))
    cfg = TrainConfig.load(config)
    env = ImitationEnv(cfg.env)
    kick = save_checkpoint(tmp_path / "kick", ActorCritic(env.num_obs, 28, (16,), (16,)), policy_metadata(cfg, env))
    env.close()
    for switched_in in (None, True):
        handover.record_handover_states(TransitionSource(policy=str(kick), frames=(0, 8), seconds=1.6,
                                                         switched_in=switched_in), episodes=4)
    assert seen[-2].transitions is None and seen[-1].transitions.fraction == 1.0
    with pytest.raises(ValueError, match="without transition starts"):
        handover.record_handover_states(TransitionSource(policy=str(tiny_run[1] / "latest"), switched_in=True), episodes=2)


def test_a_one_group_optimizer_state_resumes_with_the_critic_on_a_rate_of_its_own(tmp_path):
    """Every shipped optimizer state is one Adam group; the trainer now keeps the critic
    in a group of its own (ppo.critic_learning_rate). The moments carry over parameter
    for parameter, and the KL schedule then moves the actor's rate only."""
    from bob_policy.checkpoints.checkpoint import load_optimizer, save_checkpoint
    from bob_policy.ppo.algorithm import PPO, PPOConfig
    torch.manual_seed(0)
    model = ActorCritic(10, 4, (16,), (16,))
    old = torch.optim.Adam(model.parameters(), lr=3e-4)
    obs = torch.randn(8, 10)
    (model.actor(obs).pow(2).sum() + model.critic(obs).pow(2).sum() + model.log_std.sum()).backward()
    old.step()
    folder = save_checkpoint(tmp_path / "one_group", model, {}, optimizer=old)
    ppo = PPO(model, PPOConfig(critic_learning_rate=1e-3))
    assert [g["role"] for g in ppo.optimizer.param_groups] == ["actor", "critic"]   # log_std with the actor
    assert load_optimizer(ppo.optimizer, folder)
    for p in model.parameters():
        torch.testing.assert_close(ppo.optimizer.state[p]["exp_avg"], old.state[p]["exp_avg"])
    ppo.learning_rate = 1e-4
    ppo._adapt_learning_rate(kl=1.0)            # far over the KL target: the actor's rate drops
    rates = {g["role"]: g["lr"] for g in ppo.optimizer.param_groups}
    assert rates["actor"] < 1e-4 and rates["critic"] == 1e-3
    # Unset, the critic follows the actor's rate, as every shipped policy was trained.
    shared = PPO(model, PPOConfig())
    shared.learning_rate = 1e-4
    shared._adapt_learning_rate(kl=1.0)
    assert len({g["lr"] for g in shared.optimizer.param_groups}) == 1
    # Another network's state is refused with the reason.
    other = PPO(ActorCritic(10, 4, (16, 16), (16,)), PPOConfig())
    with pytest.raises(CheckpointError, match="optimizer state"):
        load_optimizer(other.optimizer, folder)


def test_a_target_curriculum_resumes_where_it_was_and_is_left_out_of_evaluation(tmp_path):
    from bob_policy.checkpoints.policy import policy_env_config
    config = tmp_path / "strike.yaml"
    config.write_text(yaml.safe_dump({
        "name": "tiny_strike", "env": {"clip": "deepmimic/spinkick", "num_envs": 4, "action_scale": 0.2,
                                       "strike": {"distance": [0.45, 0.75], "bearing": 2.64,
                                                  "curriculum": {"promote_at": 0.0, "window": 1, "step": 0.25}}},
        "ppo": {"steps_per_env": 40, "epochs": 1, "num_minibatches": 1, "actor_hidden": [16], "critic_hidden": [16]},
        "run": {"max_samples": 160, "seed": 3, "checkpoint_every": 1, "torch_threads": 1}}))
    out = tmp_path / "run"
    trainer = Trainer(TrainConfig.load(config), out)
    assert trainer.env.strike.level == 0.0
    trainer.train("test")
    meta = read_meta(out / "latest")
    level = meta["training"]["curriculum_level"]
    assert 0.0 < level <= 1.0 and meta["metrics"]["training"]["curriculum_level"] == level
    resumed = Trainer(TrainConfig.load(config), out, resume=True)
    assert resumed.env.strike.level == level
    resumed.env.close()
    # Evaluation draws from the stated distribution, whatever level training reached.
    env_cfg = policy_env_config(meta)
    assert env_cfg.strike.curriculum is None and env_cfg.strike.distance == (0.45, 0.75)


def _styles_config(tmp_path, distill, max_samples=2048):
    config = tmp_path / "styles.yaml"
    config.write_text(yaml.safe_dump({
        "name": "styles", "env": {"num_envs": 16, "action_scale": 0.2, "episode_start_s": 2.0,
                                  "selector": {"skill_set": "walk_styles", "hold_s": [0.5, 1.0]}},
        "ppo": {"steps_per_env": 32, "epochs": 4, "num_minibatches": 2, "actor_hidden": [64, 64],
                "critic_hidden": [32, 32]},
        "run": {"max_samples": max_samples, "seed": 3, "checkpoint_every": 100, "torch_threads": 1,
                "distill": distill}}))
    return TrainConfig.load(config)


def test_distillation_teaches_the_student_its_experts_actions(tmp_path):
    """DAgger from the specialists: the student's actions come near each selected skill's
    expert's, against an untrained student's (here the shipped walk stands in for all
    three experts)."""
    experts = {"walk": "walk", "zombie_walk": "walk", "stealthy_walk": "walk"}
    cfg = _styles_config(tmp_path, {"experts": experts, "samples": 1e9, "learning_rate": 1e-3}, max_samples=6144)
    trainer = Trainer(cfg, tmp_path / "run")
    untrained = ActorCritic(trainer.env.num_obs, trainer.env.num_actions, (64, 64), (32, 32))
    untrained.load_state_dict(trainer.model.state_dict())
    trainer.train("test", close=False)
    assert all(r["distilling"] for r in trainer.history)
    env, distiller = trainer.env, trainer.distiller
    obs = torch.as_tensor(env.reset(), dtype=torch.float32)
    errors = {"trained": 0.0, "untrained": 0.0}
    with torch.no_grad():
        for _ in range(20):
            label = distiller.label(obs)
            for name, model in (("trained", trainer.model), ("untrained", untrained)):
                errors[name] += float((model.act(obs, deterministic=True) - label).square().mean())
            obs = torch.as_tensor(env.step(label.numpy())[0], dtype=torch.float32)
    env.close()
    assert errors["trained"] < 0.6 * errors["untrained"], errors
    meta = read_meta(tmp_path / "run" / "latest")
    assert meta["skill_set"]["skills"] == ["walk", "zombie_walk", "stealthy_walk"]
    assert meta["observation"]["size"] == meta["skill_set"]["one_hot_offset"] + 3


def test_distillation_hands_over_to_ppo_and_refuses_a_missing_expert(tmp_path):
    cfg = _styles_config(tmp_path, {"experts": {"walk": "walk", "zombie_walk": "walk", "stealthy_walk": "walk"},
                                    "samples": 512}, max_samples=1536)
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.train("test")
    assert [r["distilling"] for r in trainer.history] == [True, False, False]
    assert trainer.history[-1]["kl"] > 0          # PPO's own update ran
    with pytest.raises(ValueError, match="no expert for"):
        Trainer(_styles_config(tmp_path, {"experts": {"walk": "walk"}}), tmp_path / "other")


def test_a_skill_without_an_expert_acts_on_its_own_and_is_left_out_of_the_regression(tmp_path):
    """experts: {skill: null}: no specialist for that clip yet. Its worlds execute the
    student's sample even at beta 1, and the distillation update stays finite."""
    experts = {"walk": "walk", "zombie_walk": None, "stealthy_walk": None}
    cfg = _styles_config(tmp_path, {"experts": experts, "samples": 1e9}, max_samples=1024)
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.train("test", close=False)
    assert all(r["distilling"] for r in trainer.history)
    assert math.isfinite(trainer.history[-1]["bc_loss"]) and math.isfinite(trainer.history[-1]["value_loss"])
    env, distiller = trainer.env, trainer.distiller
    obs = torch.as_tensor(env.reset(), dtype=torch.float32)
    env.reference.skill[:] = np.arange(env.num_envs) % 3
    student = torch.full((env.num_envs, env.num_actions), 7.0)
    executed = distiller.act(obs, student, samples=0)                  # beta = 1: experts wherever they exist
    walk = env.reference.skill == 0
    assert torch.isfinite(executed).all()
    assert torch.all(executed[~walk] == 7.0) and not torch.any(executed[walk] == 7.0)
    env.close()
    with pytest.raises(ValueError, match="name the expert"):
        Trainer(_styles_config(tmp_path, {"experts": {"walk": None, "zombie_walk": None, "stealthy_walk": None}}),
                tmp_path / "none")


def test_beta_anneals_over_beta_samples_then_holds_and_the_critic_warms_up_after_the_phase(tmp_path):
    """DAgger proper: beta reaches its end value at beta_samples and stays there for the
    rest of the phase (by default it anneals over the whole phase). The critic warm-up
    is counted from where PPO takes over: its first update after the phase moves only
    the critic."""
    experts = {"walk": "walk", "zombie_walk": "walk", "stealthy_walk": "walk"}
    trainer = Trainer(_styles_config(tmp_path, {"experts": experts, "samples": 4096, "beta_samples": 2048},
                                     max_samples=8192), tmp_path / "run")
    d = trainer.distiller
    assert [d.beta(n) for n in (0, 1024, 2048, 3072)] == [1.0, 0.5, 0.0, 0.0]
    d.cfg.beta_samples = None
    assert d.beta(1024) == 0.75 and d.beta(2048) == 0.5
    trainer.cfg.ppo.critic_warmup_samples = 4096
    actor = [p.detach().clone() for p in trainer.model.actor.parameters()]
    trainer.samples = 4096                                # the phase is over: PPO, critic only
    trainer.train("test", close=False)
    assert not any(r["distilling"] for r in trainer.history)
    assert all(torch.equal(a, p) for a, p in zip(actor, trainer.model.actor.parameters()))
    trainer.env.close()
    with pytest.raises(ValueError, match="beta_samples: 8192.0; expected 0 < it <= samples"):
        _styles_config(tmp_path, {"experts": experts, "samples": 4096, "beta_samples": 8192.0})


def test_a_run_with_changes_by_failure_reports_their_fall_rates(tmp_path):
    cfg = _styles_config(tmp_path, None, max_samples=1024)
    cfg.env.selector = type(cfg.env.selector).from_dict({"skill_set": "walk_styles", "hold_s": [0.5, 1.0],
                                                          "focus": {"window_s": 0.5}})
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.train("test", close=False)
    row = trainer.history[-1]
    assert 0.0 <= row["change_fall_rate"] <= row["change_fall_worst"] <= 1.0
    trainer.env.close()


def test_a_set_override_is_read_as_the_settings_type_optional_ones_too(tmp_path):
    """PyYAML reads `1e-4` as a string; a float setting whose default is None (the
    critic's own rate) must be coerced like the others, or Adam fails mid-run."""
    from bob_policy.training.train import TrainConfig
    path = tmp_path / "walk.yaml"
    path.write_text("env: {clip: deepmimic/walk}\n")
    cfg = TrainConfig.load(path, ("ppo.critic_learning_rate=1e-4", "ppo.critic_warmup_samples=2e5", "ppo.epochs=3"))
    assert cfg.ppo.critic_learning_rate == pytest.approx(1e-4) and isinstance(cfg.ppo.critic_learning_rate, float)
    assert cfg.ppo.critic_warmup_samples == 2e5 and cfg.ppo.epochs == 3
    with pytest.raises(ValueError, match="critic_learning_rate: cannot read 'fast' as float"):
        TrainConfig.load(path, ("ppo.critic_learning_rate=fast",))
