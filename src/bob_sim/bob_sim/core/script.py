"""Scripted runs: skill selections, strike targets and navigate goals at given simulated times. ROS-free.

A script is YAML (format below; config/scripts/*.yaml ship with bob_sim), run by
the script node (`script_node`) beside an app: each action is sent once, with
the first state at or after its time.

    actions:
      - {at: 1.0, select: spinkick}              # by name; or {index: 1}, {one_hot: [0, 1, 0]}
      - at: 2.5
        strike:
          id: kick1
          limb: right_foot
          frame: reference    # where the running skill's reference moves `limb` fastest next
          lead: 0.3           #   (plus `position` as an offset, world axes), in effect `lead` s before
          skill: spinkick     # optional: wait (after `at`) until this skill's reference runs
          radius: 0.2
          timeout: 3.0        # s; 0: none
      - {at: 6.0, strike: {id: k2, limb: right_foot, frame: bob, position: [0.6, 0.0, 1.35]}}
      - {at: 9.0, clear: true}                   # no goal
      - {at: 10.0, navigate: {id: g1, frame: bob, position: [8.0, -3.0], radius: 0.5, timeout: 20}}

Target frames: `world` (x, y, z in the world), `bob` (x forward and y left of
Bob's pelvis heading, z above the floor), `reference` (above), moved by how far
Bob's pelvis is off the reference's when it is sent (bob_sim.core.strike_points.drift:
a trained policy's path drifts from its clip's, and training drew its targets
around Bob). The last is what a clip-tracking stand-in can hit (its limb follows
its reference's path, and it does not drift); a trained strike policy bends its
motion to any target of its training distribution.
A `reference` target takes effect shortly before the strike (`lead`): there a
cycle ahead, it would stand where Bob's pelvis or torso passes first, which fails
the goal (the strike rule's forbidden bodies). It is sent at once, stamped with
that time (TaskGoal.header.stamp), and the simulator sets it then: in lock-step
the run is the same however late the message arrives. It goes out in world
coordinates with `header.frame_id` `reference`, so a policy node with a prior policy
(policy set strike_anywhere) leaves it to the running specialist; `world` and `bob`
targets go out in world coordinates, frame `world`.

A `navigate` goal (the navigate app) is a point on the ground: `position` [x, y]
in its `frame`, `world` or `bob` (x forward, y left of Bob's pelvis heading, from
the pelvis); `radius` (m, > 0; default 0.5) and `timeout` (s, >= 0; 0: the
simulator's rule, distance / 0.7 m/s + 5 s). It goes out in its own frame and the
simulator places it when it takes effect, on the next step (bob_sim.core.navigation).
Every key is checked when the script loads: an unknown one, a frame other than
those two, a position that is not two finite numbers, a radius <= 0, a negative
timeout or an id used twice is refused with the reason.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np
import yaml

from bob_description.paths import share_path

from ..envs.rotations import heading, quat_rotate, yaw_quat
from .navigation import FRAMES as NAVIGATE_FRAMES, SUCCESS_RADIUS

FRAMES = ("world", "bob", "reference")
ACTIONS = ("select", "strike", "clear", "navigate")


class ScriptError(ValueError):
    """A script that cannot be run, or a target that cannot be placed: the message says why."""


@dataclass(frozen=True)
class StrikeSpec:
    id: str
    limb: str
    frame: str = "world"
    position: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.2
    min_speed: float = 0.0          # 0: the world's default (1.5 m/s)
    timeout: float = 0.0
    lead: float = 0.3
    skill: str = ""                 # send only once this skill runs (its reference is out)


@dataclass(frozen=True)
class NavigateSpec:
    id: str
    position: tuple = (0.0, 0.0)    # x, y in `frame`, on the ground
    frame: str = "world"            # world | bob
    radius: float = SUCCESS_RADIUS
    timeout: float = 0.0            # 0: the simulator's rule (distance / 0.7 m/s + 5 s)


@dataclass(frozen=True)
class Action:
    at: float
    select: Optional[dict] = None   # {"name": ...} | {"index": ...} | {"one_hot": [...]}
    strike: Optional[StrikeSpec] = None
    clear: bool = False
    navigate: Optional[NavigateSpec] = None

    @property
    def kind(self) -> str:
        return ("select" if self.select is not None else "strike" if self.strike is not None
                else "navigate" if self.navigate is not None else "clear")

    def describe(self) -> str:
        if self.select is not None:
            return f"select {self.select}"
        if self.strike is not None:
            return f"strike {self.strike.id} ({self.strike.limb}, {self.strike.frame} frame)"
        if self.navigate is not None:
            n = self.navigate
            return f"navigate {n.id} to {list(n.position)} ({n.frame} frame)"
        return "clear the goal"


@dataclass
class Script:
    actions: list = field(default_factory=list)
    source: str = ""
    sent: list = field(default_factory=list)

    @classmethod
    def from_dict(cls, d: dict, source: str = "script") -> "Script":
        if not isinstance(d, dict) or not isinstance(d.get("actions"), list):
            raise ScriptError(f"{source}: expected a mapping with an `actions` list")
        actions = [_action(a, f"{source}: action {i}") for i, a in enumerate(d["actions"])]
        ids = [a.navigate.id for a in actions if a.navigate is not None]
        twice = sorted({i for i in ids if ids.count(i) > 1})
        if twice:
            raise ScriptError(f"{source}: navigate goal ids {twice} are used more than once (events name "
                              "goals by id)")
        actions.sort(key=lambda a: a.at)
        return cls(actions, source, [False] * len(actions))

    @classmethod
    def load(cls, name_or_path: str) -> "Script":
        path = script_path(name_or_path)
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ScriptError(f"{path}: not YAML ({exc})") from None
        return cls.from_dict(data, str(path))

    def due(self, t: float, skill: str = "") -> list[tuple[int, Action]]:
        """(number, action) of the unsent actions whose time has come by simulated time t
        (and whose skill, if they name one, is the running `skill`), in time order."""
        return [(i, a) for i, a in enumerate(self.actions)
                if not self.sent[i] and a.at <= t + 1e-9
                and not (a.strike is not None and a.strike.skill and a.strike.skill != skill)]

    def mark_sent(self, number: int) -> None:
        self.sent[number] = True

    @property
    def done(self) -> bool:
        return all(self.sent)


def scripts_dir() -> Path:
    return share_path("bob_sim", "config", "scripts", source_root=Path(__file__).resolve().parent.parent.parent)


def script_path(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = scripts_dir() / f"{name_or_path}.yaml"
    if shipped.is_file():
        return shipped
    raise ScriptError(f"no script {name_or_path!r}: not a file, and not one of "
                      f"{sorted(p.stem for p in scripts_dir().glob('*.yaml'))}")


def _number(v, what: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ScriptError(f"{what} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise ScriptError(f"{what} must be finite, got {v!r}")
    return x


def _action(a, where: str) -> Action:
    if not isinstance(a, dict) or "at" not in a:
        raise ScriptError(f"{where}: needs `at` (simulated seconds)")
    at = _number(a["at"], f"{where}: at")
    kinds = [k for k in ACTIONS if k in a]
    extra = set(a) - {"at", *ACTIONS}
    if len(kinds) != 1 or extra:
        raise ScriptError(f"{where}: give `at` and exactly one of {', '.join(ACTIONS)} (got {sorted(a)})")
    if "select" in a:
        sel = a["select"]
        sel = {"name": sel} if isinstance(sel, str) else sel
        if not isinstance(sel, dict) or len(sel) != 1 or next(iter(sel)) not in ("name", "index", "one_hot"):
            raise ScriptError(f"{where}: select is a skill name or one of {{name|index|one_hot: ...}}")
        return Action(at, select=dict(sel))
    if "clear" in a:
        return Action(at, clear=True)
    if "navigate" in a:
        return Action(at, navigate=_navigate(a["navigate"], at, f"{where}: navigate"))
    s = a["strike"]
    if not isinstance(s, dict) or not s.get("limb"):
        raise ScriptError(f"{where}: strike needs at least a limb")
    extra = set(s) - set(StrikeSpec.__dataclass_fields__)
    if extra:
        raise ScriptError(f"{where}: strike: unknown keys {sorted(extra)}")
    frame = s.get("frame", "world")
    if frame not in FRAMES:
        raise ScriptError(f"{where}: strike frame {frame!r} is not one of {FRAMES}")
    pos = s.get("position", (0.0, 0.0, 0.0))
    if not isinstance(pos, (list, tuple)) or len(pos) != 3:
        raise ScriptError(f"{where}: strike position must be [x, y, z]")
    return Action(at, strike=StrikeSpec(
        id=str(s.get("id", f"strike@{at:g}")), limb=str(s["limb"]), frame=frame,
        position=tuple(_number(v, f"{where}: position") for v in pos),
        radius=_number(s.get("radius", 0.2), f"{where}: radius"),
        min_speed=_number(s.get("min_speed", 0.0), f"{where}: min_speed"),
        timeout=_number(s.get("timeout", 0.0), f"{where}: timeout"),
        lead=_number(s.get("lead", 0.3), f"{where}: lead"), skill=str(s.get("skill") or "")))


def _navigate(n, at: float, where: str) -> NavigateSpec:
    if not isinstance(n, dict):
        raise ScriptError(f"{where}: expected a mapping {{id, frame, position: [x, y], radius, timeout}}, got {n!r}")
    extra = set(n) - set(NavigateSpec.__dataclass_fields__)
    if extra:
        raise ScriptError(f"{where}: unknown keys {sorted(extra)}; known: {sorted(NavigateSpec.__dataclass_fields__)}")
    frame = n.get("frame", "world")
    if frame not in NAVIGATE_FRAMES:
        raise ScriptError(f"{where}: frame {frame!r} is not one of {list(NAVIGATE_FRAMES)}")
    pos = n.get("position")
    if not isinstance(pos, (list, tuple)) or len(pos) != 2:
        raise ScriptError(f"{where}: position must be [x, y] (a point on the ground), got {pos!r}")
    radius = _number(n.get("radius", SUCCESS_RADIUS), f"{where}: radius")
    if radius <= 0:
        raise ScriptError(f"{where}: radius must be > 0, got {radius:g}")
    timeout = _number(n.get("timeout", 0.0), f"{where}: timeout")
    if timeout < 0:
        raise ScriptError(f"{where}: timeout must be >= 0 (0: distance / 0.7 m/s + 5 s), got {timeout:g}")
    goal_id = n.get("id", f"goal@{at:g}")
    if not isinstance(goal_id, (str, int)) or isinstance(goal_id, bool) or not str(goal_id):
        raise ScriptError(f"{where}: id must be a name, got {goal_id!r} (quote it: YAML reads on, off, yes, no "
                          "as true or false)")
    goal_id = str(goal_id)
    return NavigateSpec(goal_id, tuple(_number(v, f"{where}: position") for v in pos), frame, radius, timeout)


# A `reference` target is for a strike at least this far ahead: the goal message has to
# reach the simulator before the step it is stamped for (in real time, a few ms).
MIN_LEAD = 0.2


def target_position(spec: StrikeSpec, now: float, root_pos=None, root_quat=None, strike=None):
    """(world position, simulation time it takes effect) of a scripted target; the time
    is `now` but for a `reference` target (`lead` s before its strike). `strike(limb,
    now, lead)` gives the running reference's next strike (time, position) at least
    `lead` ahead, or None; needed for the `reference` frame."""
    offset = np.asarray(spec.position, dtype=float)
    if spec.frame == "world":
        return offset, now
    if spec.frame == "bob":
        if root_pos is None:
            raise ScriptError(f"target {spec.id}: no state of Bob yet")
        turned = quat_rotate(yaw_quat(heading(np.asarray(root_quat, float))), np.array([offset[0], offset[1], 0.0]))
        return np.array([root_pos[0] + turned[0], root_pos[1] + turned[1], offset[2]]), now
    found = strike(spec.limb, now, MIN_LEAD) if strike is not None else None
    if found is None:
        raise ScriptError(f"target {spec.id}: the running reference has no strike of {spec.limb} ahead")
    when, position = found
    return position + offset, max(now, when - spec.lead)
