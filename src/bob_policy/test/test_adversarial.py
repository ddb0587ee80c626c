"""The adversarial prior's parts: the discriminator's features, loss and style reward."""
import numpy as np
import pytest
import torch

from bob_description.model import BobLayout, load_bob
from bob_policy.adversarial.discriminator import Discriminator, DiscriminatorConfig, DiscriminatorTrainer
from bob_policy.adversarial.features import clip_pairs, end_effector_index, pair_features, state_size
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.envs.batch import BatchWorld
from bob_sim.envs.reference import ReferenceTrack
from bob_sim.envs.rotations import quat_mul, rotate_yaw, yaw_quat


def _tracks(*names):
    world = BatchWorld(1, nthread=1)
    try:
        return [ReferenceTrack.build(load_clip(resolve_clip(n), world.layout), world.model, world.layout,
                                     world.control_dt) for n in names], world.layout
    finally:
        world.close()


def _state(track, i):
    return {k: getattr(track, k)[i] for k in ("root_pos", "root_quat", "root_lin_vel", "root_ang_vel",
                                             "joint_pos", "joint_vel", "body_pos")}


def test_pair_features_do_not_depend_on_where_bob_is_or_faces_but_see_the_turn():
    (walk,), layout = _tracks("walk")
    ee = end_effector_index(layout.body_names)
    i = np.arange(5, 15)
    before, after = _state(walk, i - 1), _state(walk, i)
    base = pair_features(before, after, ee)
    assert base.shape == (10, 2 * state_size(layout.num_joints))
    yaw = np.full(10, 1.3)
    shift = np.array([4.0, -2.0, 0.0])

    def moved(s, turn):
        out = dict(s)
        out["root_pos"] = rotate_yaw(turn, s["root_pos"]) + shift
        out["root_quat"] = quat_mul(yaw_quat(turn), s["root_quat"])
        out["root_lin_vel"], out["root_ang_vel"] = rotate_yaw(turn, s["root_lin_vel"]), rotate_yaw(turn, s["root_ang_vel"])
        out["body_pos"] = rotate_yaw(turn, s["body_pos"]) + shift
        return out
    np.testing.assert_allclose(pair_features(moved(before, yaw), moved(after, yaw), ee), base, atol=1e-9)
    # Turned between the two states: the pair shows it.
    turned = pair_features(moved(before, yaw), moved(after, yaw + 0.3), ee)
    assert np.abs(turned - base).max() > 0.1


def test_the_discriminator_tells_a_dataset_from_other_motion_and_rewards_the_dataset():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    (walk, zombie), layout = _tracks("walk", "zombie_walk")
    ee = end_effector_index(layout.body_names)
    rng = np.random.default_rng(0)
    expert = torch.as_tensor(clip_pairs(walk, rng, 1024, ee), dtype=torch.float32)
    other = torch.as_tensor(clip_pairs(zombie, rng, 1024, ee), dtype=torch.float32)
    disc = Discriminator(expert.shape[1], DiscriminatorConfig(hidden=(64, 64), learning_rate=1e-3, minibatch=256))
    trainer = DiscriminatorTrainer(disc)
    before = float(disc.style_reward(expert).mean() - disc.style_reward(other).mean())
    for _ in range(60):
        stats = trainer.update(expert, other)
    assert stats["d_accuracy"] > 0.9
    gap = float(disc.style_reward(expert).mean() - disc.style_reward(other).mean())
    assert gap > 0.5 and gap > before + 0.4


def test_the_style_reward_is_one_for_the_dataset_and_zero_for_the_policy():
    disc = Discriminator(3, DiscriminatorConfig(hidden=(8,)))
    with torch.no_grad():
        for p in disc.net.parameters():
            p.zero_()
        disc.net[-1].bias.fill_(1.0)
        assert torch.allclose(disc.style_reward(torch.zeros(2, 3)), torch.ones(2))
        disc.net[-1].bias.fill_(-1.0)
        assert torch.allclose(disc.style_reward(torch.zeros(2, 3)), torch.zeros(2))


def _prior_config(tmp_path, kind, experts=None):
    import yaml
    from bob_policy.training.train import TrainConfig
    skills = tmp_path / "walks.yaml"
    skills.write_text("skills:\n  - {name: walk, clip: deepmimic/walk}\n  - {name: jog, clip: deepmimic/jog}\n")
    adversarial = {"kind": kind, "dataset": str(skills), "discriminator": {"hidden": [32, 32], "minibatch": 64}}
    if experts:
        adversarial["experts"] = experts
    config = tmp_path / f"{kind}.yaml"
    config.write_text(yaml.safe_dump({
        "name": f"navigate_{kind}",
        "env": {"num_envs": 8, "dataset_starts": str(skills), "action_mode": "absolute", "action_scale": 1.0,
                "reward": {"weights": {}}, "episode_start_s": 2.0,
                "tasks": [{"kind": "navigate", "distance": [1.0, 5.0], "weight": 1.0}]},
        "ppo": {"steps_per_env": 16, "epochs": 2, "num_minibatches": 2, "actor_hidden": [32, 32],
                "critic_hidden": [32, 32]},
        "run": {"max_samples": 256, "seed": 2, "checkpoint_every": 100, "torch_threads": 1,
                "adversarial": adversarial}}))
    return TrainConfig.load(config)


def test_an_amp_run_trains_its_discriminator_and_keeps_it_in_the_checkpoint(tmp_path):
    from bob_policy.checkpoints.checkpoint import CheckpointError, read_meta
    from bob_policy.training.train import Trainer
    cfg = _prior_config(tmp_path, "amp")
    trainer = Trainer(cfg, tmp_path / "run")
    # No reference: Bob's own state and the goal, nothing of a clip's phase or pose.
    assert trainer.env.num_obs == trainer.env.obs_builder.size + 3
    trainer.train("test")
    row = trainer.history[-1]
    assert 0.0 <= row["d_accuracy"] <= 1.0 and "d_loss" in row
    meta = read_meta(tmp_path / "run" / "latest")
    assert meta["adversarial"]["kind"] == "amp"
    disc = tmp_path / "run" / "latest" / "discriminator.safetensors"
    assert disc.exists()
    cfg.run.max_samples = 512
    resumed = Trainer(cfg, tmp_path / "run", resume=True)
    for a, b in zip(resumed.style.disc.state_dict().values(), trainer.style.disc.state_dict().values()):
        assert torch.equal(a, b)
    disc.write_bytes(b"not a safetensors file")
    with pytest.raises(CheckpointError, match="corrupt"):
        Trainer(cfg, tmp_path / "run", resume=True)


def test_app_pairs_are_recorded_from_the_specialists_with_the_learners_noise(tmp_path):
    from bob_policy.adversarial.dataset import record_policy_pairs
    quiet = record_policy_pairs("walk", noise=0.0, episodes=4, seconds=1.0)
    noisy = record_policy_pairs("walk", noise=0.3, episodes=4, seconds=1.0)
    n = 28
    assert quiet.shape[1] == state_size(n) + n and len(quiet) > 100
    # The first step: the same start states (same seed), the targets apart by the noise
    # (0.3 action units at the walk's 0.2 rad a unit).
    np.testing.assert_array_equal(noisy[:4, :-n], quiet[:4, :-n])
    assert 0.03 < float((noisy[:4, -n:] - quiet[:4, -n:]).std()) < 0.12
    from bob_policy.training.train import Trainer
    with pytest.raises(ValueError, match="no specialist"):
        Trainer(_prior_config(tmp_path, "app", experts={"walk": "walk"}), tmp_path / "app")
