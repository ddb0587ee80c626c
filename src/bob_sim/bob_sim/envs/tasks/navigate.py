"""Walk to a goal on the ground (DeepMimic's target-location task, `SceneTargetAMP`).

Each world has a goal point on the floor, drawn around Bob's pelvis (a distance in
`distance`, any bearing) and replaced every U[`resample_s`] s, as DeepMimic's
target task does. The policy sees the unit direction to the goal in its heading
frame (2) and the distance (1), capped at `seen_distance` (by default the farthest
a goal is drawn, 15 m): a goal beyond it looks like one at the cap in its
direction. Without the cap a goal 25-30 m off (the far evaluation set, never drawn
in training) is an input the policy never saw, and most of its falls on those
goals came in the first 1-4 s, as it set off (docs/priors.md). Reward, DeepMimic's:
    0.6 exp(-0.5 d^2) + 0.4 r_vel,   r_vel = 1 within `radius`, else
    exp(-(4 / v*^2) max(v* - v_com . dir, 0)^2)
with v* = `speed`: 1 m/s, DeepMimic's, near the walk clip's own 1.1-1.3 m/s, so a
policy can reach it in the walk's style instead of being pushed to jog. A goal is
reached (`reached`, once per goal) when the pelvis is within `radius` of it; an
episode fails when Bob is farther than `fail_distance` from his goal. The success
rule and radius are bob_sim.core.navigation's, which the simulator judges goals by; the
observation is `goal_observation`, which the navigate app's policy node calls too.
An evaluation puts worlds on fixed goals (`hold_goals`: kept until the world's next
reset, never resampled; bob_policy.evaluation.navigate_eval); training never calls it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ...core.config import from_mapping
from ...core.navigation import SUCCESS_RADIUS, reached
from ..rotations import heading, rotate_yaw
from . import TaskReward, task

HELD = np.iinfo(np.int64).max       # steps until a held goal is replaced: never (`hold_goals`)


def goal_observation(goal: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray,
                     cap: float = np.inf) -> np.ndarray:
    """(N, 3): the unit direction to each goal (N, >= 2, world) in the pelvis heading
    frame, then the horizontal distance to it, at most `cap` (the task's
    `seen_distance`); what the policy sees of its goal, in training and in the
    navigate app (bob_policy.skills.navigate)."""
    delta = goal[:, :2] - root_pos[:, :2]
    dist = np.linalg.norm(delta, axis=1)
    local = rotate_yaw(-heading(root_quat), np.concatenate([delta, np.zeros((len(dist), 1))], axis=1))[:, :2]
    direction = local / np.maximum(dist, 1e-6)[:, None]
    return np.concatenate([direction, np.minimum(dist, cap)[:, None]], axis=1)


def seen_distance(distance, seen: Optional[float]) -> float:
    """The observed distance's cap of a navigate-style task: `seen` (its `seen_distance`),
    or by default the farthest a goal is drawn (`distance`'s upper end)."""
    cap = float(distance[1]) if seen is None else float(seen)
    if not cap > 0:
        raise ValueError(f"seen_distance {cap}: expected a distance > 0 (m)")
    return cap


@dataclass
class NavigateConfig:
    distance: tuple = (0.0, 15.0)         # m from the pelvis, horizontal, when a goal is drawn
    resample_s: tuple = (5.0, 10.0)       # a new goal every U[a, b] s
    radius: float = SUCCESS_RADIUS        # m: success (bob_sim.core.navigation)
    speed: float = 1.0                    # m/s: v*, the speed toward the goal that pays in full
    fail_distance: float = 20.0           # m from the goal: the episode fails
    weight: float = 0.5                   # the task's share of the reward
    seen_distance: Optional[float] = None # m: the observed distance's cap (None: distance's upper end)

    @classmethod
    def parse(cls, kind: str, settings: dict, where: str) -> "NavigateConfig":
        cfg = from_mapping(cls, settings, f"{where}.{kind}")
        lo, hi = (float(v) for v in cfg.distance)
        if not 0 <= lo <= hi or not cfg.radius > 0 or not cfg.speed > 0:
            raise ValueError(f"{where}.{kind}: distance {list(cfg.distance)}, radius {cfg.radius}, "
                             f"speed {cfg.speed}: expected 0 <= a <= b, radius > 0, speed > 0")
        check_cap(cfg, f"{where}.{kind}")
        return cfg

    @property
    def cap(self) -> float:
        return seen_distance(self.distance, self.seen_distance)


def check_cap(cfg, where: str) -> None:
    """A config's `seen_distance` is a distance > 0 (or None); a ValueError names `where`."""
    try:
        cfg.cap
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None


@task("navigate")
class NavigatePart:
    name = "navigate"
    obs_size = 3
    parse = staticmethod(NavigateConfig.parse)

    def __init__(self, cfg: NavigateConfig, env):
        self.cfg = cfg
        n = env.num_envs
        self.goal = np.zeros((n, 2))
        self.left = np.zeros(n, dtype=np.int64)          # steps until the goal is replaced
        self.reached = np.zeros(n, dtype=bool)
        self.dt = env.world.control_dt

    def _root(self, env):
        a = env.layout.root_qpos
        return env.world.qpos[:, a:a + 3], env.world.qpos[:, a + 3:a + 7]

    def _draw(self, env, idx: np.ndarray) -> None:
        pos, _ = self._root(env)
        d = env.rng.uniform(*self.cfg.distance, size=idx.size)
        bearing = env.rng.uniform(-np.pi, np.pi, size=idx.size)
        self.goal[idx] = pos[idx, :2] + d[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=1)
        lo, hi = self.cfg.resample_s
        self.left[idx] = np.maximum(1, np.round(env.rng.uniform(lo, hi, size=idx.size) / self.dt))
        self.reached[idx] = False

    def reset(self, env, idx: np.ndarray, frames: np.ndarray) -> None:
        self._draw(env, idx)

    def hold_goals(self, idx: np.ndarray, goals: np.ndarray) -> None:
        """Worlds `idx` get these goals (world x, y, ...) and keep them, not replaced every
        U[resample_s] s, until their next reset or call: a fixed evaluation set."""
        self.goal[idx] = np.asarray(goals, dtype=float)[:, :2]
        self.left[idx] = HELD
        self.reached[idx] = False

    def _to_goal(self, env) -> tuple[np.ndarray, np.ndarray]:
        pos, _ = self._root(env)
        delta = self.goal - pos[:, :2]
        return delta, np.linalg.norm(delta, axis=1)

    def observe(self, env) -> np.ndarray:
        return goal_observation(self.goal, *self._root(env), cap=self.cfg.cap)

    def reward(self, env, step) -> TaskReward:
        c = self.cfg
        delta, dist = self._to_goal(env)
        direction = delta / np.maximum(dist, 1e-6)[:, None]
        toward = (step.bob["com_vel"][:, :2] * direction).sum(1)
        r_vel = np.exp(-(4.0 / c.speed ** 2) * np.maximum(c.speed - toward, 0.0) ** 2)
        inside = reached(dist, c.radius)
        r_vel = np.where(inside, 1.0, r_vel)
        new = inside & ~self.reached
        self.reached |= inside
        return TaskReward(0.6 * np.exp(-0.5 * dist ** 2) + 0.4 * r_vel, c.weight, {"reached": new})

    def failure(self, env) -> np.ndarray:
        return self._to_goal(env)[1] > self.cfg.fail_distance

    def after_step(self, env, done: np.ndarray) -> dict:
        self.left -= 1
        due = np.flatnonzero((self.left <= 0) & ~done)
        if due.size:
            self._draw(env, due)
        return {}
