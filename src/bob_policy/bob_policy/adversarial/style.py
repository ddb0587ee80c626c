"""The style reward in the training loop: the discriminator judges every step.

Per step, from the env's info (Bob's state after the step, before any reset,
and the PD targets applied): AMP's (s, s') or APP's (s, a) features; the style
reward is D's; the reward PPO learns from is lerp(task, style, style_weight)
(the original: 0.5). After each PPO update the discriminator takes its updates
on a dataset batch against the iteration's own samples.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from bob_sim.core.config import from_mapping

from .dataset import ClipPairs, PolicyPairs
from .discriminator import Discriminator, DiscriminatorConfig, DiscriminatorTrainer
from .features import end_effector_index, pair_features, state_features


@dataclass
class AdversarialConfig:
    kind: str = "amp"                     # "amp": D(s, s') from the clips; "app": D(s, a) from the specialists
    dataset: str = "walk_styles"          # the skill set (clips for AMP; whose specialists for APP)
    experts: dict = field(default_factory=dict)   # APP: skill name -> specialist policy
    noise: float = 0.08                   # APP: the specialists' action noise (action units), the learner's
    record_episodes: int = 64             # APP: episodes recorded per specialist ...
    record_seconds: float = 4.0           # ... of at most this many simulated s each
    style_weight: float = 0.5             # reward = (1 - w) task + w style
    discriminator: DiscriminatorConfig = field(default_factory=DiscriminatorConfig)

    @classmethod
    def from_dict(cls, d: dict) -> "AdversarialConfig":
        d = dict(d)
        disc = from_mapping(DiscriminatorConfig, d.pop("discriminator", {}) or {}, "run.adversarial.discriminator")
        cfg = from_mapping(cls, d, "run.adversarial", discriminator=disc)
        if cfg.kind not in ("amp", "app"):
            raise ValueError(f"run.adversarial.kind: {cfg.kind!r}; expected 'amp' or 'app'")
        if not (int(cfg.record_episodes) >= 1 and float(cfg.record_seconds) > 0):
            raise ValueError(f"run.adversarial: record_episodes >= 1 and record_seconds > 0; got "
                             f"{cfg.record_episodes!r}, {cfg.record_seconds!r}")
        if not 0.0 <= cfg.style_weight <= 1.0:
            raise ValueError(f"run.adversarial.style_weight: {cfg.style_weight}; expected 0..1")
        return cfg


class StyleReward:
    def __init__(self, cfg: AdversarialConfig, env, seed: int = 0, nthread: int | None = None):
        self.cfg, self.env = cfg, env
        env.report_state = True
        self.ee = end_effector_index(env.layout.body_names)
        if cfg.kind == "amp":
            tracks = getattr(env.reference, "tracks", None)
            if tracks is None:
                raise ValueError("run.adversarial: AMP needs the env's dataset clips (env.dataset_starts)")
            self.dataset = ClipPairs(tracks, env.layout.body_names, seed)
        else:
            self.dataset = PolicyPairs(cfg.dataset, cfg.experts, cfg.noise, seed, nthread,
                                       episodes=int(cfg.record_episodes), seconds=float(cfg.record_seconds))
        probe = self.dataset.sample(2)
        self.disc = Discriminator(probe.shape[1], cfg.discriminator)
        self.trainer = DiscriminatorTrainer(self.disc)
        self.samples: list[torch.Tensor] = []
        self.prev = None

    def start(self) -> None:
        """Bob's state now, what the first step's pair begins from."""
        self.prev = {k: np.array(v) for k, v in self.env.bob_state().items()}

    def features(self, info: dict) -> np.ndarray:
        if self.cfg.kind == "amp":
            return pair_features(self.prev, info["state"], self.ee)
        return np.concatenate([state_features(self.prev, self.ee), info["pd_targets"]], axis=1)

    def step(self, info: dict) -> np.ndarray:
        """The step's style reward per world; then Bob's state (after any reset) is the next
        pair's beginning."""
        x = torch.as_tensor(self.features(info), dtype=torch.float32)
        self.samples.append(x)
        self.start()
        return self.disc.style_reward(x).numpy()

    def blend(self, task: np.ndarray, style: np.ndarray) -> np.ndarray:
        w = self.cfg.style_weight
        return (1.0 - w) * task + w * style

    def update(self) -> dict:
        policy = torch.cat(self.samples)
        self.samples = []
        return self.trainer.update(self.dataset.sample(len(policy)), policy)
