"""Reward terms: each a named function of the step's state, weighted and scaled by
config (`env.reward.weights`, `env.reward.scales`), in the way mjlab and MuJoCo
Playground name theirs.

A term is `fn(step: StepState, scale: float) -> (N,) array in [0, 1]`, registered
with `@reward_term("name")` in a module of this package. The imitation reward is
the weighted sum of the terms the config weights; a task's reward (envs/tasks) is
blended on top of it with the task's own weight.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..registry import Registry

TERMS: Registry = Registry("reward term", __name__)
reward_term = TERMS.register


@dataclass
class RewardConfig:
    """DeepMimic's imitation reward (its code, not its paper: the paper has no root term).

    weights: pose 0.5, velocity 0.05, end_effector 0.15, root 0.2, com 0.1
    scales:  pose 2, velocity 0.1, end_effector 40, root 5, com 10
    (DESIGN.md lists 10 for the end-effector scale; DeepMimic's code uses 40 on the
    sum of squared end-effector distances, which separates 5 cm from 10 cm errors
    far better: exp(-40*4*0.0025) = 0.67 against exp(-40*4*0.01) = 0.20.)
    A term with a weight and no scale gets scale 1.
    """
    weights: dict = field(default_factory=lambda: {"pose": 0.5, "velocity": 0.05, "end_effector": 0.15,
                                                   "root": 0.2, "com": 0.1})
    scales: dict = field(default_factory=lambda: {"pose": 2.0, "velocity": 0.1, "end_effector": 40.0,
                                                  "root": 5.0, "com": 10.0})


class RewardTerms:
    """The weighted terms of one config, in the order the config lists them."""

    def __init__(self, cfg: RewardConfig):
        self.cfg = cfg
        self.terms = [(name, TERMS.get(name), float(w), float(cfg.scales.get(name, 1.0)))
                      for name, w in cfg.weights.items()]

    def compute(self, step) -> dict[str, np.ndarray]:
        return {name: fn(step, scale) for name, fn, _, scale in self.terms}

    def total(self, values: dict[str, np.ndarray]) -> np.ndarray:
        weights = {name: w for name, _, w, _ in self.terms}
        return sum(weights[k] * v for k, v in values.items())
