"""Every shipped training config and policy loads as it is: the file formats the
layout and the env's parts must keep (configs, policy folders, clips)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bob_policy.checkpoints.checkpoint import read_meta
from bob_policy.checkpoints.policy import LoadedPolicy, policy_env_config
from bob_policy.training.train import TrainConfig
from bob_sim.envs.imitation import ImitationEnv

PACKAGE = Path(__file__).resolve().parent.parent
CONFIGS = sorted((PACKAGE / "config" / "train").glob("*.yaml"))
POLICIES = sorted(p.parent for p in (PACKAGE / "policies").glob("*/policy.json"))


def test_there_is_something_to_check():
    assert len(CONFIGS) >= 7 and len(POLICIES) >= 6


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_every_training_config_loads(path):
    cfg = TrainConfig.load(path)
    assert cfg.name and cfg.env.clip and cfg.ppo.epochs > 0 and cfg.run.max_samples > 0


@pytest.mark.parametrize("folder", POLICIES, ids=lambda p: p.name)
def test_every_shipped_policy_loads_into_the_env_it_was_trained_in(folder):
    """Its env is rebuilt from its metadata (clip, task, action scale) and its network
    loads and acts on that env's first observation."""
    meta = read_meta(folder)
    env = ImitationEnv(policy_env_config(meta, num_envs=2), nthread=1)
    try:
        assert env.num_obs == meta["observation"]["size"]
        policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names), threads=1)
        actions = policy.act(env.reset_at(np.zeros(2, dtype=int)))
        assert actions.shape == (2, env.num_actions) and np.all(np.isfinite(actions))
    finally:
        env.close()
