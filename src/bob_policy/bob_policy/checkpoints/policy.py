"""A trained policy loaded for use: checkpoint -> network -> actions. No pickle."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ..ppo.networks import ActorCritic
from .checkpoint import CheckpointError, check_compatible, load_into, read_meta


class LoadedPolicy:
    def __init__(self, folder: Path, num_obs: int, joint_names: list[str], threads: int = 0):
        if threads:
            # One small forward pass per control step: a thread pool only adds latency.
            torch.set_num_threads(threads)
        self.folder = Path(folder)
        self.meta = read_meta(self.folder)
        check_compatible(self.meta, num_obs, joint_names, str(self.folder))
        net = self.meta.get("network", {})
        self.model = ActorCritic(num_obs, len(joint_names), tuple(net.get("actor_hidden", (512, 256))),
                                 tuple(net.get("critic_hidden", (512, 256))))
        load_into(self.model, self.folder)
        self.model.eval()
        # One pass now: torch's first call on a network costs several ms (allocation,
        # kernel choice), which would land on the step a skill first runs.
        self.act(np.zeros(num_obs, dtype=np.float32))

    @property
    def clip(self) -> str:
        return self.meta["clip"]["name"]

    @property
    def action_scale(self) -> float:
        return float(self.meta["action"]["action_scale"])

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions (the Gaussian's mean) for a batch of observations."""
        obs = np.asarray(obs, dtype=np.float32)
        if not np.all(np.isfinite(obs)):
            raise ValueError("observation has NaN/inf values; refusing to act on it")
        return self.model.act(torch.from_numpy(np.atleast_2d(obs)), deterministic=True).numpy()


def clip_from_meta(folder: Path) -> str:
    meta = read_meta(folder)
    try:
        return meta["clip"]["name"]
    except KeyError:
        raise CheckpointError(f"{folder}: metadata names no clip") from None


def policy_env_config(meta: dict, keep_transitions: bool = False, **overrides):
    """The env a policy trained in (clip, task, action scale), without what only
    training uses (its reward weights; its transition starts, unless kept; its target
    curriculum: a policy is judged on the stated targets), with `overrides`."""
    from bob_sim.envs.imitation import ImitationConfig
    drop = ("reward",) if keep_transitions else ("reward", "transitions")
    if meta["config"]["env"].get("dataset_starts"):
        drop = tuple(k for k in drop if k != "reward")   # a prior's reward is its task's alone: weights {}
    env = {k: v for k, v in meta["config"]["env"].items() if k not in drop}
    if env.get("strike"):
        env["strike"] = {k: v for k, v in env["strike"].items() if k != "curriculum"}
    return ImitationConfig.from_dict({**env, **overrides})
