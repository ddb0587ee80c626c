"""The adversarial priors' warm start: the specialists distilled into the prior's form.

One short distillation (run through `./bob train`'s main, then resumed) serves the
tests; the prior is the real navigate_amp config, its trainer warm-started from it.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from bob_policy.checkpoints.checkpoint import CheckpointError, read_meta
from bob_policy.ppo.networks import ActorCritic
from bob_policy.training.prior_distill import HindsightGoals, LabelBuffer, PriorDistillRun, absolute_labels, resync
from bob_policy.training.train import TrainConfig, Trainer, main
from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
from bob_sim.envs.rotations import heading, rotate_yaw

CONFIGS = Path(__file__).resolve().parents[1] / "config" / "train"
PRIOR = CONFIGS / "navigate_amp.yaml"
EXPERTS = {"walk": "walk", "walk_turn_left": "walk_turn_left", "walk_turn_right": "walk_turn_right", "stand": None}
NUM_ENVS = 16


def _config(tmp_path, max_samples, **prior_distill):
    path = tmp_path / "init.yaml"
    path.write_text(yaml.safe_dump({
        "name": "init", "env": {"selector": {"skill_set": "navigate", "hold_s": [2.0, 4.0]}, "action_scale": 0.2,
                                "fall_bodies": "all_but_feet", "num_envs": NUM_ENVS, "episode_start_s": 20.0,
                                "episode_end_s": 20.0},
        "ppo": {"steps_per_env": 32, "epochs": 4, "num_minibatches": 2},
        "run": {"max_samples": max_samples, "seed": 4, "checkpoint_every": 100, "torch_threads": 1,
                "physics_threads": 1,
                "prior_distill": {"prior": str(PRIOR), "experts": EXPERTS, "beta": [1.0, 0.5],
                                  "beta_samples": 4096, "goal_distance": [0.5, 15.0], **prior_distill}}}))
    return path


@pytest.fixture(scope="module")
def distilled(tmp_path_factory):
    root = tmp_path_factory.mktemp("prior_distill")
    config, out = _config(root, 2048), root / "run"
    assert main([str(config), "--out", str(out)]) == 0          # ./bob train CONFIG
    first = read_meta(out / "latest")["training"]
    run = PriorDistillRun(TrainConfig.load(config), out, resume=True)
    assert run.samples == first["samples"] == 2048
    run.cfg.run.max_samples = 8192
    run.train("test", close=False)
    yield run
    run.close()


@pytest.fixture(scope="module")
def amp_trainer(distilled, tmp_path_factory):
    """navigate_amp's own trainer, warm-started from the distilled checkpoint."""
    cfg = TrainConfig.load(PRIOR, (f"env.num_envs={NUM_ENVS}", "run.torch_threads=1", "run.physics_threads=1",
                                   "run.max_samples=0"))
    trainer = Trainer(cfg, tmp_path_factory.mktemp("amp") / "run", init=distilled.out / "latest")
    yield trainer
    trainer.env.close()


def _goal_part(env):
    return next(t for t in env.tasks if t.name == "navigate")


def test_the_student_sees_what_the_prior_env_shows_for_the_same_state_and_goal(distilled, amp_trainer):
    run, prior = distilled, amp_trainer.env
    for _ in range(5):
        run.env.step(run.distiller.label(torch.as_tensor(run.env.observe(), dtype=torch.float32)).numpy())
    student = run.student_obs().numpy()
    goals = run.goals.goals()
    prior.world.state[:], prior.world.sensors[:] = run.env.world.state, run.env.world.sensors
    _goal_part(prior).goal[:] = goals
    assert student.shape == (NUM_ENVS, prior.num_obs)
    np.testing.assert_array_equal(student, prior.observe().astype(np.float32))     # as the trainer reads it
    # The goal part: the direction to the goal in Bob's heading frame, then its distance.
    a = run.env.layout.root_qpos
    root, quat = run.env.world.qpos[:, a:a + 3], run.env.world.qpos[:, a + 3:a + 7]
    delta = np.concatenate([goals - root[:, :2], np.zeros((NUM_ENVS, 1))], axis=1)
    np.testing.assert_allclose(student[:, -1], np.linalg.norm(delta, axis=1), rtol=1e-6)
    np.testing.assert_allclose(student[:, -3:-1] * student[:, -1:], rotate_yaw(-heading(quat), delta)[:, :2],
                               atol=1e-6)


def test_the_students_absolute_action_applies_the_experts_pd_targets(distilled, amp_trainer):
    """The expert's residual, converted, executed in the prior's own env from the same
    state, gives the same PD targets and the same next state."""
    run, prior = distilled, amp_trainer.env
    obs = torch.as_tensor(run.env.observe(), dtype=torch.float32)
    residual = run.distiller.label(obs)
    student_action = absolute_labels(run.env, residual, run.prior_scale)
    prior.world.state[:], prior.world.sensors[:] = run.env.world.state, run.env.world.sensors
    _, _, _, expert_info = run.env.step(residual.numpy(), auto_reset=False)
    _, _, _, prior_info = prior.step(student_action.double().numpy(), auto_reset=False)
    np.testing.assert_allclose(prior_info["pd_targets"], expert_info["pd_targets"], atol=1e-6)
    assert np.abs(prior_info["pd_targets"]).max() > 0.3       # real poses, not the all-zero one
    np.testing.assert_allclose(prior.world.qpos, run.env.world.qpos, atol=1e-5)
    run.env.reset()


def test_the_distilled_checkpoint_warm_starts_the_priors_trainer(distilled, amp_trainer, tmp_path):
    run, trainer = distilled, amp_trainer
    student, prior = run.model.state_dict(), trainer.model.state_dict()
    for key in ("normalizer.mean", "normalizer.var", "actor.0.weight", "actor.4.bias", "log_std"):
        assert torch.equal(student[key], prior[key]), key
    assert torch.allclose(prior["log_std"].exp(), torch.tensor(trainer.cfg.ppo.init_std))
    assert float(prior["normalizer.count"]) > 8000          # the distillation's statistics, not a fresh start
    meta = read_meta(run.out / "latest")
    assert meta["kind"] == "prior_distill" and meta["action"]["mode"] == "absolute"
    assert meta["action"]["action_scale"] == trainer.cfg.env.action_scale
    assert meta["observation"]["size"] == trainer.env.num_obs
    path = trainer.train("test", close=False)                  # 0 samples: the warm start as the run keeps it
    assert read_meta(path)["training"]["init"] == str(run.out / "latest")
    # The same start serves APP: its env, network and exploration are AMP's.
    app = TrainConfig.load(CONFIGS / "navigate_app.yaml")
    amp = TrainConfig.load(PRIOR)
    assert app.env == amp.env
    assert (app.ppo.actor_hidden, app.ppo.critic_hidden, app.ppo.init_std) == \
        (amp.ppo.actor_hidden, amp.ppo.critic_hidden, amp.ppo.init_std)


def test_a_short_distillation_brings_the_student_near_its_experts(distilled):
    run = distilled
    env = run.env
    assert [r["samples"] for r in run.history][-1] == 8192 and all(math.isfinite(r["bc_loss"]) for r in run.history)
    history = json.loads((run.out / "latest" / "history.json").read_text())
    assert len(history) == len(run.history) == 8192 // (32 * NUM_ENVS)
    p = run.prior.ppo
    untrained = ActorCritic(run.model.normalizer.mean.numel(), env.num_actions, p.actor_hidden, p.critic_hidden)
    obs = torch.as_tensor(env.reset(), dtype=torch.float32)
    run.goals.draw(np.arange(env.num_envs))
    untrained.normalizer.update(run.student_obs())
    errors = {"trained": 0.0, "untrained": 0.0}
    with torch.no_grad():
        for _ in range(30):
            s_obs = run.student_obs()
            residual = run.distiller.label(obs)
            label = absolute_labels(env, residual, run.prior_scale)
            for name, model in (("trained", run.model), ("untrained", untrained)):
                errors[name] += float((model.act(s_obs, deterministic=True) - label).square().mean())
            next_obs, _, done, info = env.step(residual.numpy())
            run.goals.draw(np.flatnonzero(done | info["selection_changed"]))
            obs = torch.as_tensor(next_obs, dtype=torch.float32)
    assert errors["trained"] < 0.25 * errors["untrained"], errors


def test_the_hindsight_goal_is_where_the_reference_will_be(distilled):
    """The placed reference root `goal_ahead_s` ahead (a standing clip: where Bob stands);
    moved out along that direction to the drawn distance when it lies beyond the radius."""
    cfg = ImitationConfig.from_dict({"selector": {"skill_set": "navigate", "hold_s": [5.0, 5.0]}, "num_envs": 4,
                                     "action_scale": 0.2})
    env = ImitationEnv(cfg, nthread=1)
    try:
        env.reset_at(np.array([0, 5, 10, 20]))
        ref = env.reference
        ref.skill[:] = [0, 1, 2, 3]                      # walk, turn left, turn right, stand
        ref.turn[:] = [0.0, 0.7, -1.2, 0.0]
        ref.shift[:3] = [[0, 0, 0], [1.0, -2.0, 0], [0.5, 0.5, 0]]
        goals = HindsightGoals(env, (2.0, 2.0), 0.5, None, np.random.default_rng(0))
        k = 60
        assert list(goals.ahead) == [k] * 4
        # The standing reference placed where Bob is: his goal is under his feet.
        a = env.layout.root_qpos
        root = env.world.qpos[:, a:a + 2]
        stand = ref.tracks[3]
        ref.shift[3, :2] = root[3] - stand.root_pos[stand.index(np.array([ref.frame[3] + k]))[0][0], :2]
        got = goals.goals()
        for w in range(4):
            track = ref.tracks[ref.skill[w]]
            i, _ = track.index(np.array([ref.frame[w] + k]))
            ahead = track.root_pos[i] + track.offset(np.array([ref.frame[w] + k]))
            want = rotate_yaw(np.array([ref.turn[w]]), ahead)[0, :2] + ref.shift[w, :2]
            np.testing.assert_allclose(got[w], want, atol=1e-9)
        now = ref.state()["root_pos"][:, :2]
        moved = np.linalg.norm(got - now, axis=1)
        assert moved[0] > 1.5 and moved[3] < 0.2, moved     # walking 2 s ahead; standing: where he stands
        stretched = HindsightGoals(env, (2.0, 2.0), 0.5, (8.0, 9.0), np.random.default_rng(0))
        stretched.draw(np.arange(4))
        assert list(stretched.ahead) == [k] * 4
        far = stretched.goals()
        near, out = np.linalg.norm(got - root, axis=1), np.linalg.norm(far - root, axis=1)
        beyond = near > 0.5
        assert list(beyond) == [True, True, True, False], near
        np.testing.assert_allclose(out[beyond], np.maximum(near, stretched.far)[beyond])
        np.testing.assert_allclose(far[~beyond], got[~beyond])
        unit = lambda v: v / np.linalg.norm(v, axis=1, keepdims=True)  # noqa: E731
        np.testing.assert_allclose(unit(far - root)[beyond], unit(got - root)[beyond], atol=1e-9)
        # A range of look-aheads: per world, drawn with each episode and selection, a turn's
        # goal then lies farther round its circle.
        ranged = HindsightGoals(env, (1.0, 7.0), 0.5, None, np.random.default_rng(0))
        ranged.draw(np.arange(4))
        assert np.all((30 <= ranged.ahead) & (ranged.ahead <= 210)) and len(set(ranged.ahead)) > 1
    finally:
        env.close()


def test_a_resync_places_each_reference_on_bob_at_his_nearest_frame(distilled):
    """What keeps the expert's labels a function of the student's view: after Bob has
    drifted, his reference is taken up again where he is."""
    env, ref = distilled.env, distilled.env.reference
    obs = env.reset()
    for _ in range(10):                                        # the experts, in step with their references
        obs = env.step(distilled.distiller.label(torch.as_tensor(obs, dtype=torch.float32)).numpy())[0]
    ref.frame += 12                                            # then out of step: 0.4 s ahead, 0.5 m off
    ref.shift[:, :2] += 0.5
    bob = env.bob_state()
    before = env.tracking_error(env.step_state().bob, env.step_state().ref)["global"]
    idx = np.arange(env.num_envs)
    resync(env, idx)
    placed = ref.state()
    np.testing.assert_allclose(placed["root_pos"][:, :2], bob["root_pos"][:, :2], atol=1e-9)
    np.testing.assert_allclose(np.cos(heading(placed["root_quat"]) - heading(bob["root_quat"])), 1.0, atol=1e-9)
    for w in idx:
        c = ref.skill[w]
        frame, _ = ref.matchers[c].nearest(bob["body_pos"][w], bob["root_pos"][w], bob["root_quat"][w],
                                           bob["root_lin_vel"][w])
        assert ref.frame[w] == frame
    after = env.tracking_error(env.step_state().bob, env.step_state().ref)["global"]
    assert after.mean() < 0.5 * before.mean(), (before.mean(), after.mean())
    env.reset()


def test_the_experts_act_with_the_students_exploration_noise(distilled):
    """expert_noise (DART): where the expert acts, the PD targets it applies lie about the
    student's std (the prior's init_std, rad) from the label; off, on it."""
    run, samples = distilled, distilled.samples
    std = float(run.model.log_std.detach().exp().mean())
    try:
        run.samples = 0                                        # beta 1: every world's expert acts
        for noise, low, high in ((True, 0.7 * std, 1.3 * std), (False, 0.0, 1e-6)):
            run.cfg.run.prior_distill.expert_noise = noise
            obs = torch.as_tensor(run.env.reset(), dtype=torch.float32)
            with torch.no_grad():
                (_, _, _, info), labels, share = run.step(obs, run.student_obs())
            assert share == 1.0
            spread = float(np.std(info["pd_targets"] - run.prior_scale * labels.double().numpy()))
            assert low <= spread <= high, (noise, spread, std)
    finally:
        run.samples, run.cfg.run.prior_distill.expert_noise = samples, True
        run.env.reset()


def test_the_label_buffer_keeps_the_latest_labelled_samples():
    buf = LabelBuffer(5, 2, 1)
    buf.add(torch.arange(8.0).reshape(4, 2), torch.tensor([[0.0], [float("nan")], [2.0], [3.0]]))
    buf.add(torch.arange(8.0, 14.0).reshape(3, 2), torch.tensor([[4.0], [5.0], [6.0]]))
    assert buf.count == 5 and sorted(buf.labels[:, 0].tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]
    obs, labels = buf.sample(50)
    assert torch.equal(obs[:, 0], torch.tensor([{2.0: 4.0, 3.0: 6.0, 4.0: 8.0, 5.0: 10.0, 6.0: 12.0}[float(v)]
                                                for v in labels[:, 0]]))


def test_bad_configs_and_checkpoints_are_refused_with_the_reason(distilled, tmp_path):
    with pytest.raises(ValueError, match="not skills of it"):
        PriorDistillRun(TrainConfig.load(_config(tmp_path, 0, experts={**EXPERTS, "jog": "walk"})), tmp_path / "a")
    with pytest.raises(ValueError, match="navigate"):
        PriorDistillRun(TrainConfig.load(_config(tmp_path, 0, prior=str(CONFIGS / "walk.yaml"))), tmp_path / "b")
    with pytest.raises(ValueError, match="goal_distance"):
        TrainConfig.load(_config(tmp_path, 0, goal_distance=[5.0, 1.0]))
    with pytest.raises(ValueError, match="goal_ahead_s"):
        TrainConfig.load(_config(tmp_path, 0, goal_ahead_s="soon"))
    assert TrainConfig.load(_config(tmp_path, 0, goal_ahead_s=3)).run.prior_distill.goal_ahead_s == (3.0, 3.0)
    with pytest.raises(CheckpointError, match="not a prior distillation"):
        PriorDistillRun(TrainConfig.load(_config(tmp_path, 0)), tmp_path / "c",
                        resume=CONFIGS.parents[1] / "policies" / "walk")
    # The distilled checkpoint is a warm start (--init), not a PPO run to go on with.
    with pytest.raises(CheckpointError, match="pass it as --init"):
        Trainer(TrainConfig.load(PRIOR, ("env.num_envs=2",)), tmp_path / "d", resume=distilled.out / "latest")
