"""Sampling the skill changes a multi-skill policy gets wrong more often (issue 17).

A multi-clip env (bob_sim.envs.multi_clip) changes each world's selection every
U[hold_s] s to another skill, by default uniformly. With `env.selector.focus` set,
the next skill is drawn instead in proportion to how often each change from the
current skill has ended in a fall: a fall within `window_s` of a change counts
against its ordered pair (from, to), a change that got through the window counts
for it. Each pair's rate is a running estimate, `decay` per resolved change of that
pair (older outcomes count less as the policy improves), starting at a prior of one
fall in two; the weights are the rates, raised to at least `floor` x the largest, so
a pair the policy has learned is still seen.

Why: the original trained its walk styles for 207 M samples with changes drawn
uniformly; a policy that handles most changes spends most of its changes on what
it already does. Sampling by failure is the prioritised-replay idea applied to the
curriculum (e.g. Schaul et al. 2016; DeepMimic's early termination made falls the
signal).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.config import from_mapping


@dataclass
class SwitchFocusConfig:
    window_s: float = 2.0      # a fall this soon after a change counts against its pair (eval-styles' window)
    decay: float = 0.98        # each resolved change of a pair scales its counts by this first
    floor: float = 0.2         # a pair's weight is at least this share of the largest one

    @classmethod
    def from_dict(cls, d: dict) -> "SwitchFocusConfig":
        cfg = from_mapping(cls, d or {}, "env.selector.focus")
        if not (cfg.window_s > 0 and 0 < cfg.decay <= 1 and 0 < cfg.floor <= 1):
            raise ValueError(f"env.selector.focus: window_s {cfg.window_s}, decay {cfg.decay}, floor {cfg.floor}: "
                             "expected window_s > 0, 0 < decay <= 1, 0 < floor <= 1")
        return cfg


class SwitchFocus:
    """Per ordered pair of skills, the running fall rate after a change; draws changes by it."""

    def __init__(self, cfg: SwitchFocusConfig, num_skills: int, num_envs: int, control_dt: float):
        self.cfg = cfg
        k = num_skills
        self.changes = np.ones((k, k))                 # resolved changes (decayed), prior 1 ...
        self.falls = np.full((k, k), 0.5)              # ... of which fell: a prior rate of 0.5
        self.window = max(1, int(round(cfg.window_s / control_dt)))
        self.pair = np.full((num_envs, 2), -1, dtype=np.int64)   # each world's open change (from, to)
        self.left = np.zeros(num_envs, dtype=np.int64)           # steps until it is judged survived

    def rates(self) -> np.ndarray:
        """(k, k): the estimated fall rate of each change from (row) to (column); the diagonal unused."""
        return self.falls / self.changes

    def summary(self) -> dict:
        """The estimated fall rate after a change, over all pairs (by their changes) and
        the worst pair's: what training reports (`change_fall_rate`, `change_fall_worst`)."""
        off = ~np.eye(len(self.changes), dtype=bool)
        return {"change_fall_rate": round(float(self.falls[off].sum() / self.changes[off].sum()), 3),
                "change_fall_worst": round(float(self.rates()[off].max()), 3)}

    def weights(self, current: np.ndarray) -> np.ndarray:
        """(n, k): the probability of each next skill for worlds on skills `current` (never the same one)."""
        r = self.rates()[current]
        r[np.arange(len(current)), current] = 0.0
        top = r.max(axis=1, keepdims=True)
        w = np.where(top > 0, np.maximum(r, self.cfg.floor * top), 1.0)     # no fall known: uniformly
        w[np.arange(len(current)), current] = 0.0
        return w / w.sum(axis=1, keepdims=True)

    def choose(self, rng: np.random.Generator, current: np.ndarray) -> np.ndarray:
        """The next skill for worlds now on `current`, drawn by `weights`."""
        cum = np.cumsum(self.weights(current), axis=1)
        u = rng.random(len(current))[:, None] * cum[:, -1:]
        return np.minimum((u > cum).sum(axis=1), cum.shape[1] - 1)

    def changed(self, idx: np.ndarray, old: np.ndarray, new: np.ndarray) -> None:
        """Worlds `idx` changed from `old` to `new` this step: their pairs are open."""
        self.pair[idx, 0], self.pair[idx, 1] = old, new
        self.left[idx] = self.window

    def step(self, fell: np.ndarray, done: np.ndarray) -> None:
        """After a step: an open change that fell is judged against its pair, one whose
        window passed for it; an episode that ended otherwise (time up) leaves it unjudged."""
        open_ = self.pair[:, 0] >= 0
        self.left[open_] -= 1
        fell_now = open_ & fell
        survived = open_ & ~fell & (self.left <= 0)
        for mask, outcome in ((fell_now, 1.0), (survived, 0.0)):
            for i, j in self.pair[mask]:
                self.changes[i, j] = self.cfg.decay * self.changes[i, j] + 1.0
                self.falls[i, j] = self.cfg.decay * self.falls[i, j] + outcome
        self.pair[fell_now | survived | done] = -1
