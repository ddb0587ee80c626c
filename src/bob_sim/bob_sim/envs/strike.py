"""Strike a target while imitating (the original work's strike task), in bulk.

Every strike of the reference gets its own target: around where Bob's pelvis
will be at the clip's strike frame (the reference's, carried onto Bob) (by default the frame where the limb moves fastest),
at a distance, a bearing (relative to the reference heading at the cycle's
start, plus `bearing`, within +-`angle`) and a height drawn from the config. A
looping clip's target is replaced `respawn_after_s` after the strike it was for,
hit or missed, so a long episode trains (and an evaluation counts) one target per
cycle rather than one per episode. The policy sees the target in its heading
frame and whether it has been hit, so it learns to bend the motion to where the
target is. A hit: the surface of the named limb's bodies reaching the target
sphere while it moves toward the centre at `min_speed` or more (the original
rule: thigh, shin or foot for a kick, at >= 1.5 m/s), judged as the simulator
judges it (surface distance, bob_sim.core.tasks.GoalMonitor); the
pelvis, torso or head touching it first fails it (also the original rule, and
the simulator's: a policy must not learn to barge into its target). The reach
variant (`kind: reach`) is the same task without the speed rule: the limb has to
get to the target, not through it. Task
reward (DeepMimic's strike): exp(-scale * d^2) of the limb's closest surface
distance to the sphere before the hit, 1 after it, 0 once the target is missed
(until it is replaced).

Training may draw its targets from an easier distribution first
(`TargetCurriculum`): a *level* from 0 (the curriculum's own ranges, e.g. the
clip's own arc) to 1 (the stated distribution) that rises by a step whenever the
hit rate over the last `window` resolved targets reaches `promote_at`. A policy
fine-tuned on the full distribution from the start learns to kick its clip's arc
and never to step back from a near target or turn onto an off-centre one; moving
the targets off the arc a little at a time keeps most kicks rewarded while it
learns to. Evaluation always draws from the stated distribution.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import mujoco
import numpy as np

from ..core.config import from_mapping
from .rotations import cross, heading, quat_rotate, rotate_yaw


@dataclass
class TargetCurriculum:
    """Where training's targets start (level 0) and how they move to the stated ones."""
    distance: tuple = (0.65, 0.75)        # m, level 0's distance range (lerped to StrikeConfig.distance)
    angle: float = 0.1                    # rad, level 0's half-angle (lerped to StrikeConfig.angle)
    promote_at: float = 0.8               # the hit rate over a window that moves the level up a step
    window: int = 1000                    # resolved targets (hits and misses) per judgement
    step: float = 0.1                     # level added per promotion (1 / step promotions to the stated)


@dataclass
class StrikeConfig:
    kind: str = "strike"                  # "strike": the speed rule below; "reach": touching it is enough
    limb: str = "right_foot"
    bodies: tuple = ("right_foot", "right_shin", "right_thigh")   # bodies that count for a hit
    distance: tuple = (0.4, 0.6)          # m from the reference pelvis at the strike frame, horizontal
    bearing: float = 0.0                  # rad, centre of the bearings, from the cycle-start heading
    angle: float = 0.5                    # rad either side of the bearing
    strike_frame: int = -1                # reference frame of the strike; -1: where the limb is fastest
    height: tuple = (1.3, 1.4)            # m above the floor
    radius: float = 0.2
    min_speed: float = 1.5                # m/s toward the centre
    reward_scale: float = 4.0
    weight: float = 0.3                   # task share of the reward; imitation gets 1 - weight
    weight_ramp_samples: float = 0.0      # task share grows 0 -> weight over this many samples
    respawn_after_s: float = 0.3          # a looping clip's next target appears this long after a strike
    miss_after_s: float = 0.1             # an unhit target pays nothing from this long after its strike
    forbidden: tuple = ("pelvis", "torso", "head")   # touching the target with these fails it (original rule)
    curriculum: Optional[TargetCurriculum] = None    # training only: easier targets first

    @classmethod
    def from_dict(cls, d: dict) -> "StrikeConfig":
        d = dict(d)
        cur = d.pop("curriculum", None)
        cur = from_mapping(TargetCurriculum, cur, "env.strike.curriculum") if cur else None
        return from_mapping(cls, d, "env.strike", curriculum=cur)


def limb_points(model: mujoco.MjModel, layout, bodies) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample points (body index, local position, geom half-thickness there) along each
    limb geom: capsule ends and middle, a box's centre line; enough to find a contact
    within a few cm."""
    body_idx, local, thick = [], [], []
    for name in bodies:
        bid = model.body(name).id
        b = layout.body_names.index(name)
        for g in range(model.ngeom):
            if model.geom_bodyid[g] != bid:
                continue
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, model.geom_quat[g])
            rot = rot.reshape(3, 3)
            size = model.geom_size[g]
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                pts = [model.geom_pos[g] + rot[:, 2] * s * size[1] for s in (-1.0, -0.5, 0.0, 0.5, 1.0)]
                t = size[0]
            elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                pts = [model.geom_pos[g] + rot[:, 0] * s * size[0] for s in (-1.0, 0.0, 1.0)]
                t = min(size[1], size[2])
            else:
                pts = [model.geom_pos[g].copy()]
                t = size[0]
            for p in pts:
                body_idx.append(b)
                local.append(p)
                thick.append(t)
    return np.array(body_idx, dtype=int), np.array(local, dtype=float).reshape(-1, 3), np.array(thick, dtype=float)


def point_distances(body_pos, body_quat, point_body, point_local, target):
    """(N, ..., P) distances of body-fixed points to the target centres (N, 3), the
    vectors to them, and the points' offsets from their bodies' origins; the body
    arrays are (N, ..., B, k)."""
    q = body_quat[..., point_body, :]
    arm = quat_rotate(q, np.broadcast_to(point_local, q.shape[:-1] + (3,)))
    target = target.reshape((len(target),) + (1,) * (body_pos.ndim - 2) + (3,))
    to_target = target - (body_pos[..., point_body, :] + arm)
    return np.linalg.norm(to_target, axis=-1), to_target, arm


class StrikeRule:
    """The hit rule, in bulk (the strike task's and the walk-and-strike task's): a hit
    is any point of the limb's bodies whose surface (its geom's half-thickness around
    the sampled centre line, as the simulator's goal monitor measures: a centre-line
    point would have to get 3-5 cm deeper into the sphere than the simulator asks)
    reaches the target sphere while moving toward its centre at `min_speed` or more
    (the point's own velocity: body velocity plus rotation); a forbidden body touching
    the target first fails it."""

    def __init__(self, model: mujoco.MjModel, layout, bodies, forbidden, radius: float, min_speed: float):
        self.point_body, self.point_local, self.point_thick = limb_points(model, layout, bodies)
        self.forbidden_body, self.forbidden_local, self.forbidden_thick = limb_points(model, layout, forbidden)
        self.radius, self.min_speed = radius, min_speed

    def surface(self, body_pos, body_quat, body_linvel, body_angvel, target):
        """(N, ..., P) distance from every limb point's surface to the target centre
        (N, 3), and the point's speed toward the centre."""
        dist, to_target, arm = point_distances(body_pos, body_quat, self.point_body, self.point_local, target)
        vel = body_linvel[..., self.point_body, :] + cross(body_angvel[..., self.point_body, :], arm)
        return dist - self.point_thick, (vel * to_target).sum(-1) / np.maximum(dist, 1e-6)

    def judge(self, body_pos, body_quat, body_linvel, body_angvel, target, can_hit):
        """Over a control step's S physics steps (body arrays (N, S, B, ...)): per world
        whether a hit came first (`hit_first`; only where `can_hit`), whether a forbidden
        body touched first or in the same physics step (`touch_first`), and the limb
        points' surface distances and speeds (N, S, P). Every physics step is judged:
        a kicking foot crosses a 20 cm target in one control step."""
        steps = body_pos.shape[1]
        touch = np.any(point_distances(body_pos, body_quat, self.forbidden_body, self.forbidden_local, target)[0]
                       <= self.radius + self.forbidden_thick, axis=-1)                     # (N, S)
        d, speed = self.surface(body_pos, body_quat, body_linvel, body_angvel, target)      # (N, S, P)
        strikes = np.any((d <= self.radius) & (speed >= self.min_speed), axis=-1) & can_hit[:, None]
        first_touch = np.where(touch.any(1), touch.argmax(1), steps)
        first_hit = np.where(strikes.any(1), strikes.argmax(1), steps)
        return first_hit < first_touch, (first_touch < steps) & (first_touch <= first_hit), d, speed


def target_observation(target: np.ndarray, hit: np.ndarray, root_pos: np.ndarray,
                       root_quat: np.ndarray) -> np.ndarray:
    """(N, 4): each target (N, 3) in the pelvis heading frame, origin at the pelvis, and
    whether it has been hit."""
    rel = rotate_yaw(-heading(root_quat), target - root_pos)
    return np.concatenate([rel, hit[:, None].astype(float)], axis=1)


def limb_strike_frame(cfg: StrikeConfig, ref, layout) -> int:
    """The frame of the cycle a strike task's targets are for: the config's, or where
    the limb moves fastest."""
    if cfg.strike_frame >= 0:
        return cfg.strike_frame
    limb = layout.body_names.index(cfg.limb)
    speed = np.linalg.norm(np.diff(ref.body_pos[:, limb], axis=0), axis=1)
    return int(np.argmax(speed[:ref.num_frames]))


def next_strike(ref, frames: np.ndarray, strike_frame: int) -> np.ndarray:
    """Absolute frame of the reference's next strike (at `strike_frame` of its cycle) at
    or after absolute `frames`; a one-shot clip's one strike."""
    if not ref.loop:
        return np.full_like(frames, strike_frame)
    i, _ = ref.index(frames)
    return frames - i + strike_frame + np.where(i > strike_frame, ref.num_frames, 0)


def place_targets(ref, strike: np.ndarray, now: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray,
                  bearing: float, distance: np.ndarray, turn_by: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(N, 3) targets for the reference's strikes at absolute frames `strike`, placed at
    absolute frames `now` with Bob's root at `root_pos`, `root_quat`: `distance` from
    where the reference pelvis will be then, carried onto Bob, toward the cycle-start
    heading plus `bearing` plus `turn_by`, at `height`. Bob drifts from the clip's path
    over the cycles (half a metre and more of global error), and the original work's
    targets are placed relative to the character, not to the clip. The one geometry
    of training's targets and of the skill manager's (bob_policy.skills.manager)."""
    k, _ = ref.index(strike)
    i, _ = ref.index(now)
    ref_root = ref.root_pos[i] + ref.offset(now)
    turn = heading(root_quat) - heading(ref.root_quat[i])
    anchor = root_pos + rotate_yaw(turn, ref.root_pos[k] + ref.offset(strike) - ref_root)
    yaw = heading(ref.root_quat[np.zeros_like(k)]) + turn + bearing + turn_by
    return np.stack([anchor[:, 0] + distance * np.cos(yaw), anchor[:, 1] + distance * np.sin(yaw),
                     np.broadcast_to(height, distance.shape)], axis=1)


class StrikeTask:
    def __init__(self, cfg: StrikeConfig, model: mujoco.MjModel, layout, num_envs: int, rng: np.random.Generator,
                 ref):
        if cfg.kind not in ("strike", "reach"):
            raise ValueError(f"env.strike.kind: {cfg.kind!r}; expected 'strike' or 'reach'")
        self.cfg, self.rng, self.n, self.ref = cfg, rng, num_envs, ref
        self.min_speed = cfg.min_speed if cfg.kind == "strike" else -np.inf
        self.rule = StrikeRule(model, layout, cfg.bodies, cfg.forbidden, cfg.radius, self.min_speed)
        r = self.rule        # its sample points, by the names strike_reference reads
        self.point_body, self.point_local, self.point_thick = r.point_body, r.point_local, r.point_thick
        self.forbidden_body, self.forbidden_local, self.forbidden_thick = (r.forbidden_body, r.forbidden_local,
                                                                           r.forbidden_thick)
        self.strike_frame = limb_strike_frame(cfg, ref, layout)
        self.respawn_frames = int(round(cfg.respawn_after_s / ref.dt))
        self.miss_frames = int(round(cfg.miss_after_s / ref.dt))
        self.target = np.zeros((num_envs, 3))
        self.hit = np.zeros(num_envs, dtype=bool)
        self.failed = np.zeros(num_envs, dtype=bool)   # touched by a forbidden body: it can no longer be hit
        self.strike_at = np.zeros(num_envs, dtype=np.int64)   # absolute reference frame of each target's strike
        # How near each open target came to being hit (why a miss was one, for
        # `bob eval`): the closest limb point (m from the centre) and the fastest a
        # point inside the sphere moved toward the centre (-inf: none got inside).
        # `previous` keeps the same for the target a world had before its latest draw.
        self.closest = np.full(num_envs, np.inf)
        self.fastest_inside = np.full(num_envs, -np.inf)
        self.drawn = np.zeros(num_envs)       # each target's drawn distance (m), what the curriculum moves
        self.drawn_level = np.zeros(num_envs)  # the curriculum level each target was drawn at
        self.previous = {"closest": self.closest.copy(), "fastest_inside": self.fastest_inside.copy(),
                         "failed": self.failed.copy(), "drawn": self.drawn.copy(),
                         "drawn_level": self.drawn_level.copy()}
        self.obs_size = 4
        # Curriculum: the level new targets are drawn at, and the targets resolved
        # (hits, all) since the level last moved.
        self.level = 0.0 if cfg.curriculum else 1.0
        self.judged = [0, 0]

    def distribution(self) -> tuple[tuple[float, float], float]:
        """(distance range, half-angle) that targets are drawn from at the current level."""
        c, cur = self.cfg, self.cfg.curriculum
        if cur is None or self.level >= 1.0:
            return tuple(c.distance), c.angle
        t = self.level
        lo, hi = ((1 - t) * a + t * b for a, b in zip(cur.distance, c.distance))
        return (lo, hi), (1 - t) * cur.angle + t * c.angle

    def score(self, hit: np.ndarray, missed: np.ndarray, open_: np.ndarray) -> bool:
        """Count the targets a step resolved (per world: `hit` its current one, `missed`
        its previous one, replaced unhit, `open_` its current one, its episode ended)
        that were drawn at the current level; True when this moved the level. Targets
        drawn before a promotion do not judge the level after it."""
        cur = self.cfg.curriculum
        if cur is None or self.level >= 1.0:
            return False
        now = np.isclose(self.drawn_level, self.level)
        was = np.isclose(self.previous["drawn_level"], self.level)
        hits = int((hit & now).sum())
        self.judged[0] += hits
        self.judged[1] += hits + int((missed & was).sum() + (open_ & now).sum())
        if self.judged[1] < cur.window:
            return False
        rate = self.judged[0] / self.judged[1]
        self.judged = [0, 0]
        if rate < cur.promote_at:
            return False
        self.level = min(1.0, round(self.level + cur.step, 6))
        return True

    def weight(self, samples: float) -> float:
        c = self.cfg
        return c.weight * min(1.0, samples / c.weight_ramp_samples) if c.weight_ramp_samples > 0 else c.weight

    def reset(self, idx: np.ndarray, frames: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray) -> None:
        """New targets for worlds `idx` that (re)start on reference `frames` (Bob's root
        there: `root_pos`, `root_quat`, one row per world of idx): at the next strike of
        the reference from there."""
        self._draw(idx, next_strike(self.ref, frames, self.strike_frame), frames, root_pos, root_quat)

    def advance(self, frames: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
        """After a step to absolute reference `frames`, Bob's root at `root_pos`,
        `root_quat` (all worlds): replace the targets whose strike is
        `respawn_after_s` past (looping clips only). Returns the worlds whose target
        was replaced without having been hit (a miss)."""
        if not self.ref.loop:
            return np.zeros(self.n, dtype=bool)
        expired = frames > self.strike_at + self.respawn_frames
        missed = expired & ~self.hit
        idx = np.flatnonzero(expired)
        if idx.size:
            self._draw(idx, self.strike_at[idx] + self.ref.num_frames, frames[idx], root_pos[idx], root_quat[idx])
        return missed

    def pending_missed(self, frames: np.ndarray) -> np.ndarray:
        """Targets not hit whose strike moment has come (what an evaluation that stops
        now counts as missed)."""
        return ~self.hit & ((frames >= self.strike_at) | self.failed)

    def latest_start(self) -> int:
        """The last reference frame an evaluation episode of a one-shot clip may start
        on and still meet its target (0.5 s before the strike)."""
        return max(self.strike_frame - int(round(0.5 / self.ref.dt)), 0)

    def _draw(self, idx: np.ndarray, strike: np.ndarray, now: np.ndarray, root_pos: np.ndarray,
              root_quat: np.ndarray) -> None:
        """Targets for the reference's strike at absolute frame `strike`, drawn relative
        to Bob (place_targets) from the current level's distribution."""
        c = self.cfg
        distance, angle = self.distribution()
        turn_by = self.rng.uniform(-angle, angle, size=idx.size)
        dist = self.rng.uniform(*distance, size=idx.size)
        height = self.rng.uniform(*c.height, size=idx.size)
        self.target[idx] = place_targets(self.ref, strike, now, root_pos, root_quat, c.bearing, dist, turn_by, height)
        for name, now_ in (("closest", self.closest), ("fastest_inside", self.fastest_inside),
                           ("failed", self.failed), ("drawn", self.drawn), ("drawn_level", self.drawn_level)):
            self.previous[name][idx] = now_[idx]
        self.closest[idx], self.fastest_inside[idx] = np.inf, -np.inf
        self.drawn[idx], self.drawn_level[idx] = dist, self.level
        self.hit[idx] = False
        self.failed[idx] = False
        self.strike_at[idx] = strike

    def update(self, body_pos: np.ndarray, body_quat: np.ndarray, body_linvel: np.ndarray,
               body_angvel: np.ndarray, frames: np.ndarray):
        """(task reward, newly hit) for every world after a control step to absolute
        reference `frames`. The body arrays are (N, S, B, ...), after each of the
        control step's S physics steps: hits are judged at every physics step, since a
        kicking foot crosses a 20 cm target in one control step. A hit is any limb
        point inside the sphere moving toward its centre at `min_speed` or more, the
        point's own velocity (body velocity plus rotation), its surface (the geom's
        half-thickness around the sampled centre line) counting; a forbidden body touching
        the target first fails it: both as the simulator's goal monitor judges them.
        A target unhit `miss_after_s` after its moment (missed, or a one-shot clip
        started after its strike) pays nothing until it is replaced: with a target per
        kick, the time between a strike and the next target is all that tells a hit
        (1) from a near miss (the shaping, about 0.9), so a miss must cost there."""
        c = self.cfg
        gone = frames > self.strike_at + self.respawn_frames
        late = frames > self.strike_at + self.miss_frames
        # All physics steps at once; then which came first per world, a touch or a hit.
        hit_first, touch_first, d, speed = self.rule.judge(body_pos, body_quat, body_linvel, body_angvel,
                                                           self.target, ~gone)
        open_ = ~self.hit & ~self.failed
        nearest = d.min(axis=(1, 2))                         # over the physics steps: a sweep past counts
        live = open_ & ~gone
        self.closest = np.where(live, np.minimum(self.closest, nearest), self.closest)
        inside = np.where(d <= c.radius, speed, -np.inf).max(axis=(1, 2))
        self.fastest_inside = np.where(live, np.maximum(self.fastest_inside, inside), self.fastest_inside)
        new_hit = open_ & hit_first                          # a touch in the same physics step fails it
        self.failed |= ~self.hit & touch_first
        self.hit |= new_hit
        reward = np.where(self.hit, 1.0, np.exp(-c.reward_scale * np.maximum(nearest - c.radius, 0.0) ** 2))
        reward = np.where((late | self.failed) & ~self.hit, 0.0, reward)
        return reward, new_hit

    def miss_kinds(self, worlds: np.ndarray, previous: bool = False) -> list[tuple[str, float, float]]:
        """Why the (unhit) current target of each world in `worlds` is a miss, or its
        previous one's (a looping clip's target replaced unhit): ("touched", a
        forbidden body got there first), ("slow", a limb point got inside but never at
        `min_speed` toward the centre), or ("wide", no limb point got inside); each
        with how far the closest point stayed outside the sphere (m, 0 if inside) and
        the fastest speed inside (m/s, nan if none got inside)."""
        src = self.previous if previous else {"closest": self.closest, "fastest_inside": self.fastest_inside,
                                              "failed": self.failed}
        out = []
        for w in np.asarray(worlds, dtype=int):
            closest, fastest = float(src["closest"][w]), float(src["fastest_inside"][w])
            kind = "touched" if src["failed"][w] else ("slow" if np.isfinite(fastest) else "wide")
            out.append((kind, max(closest - self.cfg.radius, 0.0), fastest if np.isfinite(fastest) else float("nan")))
        return out

    def _distances(self, body_pos, body_quat, point_body, point_local, target=None):
        """point_distances to the worlds' targets (or to `target`)."""
        return point_distances(body_pos, body_quat, point_body, point_local,
                               self.target if target is None else target)

    def observe(self, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
        return target_observation(self.target, self.hit, root_pos, root_quat)
