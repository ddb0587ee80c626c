"""Walk to a target and strike it (DeepMimic's strike task, `SceneStrikeAMP`; issue 19).

Each world has one target, a sphere of `radius` (0.2 m) at a height in `height`
(U[1.2, 1.4] m above the floor), drawn around Bob's pelvis at a horizontal
distance in `distance` (U[1, 15] m) and any bearing. The task needs nothing of a
reference (it never reads `env.ref`), so it runs on an env with `dataset_starts`
as on a clip's. The policy sees the target as the navigate task sees its goal (the
unit direction in the pelvis heading frame, 2, and the horizontal distance, 1: the
same columns, so a navigation policy warm-starts this task walking to the target;
its distance capped at `seen_distance`, by default `distance`'s upper end, as the
navigate task caps it), then its height above the pelvis (1) and whether it has
been hit (1).

Hit rule, the strike task's (`envs.strike.StrikeRule`, judged at every physics
step): the surface of a body in `bodies` (the right hand or forearm) reaches the
sphere while moving toward its centre at `min_speed` (1.5 m/s) or more; pelvis,
torso or head (`forbidden`) touching it first, or in the same physics step, fails
the target.

Reward, DeepMimic's strike reward, with d the horizontal pelvis-target distance:
  hit (until the target is replaced)   1
  d < `near_distance` (1.4 m)          far_weight + near_weight * r_near   (0.3 + 0.3 r_near)
  else                                 far_weight * r_far                   (0.3 r_far)
  r_far  = 0.7 exp(-0.5 max(d - near_distance, 0)^2) + 0.3 r_vel
  r_near = max over the `bodies` b of 0.2 exp(-2 |p_tar - p_b|^2)
           + 0.8 clamp(v_b . u / min_speed, 0, 1)^2
with u the horizontal unit vector from the pelvis to the target, p_b, v_b the body's
origin and velocity, and r_vel the navigate task's (`envs.approach`: the centre of
mass's speed toward the target against v* = `speed`, 1 m/s, DeepMimic's and the
walk clip's own pace, so Bob walks over rather than jogs). The step a target fails
pays 0. The hit weight (0.4) is what 1 leaves: a hit pays 1, the best near step 0.6.

A target's life: hit, it pays 1 for U[`respawn_s`] s more (the hit flag on), then a
new one is drawn (at once with respawn_s [0, 0]); not hit within its time limit,
distance / `time_limit_speed` + `time_limit_s` (d / 0.7 m/s + 5 s, from when it was
drawn), it is replaced as a miss; failed, it is replaced at once. A failed target
does not end the episode (Bob is not hurt; the lost reward is the cost) unless
`fail_ends_episode` is set (then it ends it as a fall would); a fall ends it, as
always.

Events, per world and step: `hit` (a target hit), `failed` (a forbidden body got
there first), `missed` (a target replaced without a hit: timed out or failed, so
`missed` includes `failed`), `target_open` (an episode that ended early, by a fall
or a failure, on an open target: a miss too); the trainer's hit rate is
hit / (hit + missed + target_open), as for the strike task.

An evaluation puts worlds on fixed targets (`hold_targets`: kept until the world's
next reset, never replaced, after a hit, a failure or the time limit alike;
bob_policy.evaluation.strike_eval); training never calls it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ...core.config import from_mapping
from ..approach import approach_reward
from ..strike import StrikeRule
from .navigate import HELD, check_cap, goal_observation, seen_distance
from . import TaskReward, task


@dataclass
class WalkStrikeConfig:
    limb: str = "right_hand"              # the limb a strike goal names (bodies: what counts for it)
    bodies: tuple = ("right_hand", "right_forearm")
    distance: tuple = (1.0, 15.0)         # m from the pelvis, horizontal, when a target is drawn
    height: tuple = (1.2, 1.4)            # m above the floor
    radius: float = 0.2                   # m, the target sphere
    min_speed: float = 1.5                # m/s toward the centre for a hit; r_near's full-pay speed
    forbidden: tuple = ("pelvis", "torso", "head")   # touching the target with these first fails it
    near_distance: float = 1.4            # m, horizontal: r_near within, r_far beyond
    speed: float = 1.0                    # m/s: v*, r_far's speed toward the target that pays in full
    far_weight: float = 0.3
    near_weight: float = 0.3              # a hit pays 1 (its weight: 1 - far - near)
    respawn_s: tuple = (1.0, 2.0)         # s a hit target stays (paying 1) before the next
    time_limit_speed: float = 0.7         # m/s: a target unhit after distance / this ...
    time_limit_s: float = 5.0             # ... + this many s is missed
    weight: float = 1.0                   # the task's share of the env's reward
    seen_distance: Optional[float] = None # m: the observed distance's cap (None: distance's upper end)
    fail_ends_episode: bool = False       # a failed target ends the episode, as a fall does (training only)

    @property
    def cap(self) -> float:
        return seen_distance(self.distance, self.seen_distance)

    @classmethod
    def parse(cls, kind: str, settings: dict, where: str) -> "WalkStrikeConfig":
        where = f"{where}.{kind}"
        cfg = from_mapping(cls, settings, where)
        for name in ("distance", "height", "respawn_s"):
            r = getattr(cfg, name)
            if len(r) != 2 or not 0 <= float(r[0]) <= float(r[1]):
                raise ValueError(f"{where}.{name}: {list(r)}; expected [a, b] with 0 <= a <= b")
        positive = ("radius", "min_speed", "near_distance", "speed", "time_limit_speed")
        bad = [f"{n} {getattr(cfg, n)}" for n in positive if not getattr(cfg, n) > 0]
        if bad or not cfg.time_limit_s >= 0:
            raise ValueError(f"{where}: {', '.join(bad)} time_limit_s {cfg.time_limit_s}: expected "
                             f"{', '.join(positive)} > 0 and time_limit_s >= 0")
        if not (0 <= cfg.far_weight and 0 <= cfg.near_weight and cfg.far_weight + cfg.near_weight <= 1
                and 0 <= cfg.weight <= 1):
            raise ValueError(f"{where}: far_weight {cfg.far_weight}, near_weight {cfg.near_weight}, weight "
                             f"{cfg.weight}: expected weights >= 0, far + near <= 1, weight <= 1")
        if cfg.limb not in cfg.bodies:
            raise ValueError(f"{where}: limb {cfg.limb!r} is not among bodies {list(cfg.bodies)}, the bodies "
                             "a hit counts with (e.g. [right_hand, right_forearm])")
        check_cap(cfg, where)
        return cfg


def strike_goal_observation(target: np.ndarray, hit: np.ndarray, root_pos: np.ndarray,
                            root_quat: np.ndarray, cap: float = np.inf) -> np.ndarray:
    """(N, 5): each target (N, 3, world) as a navigate goal (its unit direction in the
    pelvis heading frame and its horizontal distance, at most `cap`: `goal_observation`),
    its height above the pelvis, and whether it has been hit. What a walk-and-strike
    policy sees, in training and in the strike app."""
    return np.concatenate([goal_observation(target, root_pos, root_quat, cap),
                           (target[:, 2] - root_pos[:, 2])[:, None],
                           hit[:, None].astype(float)], axis=1)


@task("walk_strike")
class WalkStrikePart:
    name = "walk_strike"
    obs_size = 5
    parse = staticmethod(WalkStrikeConfig.parse)

    def __init__(self, cfg: WalkStrikeConfig, env):
        unknown = sorted((set(cfg.bodies) | set(cfg.forbidden)) - set(env.layout.body_names))
        if unknown:
            raise ValueError(f"env.tasks.walk_strike: unknown bodies {unknown}; Bob's: {list(env.layout.body_names)}")
        self.cfg = cfg
        self.rule = StrikeRule(env.world.model, env.layout, cfg.bodies, cfg.forbidden, cfg.radius, cfg.min_speed)
        self.body_idx = np.array([env.layout.body_names.index(b) for b in cfg.bodies])
        n = env.num_envs
        self.dt = env.world.control_dt
        self.target = np.zeros((n, 3))
        self.drawn = np.zeros(n)                         # each target's drawn distance (m), for evaluations
        self.hit = np.zeros(n, dtype=bool)
        self.left = np.zeros(n, dtype=np.int64)          # steps until the target is replaced
        self.failed = np.zeros(n, dtype=bool)            # failed this step (replaced after it)
        self.held = np.zeros(n, dtype=bool)              # held by an evaluation (`hold_targets`): never replaced

    def _root(self, env):
        a = env.layout.root_qpos
        return env.world.qpos[:, a:a + 3], env.world.qpos[:, a + 3:a + 7]

    def _steps(self, seconds: np.ndarray) -> np.ndarray:
        return np.round(seconds / self.dt).astype(np.int64)

    def _draw(self, env, idx: np.ndarray) -> None:
        c = self.cfg
        pos, _ = self._root(env)
        d = env.rng.uniform(*c.distance, size=idx.size)
        bearing = env.rng.uniform(-np.pi, np.pi, size=idx.size)
        height = env.rng.uniform(*c.height, size=idx.size)
        self.target[idx] = np.stack([pos[idx, 0] + d * np.cos(bearing), pos[idx, 1] + d * np.sin(bearing),
                                     height], axis=1)
        self.drawn[idx] = d
        self.hit[idx] = False
        self.failed[idx] = False
        self.left[idx] = np.maximum(1, self._steps(d / c.time_limit_speed + c.time_limit_s))

    def reset(self, env, idx: np.ndarray, frames: np.ndarray) -> None:
        self.held[idx] = False
        self._draw(env, idx)

    def hold_targets(self, env, idx: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Worlds `idx` get these targets (world x, y, z) and keep them until their next
        reset: not replaced after a hit, a failure or the time limit (a fixed evaluation
        set). Each one's time limit runs from now, the task's rule on its horizontal
        distance from the pelvis now; returned in s (a whole number of control steps,
        at least one). The events are reported as in training (`missed` at the time
        limit for a target not hit by then; `failed`, and `missed` with it, at each touch
        of a forbidden body first); its reward goes on paying 1 after a hit."""
        c = self.cfg
        idx = np.asarray(idx, dtype=np.int64)
        targets = np.asarray(targets, dtype=float).reshape(len(idx), 3)
        pos, _ = self._root(env)
        d = np.linalg.norm(targets[:, :2] - pos[idx, :2], axis=1)
        self.target[idx] = targets
        self.drawn[idx] = d
        self.hit[idx] = False
        self.failed[idx] = False
        self.held[idx] = True
        self.left[idx] = np.maximum(1, self._steps(d / c.time_limit_speed + c.time_limit_s))
        return self.left[idx] * self.dt

    def observe(self, env) -> np.ndarray:
        return strike_goal_observation(self.target, self.hit, *self._root(env), cap=self.cfg.cap)

    def reward(self, env, step) -> TaskReward:
        c, s = self.cfg, env.world.sensor_layout
        sens = env.world.substep_sensors
        open_ = ~self.hit
        hit_first, touch_first, _, _ = self.rule.judge(sens[:, :, s.body_pos], sens[:, :, s.body_quat],
                                                       sens[:, :, s.body_linvel], sens[:, :, s.body_angvel],
                                                       self.target, open_)
        new_hit = open_ & hit_first
        self.failed = open_ & touch_first
        self.hit |= new_hit
        respawn = new_hit & ~self.held                   # a held target stays (its time limit runs on)
        if respawn.any():
            self.left[respawn] = self._steps(env.rng.uniform(*c.respawn_s, size=int(respawn.sum())))
        r = self.terms(self._root(env)[0], step.bob["com_vel"], step.bob["body_pos"][:, self.body_idx],
                       env.world.sensors[:, s.body_linvel][:, self.body_idx])
        reward = np.where(self.hit, 1.0, np.where(r["near"], c.far_weight + c.near_weight * r["r_near"],
                                                   c.far_weight * r["r_far"]))
        reward = np.where(self.failed, 0.0, reward)
        return TaskReward(reward, c.weight, {"hit": new_hit, "failed": self.failed.copy()})

    def terms(self, root_pos: np.ndarray, com_vel: np.ndarray, body_pos: np.ndarray,
              body_vel: np.ndarray) -> dict:
        """The reward's parts for every world's target: `near` (within near_distance,
        horizontally), `r_far`, `r_near`, from the pelvis position (N, 3), the centre of
        mass's velocity (N, 3) and the strike bodies' positions and velocities (N, K, 3)."""
        c = self.cfg
        delta = self.target[:, :2] - root_pos[:, :2]
        dist = np.linalg.norm(delta, axis=1)
        u = delta / np.maximum(dist, 1e-6)[:, None]
        r_far = (0.7 * np.exp(-0.5 * np.maximum(dist - c.near_distance, 0.0) ** 2)
                 + 0.3 * approach_reward(com_vel[:, :2], u, c.speed))
        close = np.exp(-2.0 * ((self.target[:, None, :] - body_pos) ** 2).sum(-1))          # (N, K)
        toward = (body_vel[..., :2] * u[:, None, :]).sum(-1) / c.min_speed
        r_near = (0.2 * close + 0.8 * np.clip(toward, 0.0, 1.0) ** 2).max(axis=1)
        return {"near": dist < c.near_distance, "distance": dist, "r_far": r_far, "r_near": r_near}

    def failure(self, env) -> np.ndarray:
        """With `fail_ends_episode`, the worlds whose target failed this step (a forbidden
        body got there first), except held ones (an evaluation judges a failure itself).
        A failure then costs what the rest of the episode would have paid, not just the
        step. Tried on the AMP prior, which from 3 M samples on had learned to walk into
        its targets (105 of 200 failed at 3.96 M): it did not stop it (130 of 200 at
        5.02 M), so the shipped configs leave it off (docs/priors.md)."""
        if not self.cfg.fail_ends_episode:
            return np.zeros(env.num_envs, dtype=bool)
        return self.failed & ~self.held

    def after_step(self, env, done: np.ndarray) -> dict:
        """Replace the targets whose life is over (hit and its U[respawn_s] s past, unhit
        past the time limit, failed) and report the ones resolved without a hit; a held
        target is reported alike but not replaced (its time limit reported once)."""
        self.left -= 1
        due = (self.left <= 0) | self.failed
        missed = due & ~self.hit
        cut = (env.steps >= env.max_episode_steps()) | env.reference.ended()   # time up: left unjudged
        open_ = done & ~cut & ~self.hit & ~missed
        replace = np.flatnonzero(due & ~done & ~self.held)   # an ended episode's worlds draw at their reset
        if replace.size:
            self._draw(env, replace)
        self.left[(self.left <= 0) & self.held] = HELD      # a held target's time limit: reported once
        return {"missed": missed, "target_open": open_}
