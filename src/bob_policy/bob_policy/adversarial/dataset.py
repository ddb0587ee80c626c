"""The discriminator's dataset: what "moving like the specialists" means.

AMP: pairs of consecutive states (s, s') from the skill set's clips, at random
times (`features.clip_pairs`). APP: state-action pairs (s, a) recorded by running
each clip's specialist in its own training env. The specialists act with the
exploration noise the learner acts with (`noise`, in action units): a
deterministic expert against a learner that explores can be told apart by the
noise alone. The action is the absolute PD target the simulator received, the one
form both sides share (a specialist acts around its reference, a prior policy has
none).
"""
from __future__ import annotations

import numpy as np
import torch

from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.multi_clip import SkillSet

from ..checkpoints.checkpoint import read_meta
from ..checkpoints.library import resolve_policy
from ..checkpoints.policy import LoadedPolicy, policy_env_config
from .features import clip_pairs, end_effector_index, state_features


class ClipPairs:
    """AMP's dataset: (s, s') pairs drawn afresh from the clips each time."""

    def __init__(self, tracks, body_names, seed: int = 0):
        self.tracks = tracks
        self.ee = end_effector_index(body_names)
        self.rng = np.random.default_rng(seed)

    def sample(self, n: int) -> torch.Tensor:
        which = self.rng.integers(0, len(self.tracks), size=n)
        parts = [clip_pairs(t, self.rng, int((which == c).sum()), self.ee) for c, t in enumerate(self.tracks)
                 if (which == c).any()]
        return torch.as_tensor(np.concatenate(parts), dtype=torch.float32)


def record_policy_pairs(policy: str, noise: float, episodes: int = 64, seconds: float = 4.0, seed: int = 0,
                        nthread: int | None = None) -> np.ndarray:
    """(N, features) of (s, a) pairs from a specialist run in its own env (its task
    too: punch_strike sees its strike target, drawn as in its training), its actions
    with Gaussian noise of `noise`, from reference state initialisation; states after
    a fall, or after the episode ended, are not kept: a one-shot clip's (the punch's)
    ends at the clip's end, and past it the expert would be recorded holding the last
    frame, a state it never trained in (a third of the punch's pairs)."""
    folder = resolve_policy(policy)
    meta = read_meta(folder)
    cfg = policy_env_config(meta, num_envs=episodes, seed=seed, episode_start_s=seconds, episode_end_s=seconds)
    env = ImitationEnv(cfg, nthread=nthread)
    rng = np.random.default_rng(seed)
    try:
        expert = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names))
        ee = end_effector_index(env.layout.body_names)
        obs = env.reset()
        alive = np.ones(episodes, dtype=bool)
        rows = []
        for _ in range(int(round(seconds / env.world.control_dt))):
            before = {k: np.array(v) for k, v in env.bob_state().items()}
            action = expert.act(obs) + noise * rng.standard_normal((episodes, env.num_actions))
            obs, _, done, info = env.step(action, auto_reset=False)
            alive &= ~info["fell"] & ~info["nan"]
            if alive.any():
                rows.append(np.concatenate([state_features(before, ee), info["pd_targets"]], axis=1)[alive])
            alive &= ~done
            if not alive.any():
                break
        return np.concatenate(rows) if rows else np.zeros((0, 0))
    finally:
        env.close()


class PolicyPairs:
    """APP's dataset: (s, a) pairs recorded from every skill's specialist, sampled evenly."""

    def __init__(self, skill_set: str, experts: dict, noise: float, seed: int = 0, nthread: int | None = None,
                 episodes: int = 64, seconds: float = 4.0):
        skills = SkillSet.load(skill_set)
        missing = sorted(set(skills.skills) - set(experts))
        if missing:
            raise ValueError(f"APP dataset {skills.name}: no specialist for {missing}")
        self.pairs = [record_policy_pairs(experts[s], noise, episodes, seconds, seed=seed, nthread=nthread)
                      for s in skills.skills]
        for name, p in zip(skills.skills, self.pairs):
            if len(p) == 0:
                raise ValueError(f"APP dataset: specialist {experts[name]!r} gave no pairs (it fell at once)")
        self.rng = np.random.default_rng(seed)

    def sample(self, n: int) -> torch.Tensor:
        which = self.rng.integers(0, len(self.pairs), size=n)
        rows = [p[self.rng.integers(0, len(p), size=int((which == c).sum()))] for c, p in enumerate(self.pairs)]
        return torch.as_tensor(np.concatenate(rows), dtype=torch.float32)
