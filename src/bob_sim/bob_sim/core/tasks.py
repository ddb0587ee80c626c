"""Task goals the simulator watches: strike, reach, navigate. ROS-free.

A goal is checked after every control step and yields events. The strike rule
is the original work's: a listed limb body reaches the target sphere moving at
least `min_speed` toward its centre; a forbidden body (pelvis, torso, head)
touching it fails the goal. A navigate goal's rules (its frames, reach, success
radius and time limit) are bob_sim.core.navigation's: `place_navigate` puts it in the
world when it takes effect, the monitor reports SUCCESS (at once where the pelvis
is already within its radius), TIMEOUT and, where Bob falls while it is open, a
FALL that ends it (`fell`); a goal that replaces an open one ends that one with a
FAILED event whose detail begins with REPLACED. A strike goal's frames
(STRIKE_FRAMES): `world`; `bob` (x forward and y left of the pelvis heading, from
the pelvis, z above the floor), put in the world by `place_strike` when it takes
effect; `reference`: world coordinates of a point its sender placed on the running
skill's reference (a script's `reference` target), so a policy node can tell a goal
for the running specialist from one anywhere.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum
from typing import Optional

import mujoco
import numpy as np

from ..envs.rotations import heading, rotate_yaw
from .navigation import FRAMES as NAVIGATE_FRAMES, NavigateRules, goal_in_world, ground_distance, reach_problem, reached
from .world import StrikeConfig

STRIKE_FRAMES = ("world", "bob", "reference")


class GoalType(IntEnum):
    NONE = 0
    STRIKE = 1
    REACH = 2
    NAVIGATE = 3


class EventType(IntEnum):
    HIT = 1
    SUCCESS = 2
    FALL = 3
    RESET = 4
    REJECTED = 5
    TIMEOUT = 6
    SKILL_CHANGED = 7
    GOAL_SET = 8
    FAILED = 9
    RESPAWN = 10


@dataclass(frozen=True)
class Event:
    type: EventType
    detail: str = ""
    goal_id: str = ""
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    value: float = 0.0


class GoalError(ValueError):
    """A goal that cannot be taken: the message says why."""


# Beyond this a goal cannot be meant for Bob (the floor is 60 m across from the origin).
MAX_GOAL_DISTANCE = 100.0
MAX_STRIKE_HEIGHT = 2.5


@dataclass(frozen=True)
class Goal:
    type: GoalType
    position: np.ndarray
    radius: float
    limb: str = ""
    min_speed: float = 0.0
    timeout: float = 0.0
    id: str = ""
    # Until it takes effect: a NAVIGATE goal's world or bob (place_navigate), a STRIKE goal's
    # STRIKE_FRAMES (place_strike); world from then on.
    frame: str = "world"

    @staticmethod
    def checked(type: int, position, radius: float, limb: str, min_speed: float, timeout: float,
                goal_id: str, strike: StrikeConfig, frame: str = "world") -> "Goal":
        """Validate a goal from a message; raise GoalError naming the problem."""
        try:
            kind = GoalType(type)
        except ValueError:
            raise GoalError(f"unknown goal type {type}; expected 0-3") from None
        frame = frame or "world"
        frames = {GoalType.NAVIGATE: NAVIGATE_FRAMES, GoalType.STRIKE: STRIKE_FRAMES}.get(kind, ("world",))
        if frame not in frames:
            raise GoalError(f"goal frame {frame!r} is not " + (f"one of {list(frames)}" if len(frames) > 1
                                                               else "'world'"))
        pos = np.asarray(position, dtype=float)
        if not np.all(np.isfinite(pos)) or not all(math.isfinite(v) for v in (radius, min_speed, timeout)):
            raise GoalError("goal has a NaN or infinite value")
        if kind == GoalType.NONE:
            return Goal(kind, pos, 0.0, id=goal_id)
        if radius <= 0:
            raise GoalError(f"goal radius must be positive, got {radius}")
        if timeout < 0:
            raise GoalError(f"goal timeout must be >= 0, got {timeout}")
        if np.linalg.norm(pos[:2]) > MAX_GOAL_DISTANCE:
            raise GoalError(f"goal {pos.round(2).tolist()} is unreachable: more than {MAX_GOAL_DISTANCE} m away")
        if kind in (GoalType.STRIKE, GoalType.REACH):
            if limb not in strike.limbs:
                raise GoalError(f"unknown limb {limb!r}; expected one of {sorted(strike.limbs)}")
            if not 0.0 <= pos[2] <= MAX_STRIKE_HEIGHT:
                raise GoalError(f"goal height {pos[2]:.2f} m is unreachable (0 to {MAX_STRIKE_HEIGHT} m)")
        speed = (min_speed or strike.default_min_speed) if kind == GoalType.STRIKE else 0.0
        return Goal(kind, pos, float(radius), limb, speed, float(timeout), goal_id, frame)


REPLACED = "replaced"       # the detail of the FAILED event that ends a goal another replaced


def place_navigate(goal: Goal, root_pos, root_quat, rules: NavigateRules, floor_half_size: float) -> Goal:
    """A NAVIGATE goal as it takes effect: in the world on the ground (from its frame,
    `world` or `bob`: Bob's pelvis now), with its time limit (its own timeout, or the
    rules' for its distance); a GoalError says why it cannot be taken (off the floor,
    beyond the rules' reach)."""
    position = goal_in_world(goal.frame, goal.position, root_pos, root_quat)
    why = reach_problem(position, root_pos, floor_half_size, rules.max_distance)
    if why:
        raise GoalError(why)
    timeout = goal.timeout or rules.time_limit(float(ground_distance(position, root_pos)))
    return replace(goal, position=position, timeout=timeout, frame="world")


def place_strike(goal: Goal, root_pos, root_quat) -> Goal:
    """A STRIKE goal as it takes effect, in the world: a `bob` one from Bob's pelvis now
    (x forward, y left of its heading; z stays the height above the floor), a `world` or
    `reference` one where it is."""
    if goal.frame != "bob":
        return replace(goal, frame="world")
    x, y, z = (float(v) for v in goal.position)
    turned = rotate_yaw(np.atleast_1d(heading(np.asarray(root_quat, dtype=float))), np.array([[x, y, 0.0]]))[0]
    return replace(goal, position=np.array([root_pos[0] + turned[0], root_pos[1] + turned[1], z]), frame="world")


class GoalMonitor:
    """Checks the active goal against the simulated state after each control step."""

    def __init__(self, model: mujoco.MjModel, strike: StrikeConfig, target_geom: int):
        self.model = model
        self.strike = strike
        self.target_geom = target_geom
        self.goal: Optional[Goal] = None
        self.started = 0.0
        self._limb_geoms = {limb: self._geoms_of(bodies) for limb, bodies in strike.limbs.items()}
        self._forbidden = self._geoms_of(strike.forbidden)
        self._fromto = np.zeros(6)

    def _geoms_of(self, bodies) -> list[int]:
        ids = {self.model.body(b).id for b in bodies}
        return [g for g in range(self.model.ngeom) if self.model.geom_bodyid[g] in ids]

    def set(self, goal: Optional[Goal], now: float) -> None:
        self.goal = goal if goal is not None and goal.type != GoalType.NONE else None
        self.started = now

    def _distance(self, data: mujoco.MjData, geom: int) -> tuple[float, np.ndarray]:
        """Surface distance from a geom to the target sphere, and the geom's nearest point."""
        d = mujoco.mj_geomDistance(self.model, data, geom, self.target_geom, 1.0, self._fromto)
        return d, self._fromto[:3].copy()

    def _point_velocity(self, data: mujoco.MjData, geom: int, point: np.ndarray) -> np.ndarray:
        body = self.model.geom_bodyid[geom]
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_XBODY, body, vel, 0)
        return vel[3:] + np.cross(vel[:3], point - data.xpos[body])

    def update(self, data: mujoco.MjData, now: float) -> list[Event]:
        goal = self.goal
        if goal is None:
            return []
        events: list[Event] = []
        if goal.type in (GoalType.STRIKE, GoalType.REACH):
            for g in self._forbidden if goal.type == GoalType.STRIKE else []:
                d, p = self._distance(data, g)
                if d <= 0.0:
                    self.goal = None
                    return [Event(EventType.FAILED, f"{self.model.body(self.model.geom_bodyid[g]).name} "
                                  "touched the target", goal.id, tuple(p))]
            for g in self._limb_geoms[goal.limb]:
                d, p = self._distance(data, g)
                if d > 0.0:
                    continue
                if goal.type == GoalType.REACH:
                    self.goal = None
                    return [Event(EventType.SUCCESS, f"{goal.limb} reached the target", goal.id, tuple(p))]
                toward = goal.position - p
                n = np.linalg.norm(toward)
                v = self._point_velocity(data, g, p)
                speed = float(v @ (toward / n)) if n > 1e-6 else float(np.linalg.norm(v))
                if speed >= goal.min_speed:
                    self.goal = None
                    return [Event(EventType.HIT, f"{goal.limb} hit at {speed:.2f} m/s", goal.id, tuple(p), speed)]
        elif goal.type == GoalType.NAVIGATE:
            root = data.xpos[self.model.body("pelvis").id]
            d = float(ground_distance(root, goal.position))
            if reached(d, goal.radius):
                self.goal = None
                return [Event(EventType.SUCCESS, f"reached the goal ({d:.2f} m from it) after "
                              f"{now - self.started:.2f} s", goal.id, tuple(root), now - self.started)]
        if goal.timeout > 0 and now - self.started >= goal.timeout:
            self.goal = None
            events.append(Event(EventType.TIMEOUT, f"no success within {goal.timeout:g} s", goal.id))
        return events

    def navigate_started(self, data: mujoco.MjData, now: float) -> list[Event]:
        """A navigate goal just set: SUCCESS at once where Bob's pelvis is already within
        its radius (a goal under his feet is reached, not an error)."""
        if self.goal is None or self.goal.type != GoalType.NAVIGATE:
            return []
        return self.update(data, now)

    def fell(self, event: Event) -> Event:
        """Bob fell: the fall ends an open navigate goal (the event then names it)."""
        goal = self.goal
        if goal is None or goal.type != GoalType.NAVIGATE:
            return event
        self.goal = None
        return replace(event, goal_id=goal.id, detail=f"{event.detail}: goal {goal.id!r} failed")

    def replaced_by(self, new: Goal, now: float) -> list[Event]:
        """The FAILED event that ends the open navigate goal a new goal replaces ([] if none)."""
        goal = self.goal
        if goal is None or goal.type != GoalType.NAVIGATE:
            return []
        what = f"goal {new.id!r}" if new.type != GoalType.NONE else f"no goal ({new.id!r} cleared it)"
        return [Event(EventType.FAILED, f"{REPLACED} by {what} after {now - self.started:.2f} s", goal.id,
                      tuple(goal.position))]
