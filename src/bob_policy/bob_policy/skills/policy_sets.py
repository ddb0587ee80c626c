"""Policy sets: which skills the strike app has and what drives each. ROS-free.

A *policy set* (config/policy_sets/*.yaml) names Bob's skills in index order;
each lists what may drive it, best first: a shipped policy (or checkpoint
folder), or `clip_tracking:<clip>` as the stand-in while the policy is not
trained. It also says which skills take strike goals and with which limb, the
skill an episode starts with, and how switches happen (bob_policy.skills.manager);
optionally how strike goals out of the specialists' reach are pursued: walked over
to with its walking skills (`approach:`, bob_policy.skills.approach) or handed to a
prior policy that walks over and strikes (`prior:`, bob_policy.skills.strike_prior).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import yaml

from bob_description.paths import share_path

CLIP_TRACKING = "clip_tracking:"
POLICY = "policy:"


class PolicySetError(ValueError):
    """A policy set that cannot be used: the message says why."""


# -- the policy set (data) ---------------------------------------------------------
@dataclass(frozen=True)
class SkillSpec:
    name: str
    use: tuple[str, ...]          # candidates, best first: "<policy>", "policy:<policy>", "clip_tracking:<clip>"
    strike: str = ""              # limb of the strike goals it takes ("" none)
    frames: Optional[tuple[int, int]] = None   # reference frames a switch may start on (default: see match_window)
    leave_frames: Optional[tuple[int, int]] = None  # [first, end): the frames (of a cycle) it may be left on
    # m/s: ... and only while Bob's root velocity is this close to his reference's (each in
    # its own heading frame), for at most switch.max_hold s: a skill off its reference
    # hands the next one a state it was not trained to take over (default: any).
    leave_speed_error: Optional[float] = None
    # m: once Bob's pelvis is this far (horizontally) from where the running reference's
    # is, the reference is placed on him again at a planted foot, its phase kept. For a
    # skill with no goal of its own (the walk), where its reference lies is only where
    # the last switch put it; a walk that lags it after a handover would otherwise
    # chase it (default: never).
    resync_drift: Optional[float] = None


@dataclass(frozen=True)
class SwitchConfig:
    planted_foot: bool = True     # wait for a planted foot (see the module's doc) ...
    max_wait: float = 1.0         # ... at most this many simulated seconds
    foot_tolerance: float = 0.05  # m: Bob's foot this close in height to the reference's planted foot is down
    velocity_weight: float = 0.1  # s: weight of the root velocity (m/s) against body positions (m) in the match
    max_hold: float = 5.0         # s: a skill's leave_speed_error holds a wanted switch at most this long
    # Between two skills neither of which is the initial one, go through the initial one
    # (the policies learned their handovers from it, not from each other) ...
    via_initial: bool = False
    min_run: float = 0.0          # ... and let a skill run this many s before it is left


@dataclass(frozen=True)
class ApproachConfig:
    """Strike goals out of reach: Bob walks over with the set's walking skills first
    (bob_policy.skills.approach). The skills are names in the set."""
    walk: str
    left: str
    right: str
    band_deg: float = 20.0        # the way to go this far off Bob's heading (degrees): turn toward it ...
    near: float = 2.5             # m: ... but with the target this close to his pelvis, walk on ...
    body_ahead: float = 0.8       # m: ... turning away only from a target this far ahead of his pelvis ...
    body_clearance: float = 0.45  # m: ... and this close to his path (his torso would touch it first) ...
    near_band_deg: float = 60.0   # ... or toward a way this far off his heading
    reach: float = 0.3            # m: strike once the strike skill's predicted strike point is this close (horizontally)
    lead: float = 0.0             # s: Bob walks on this long, at his speed, while the switch waits for a planted foot


@dataclass(frozen=True)
class PriorConfig:
    """Strike goals anywhere for a prior policy that walks Bob over and strikes
    (bob_policy.skills.strike_prior): a goal for its limb in one of `frames` goes to it.
    It is a skill of the set that /skill_select does not name (no index, no one-hot)."""
    policy: str = ""              # a shipped policy's name or a checkpoint folder; "": the shipped default
    name: str = "strike_prior"    # the skill's name (SKILL_CHANGED, /bob/reference, reports)
    frames: tuple = ("world", "bob")      # the goal frames it takes; `reference` goals stay the specialists'
    max_distance: Optional[float] = None  # m from Bob's pelvis; farther goals are refused (None: its training's)


PRIOR_FRAMES = ("world", "bob", "reference")    # the strike goal frames (bob_sim.core.tasks.STRIKE_FRAMES)


@dataclass(frozen=True)
class PolicySet:
    name: str
    initial: str
    skills: tuple[SkillSpec, ...]
    return_after_strike: bool = True
    switch: SwitchConfig = SwitchConfig()
    source: str = ""
    # Simulated s Bob lies fallen before he is put back on his feet (0: he stays down).
    recover_after_fall: float = 0.0
    approach: Optional[ApproachConfig] = None   # none: strike goals go to their skill at once
    prior: Optional[PriorConfig] = None         # none: strike goals go to the specialists

    @property
    def names(self) -> list[str]:
        """The skills /skill_select names, in index order (the prior is not one of them)."""
        return [s.name for s in self.skills]

    def skill(self, name: str) -> SkillSpec:
        if self.prior is not None and name == self.prior.name:
            # No reference: nothing to leave on, match or place again.
            return SkillSpec(name, (self.prior.policy,))
        return self.skills[self.names.index(name)]

    @classmethod
    def from_dict(cls, d: dict, source: str = "") -> "PolicySet":
        where = source or "policy set"
        if not isinstance(d, dict):
            raise PolicySetError(f"{where}: expected a mapping")
        unknown = set(d) - {"name", "initial", "skills", "return_after_strike", "switch", "recover_after_fall",
                            "approach", "prior"}
        if unknown:
            raise PolicySetError(f"{where}: unknown keys {sorted(unknown)}")
        skills = []
        for i, s in enumerate(d.get("skills") or []):
            if not isinstance(s, dict) or not s.get("name") or not s.get("use"):
                raise PolicySetError(f"{where}: skill {i} needs a name and a `use` list")
            extra = set(s) - {"name", "use", "strike", "frames", "leave_frames", "leave_speed_error", "resync_drift"}
            if extra:
                raise PolicySetError(f"{where}: skill {s['name']!r}: unknown keys {sorted(extra)}")
            use = (s["use"],) if isinstance(s["use"], str) else tuple(str(u) for u in s["use"])
            frames = tuple(int(f) for f in s["frames"]) if s.get("frames") is not None else None
            if frames is not None and (len(frames) != 2 or not 0 <= frames[0] < frames[1]):
                raise PolicySetError(f"{where}: skill {s['name']!r}: frames must be [first, end) with first < end")
            leave = tuple(int(f) for f in s["leave_frames"]) if s.get("leave_frames") is not None else None
            if leave is not None and (len(leave) != 2 or not 0 <= leave[0] < leave[1]):
                raise PolicySetError(f"{where}: skill {s['name']!r}: leave_frames must be [first, end) "
                                     "with first < end")
            speed = _positive(s, "leave_speed_error", "a speed in m/s", where)
            drift = _positive(s, "resync_drift", "a distance in m", where)
            skills.append(SkillSpec(str(s["name"]), use, str(s.get("strike") or ""), frames, leave, speed, drift))
        if not skills:
            raise PolicySetError(f"{where}: no skills")
        names = [s.name for s in skills]
        if len(set(names)) != len(names):
            raise PolicySetError(f"{where}: skill names repeat: {names}")
        initial = str(d.get("initial") or names[0])
        if initial not in names:
            raise PolicySetError(f"{where}: initial skill {initial!r} is not one of {names}")
        sw = d.get("switch") or {}
        extra = set(sw) - set(SwitchConfig.__dataclass_fields__)
        if extra:
            raise PolicySetError(f"{where}: switch: unknown keys {sorted(extra)}")
        switch = SwitchConfig(**{k: _switch_value(k, v, where) for k, v in sw.items()})
        recover = _number(d.get("recover_after_fall") or 0.0)
        if not (math.isfinite(recover) and recover >= 0):
            raise PolicySetError(f"{where}: recover_after_fall must be a number of seconds >= 0 (0: never), "
                                 f"got {d.get('recover_after_fall')!r}")
        approach = _approach(d.get("approach"), skills, where)
        prior = _prior(d.get("prior"), names, where)
        if prior is not None and approach is not None:
            raise PolicySetError(f"{where}: strike goals anywhere go to the prior or are walked over to (approach), "
                                 "not both: give `prior` or `approach`")
        return cls(str(d.get("name") or Path(source).stem), initial, tuple(skills),
                   bool(d.get("return_after_strike", True)), switch, source, recover, approach, prior)


def _prior(d, names: list, where: str) -> Optional[PriorConfig]:
    """The `prior:` section: its skill name must not be a selectable skill's."""
    if d is None:
        return None
    if not isinstance(d, dict):
        raise PolicySetError(f"{where}: prior: expected a mapping")
    unknown = set(d) - set(PriorConfig.__dataclass_fields__)
    if unknown:
        raise PolicySetError(f"{where}: prior: unknown keys {sorted(unknown)}")
    name = str(d.get("name") or PriorConfig.name)
    if name in names:
        raise PolicySetError(f"{where}: prior: name {name!r} is a skill of the set already")
    frames = d.get("frames", PriorConfig.frames)
    frames = (frames,) if isinstance(frames, str) else tuple(str(f) for f in frames or ())
    if not frames or set(frames) - set(PRIOR_FRAMES):
        raise PolicySetError(f"{where}: prior: frames must name some of {list(PRIOR_FRAMES)}, got {list(frames)}")
    distance = None
    if d.get("max_distance") is not None:
        distance = _number(d["max_distance"])
        if not (math.isfinite(distance) and distance > 0):
            raise PolicySetError(f"{where}: prior: max_distance must be a distance in m > 0, got "
                                 f"{d['max_distance']!r}")
    return PriorConfig(str(d.get("policy") or ""), name, frames, distance)


def _approach(d, skills: list, where: str) -> Optional[ApproachConfig]:
    """The `approach:` section: its walking skills must be skills of the set that strike nothing."""
    if d is None:
        return None
    if not isinstance(d, dict):
        raise PolicySetError(f"{where}: approach: expected a mapping")
    fields = ApproachConfig.__dataclass_fields__
    unknown = set(d) - set(fields)
    missing = [k for k in ("walk", "left", "right") if not d.get(k)]
    if unknown or missing:
        raise PolicySetError(f"{where}: approach: " + (f"unknown keys {sorted(unknown)}" if unknown else
                                                       f"needs the skills {missing} (walk, left, right)"))
    by_name = {s.name: s for s in skills}
    for key in ("walk", "left", "right"):
        spec = by_name.get(str(d[key]))
        if spec is None or spec.strike:
            raise PolicySetError(f"{where}: approach: {key} {d[key]!r} is not " +
                                 ("a skill of the set" if spec is None else "a walking skill (it strikes)"))
    numbers = {}
    for key in ("band_deg", "near", "body_ahead", "body_clearance", "near_band_deg", "reach", "lead"):
        if key in d:
            value = _number(d[key])
            angle = key.endswith("_deg")
            if not (math.isfinite(value) and value >= 0 and (not angle or value < 180)):
                raise PolicySetError(f"{where}: approach: {key} must be a number >= 0"
                                     + (" and < 180" if angle else "") + f", got {d[key]!r}")
            numbers[key] = value
    return ApproachConfig(str(d["walk"]), str(d["left"]), str(d["right"]), **numbers)


def _number(value) -> float:
    """`value` as a float; NaN where it is not a number, so the caller's range check
    refuses it with the caller's message."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _switch_value(key: str, value, where: str):
    """A `switch:` setting as its field's type (a flag must be a YAML boolean)."""
    kind = type(getattr(SwitchConfig, key))
    if kind is bool:
        if not isinstance(value, bool):
            raise PolicySetError(f"{where}: switch: {key} must be true or false, got {value!r}")
        return value
    number = _number(value)
    if not (math.isfinite(number) and number >= 0):
        raise PolicySetError(f"{where}: switch: {key} must be a number >= 0, got {value!r}")
    return number


def _positive(skill: dict, key: str, what: str, where: str) -> Optional[float]:
    """A skill's optional positive number, or a PolicySetError that says which."""
    if skill.get(key) is None:
        return None
    value = _number(skill[key])
    if not (math.isfinite(value) and value > 0):
        raise PolicySetError(f"{where}: skill {skill['name']!r}: {key} must be {what} > 0, got {skill[key]!r}")
    return value


def policy_sets_dir() -> Path:
    return share_path("bob_policy", "config", "policy_sets", source_root=Path(__file__).resolve().parent.parent.parent)


def load_policy_set(name_or_path: str) -> PolicySet:
    """A policy set by name (config/policy_sets/<name>.yaml) or YAML path."""
    path, data = _policy_set_data(name_or_path, ())
    return PolicySet.from_dict(data, str(path))


def _policy_set_data(name_or_path: str, seen: tuple[str, ...]) -> tuple[Path, dict]:
    """A policy set file's mapping, with `extends: OTHER` resolved (a shipped set's
    name, or a path relative to this file): OTHER's settings, this file's on top, a
    key at a time (a `switch:` mapping replaces OTHER's whole); a skill named in both
    takes this file's keys over OTHER's, a new one is added after OTHER's. So a
    variant states only what differs."""
    path = Path(name_or_path)
    if not path.is_file():
        path = policy_sets_dir() / f"{name_or_path}.yaml"
    if not path.is_file():
        shipped = sorted(p.stem for p in policy_sets_dir().glob("*.yaml"))
        raise PolicySetError(f"no policy set {name_or_path!r}: not a file, and not one of {shipped}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise PolicySetError(f"{path}: not YAML ({exc})") from None
    if not isinstance(data, dict) or "extends" not in data:
        return path, data
    data = dict(data)
    base_name = str(data.pop("extends"))
    if (path.parent / base_name).is_file():
        base_name = str(path.parent / base_name)
    if base_name in seen:
        raise PolicySetError(f"{path}: extends {base_name!r}, which extends it again")
    _, base = _policy_set_data(base_name, seen + (base_name,))
    if not isinstance(base, dict):
        raise PolicySetError(f"{path}: extends {base_name!r}, which is not a mapping")
    skills = [dict(s) for s in base.get("skills") or []]
    for s in data.pop("skills", None) or []:
        same = [b for b in skills if isinstance(s, dict) and b.get("name") == s.get("name")]
        if same:
            same[0].update(s)
        else:
            skills.append(s)
    return path, {**base, **data, "skills": skills}


# -- which candidate drives a skill --------------------------------------------------
@dataclass(frozen=True)
class Resolved:
    """What drives a skill: a policy checkpoint folder or a clip to track."""
    skill: str
    kind: str                      # "policy" or "clip_tracking"
    source: str                    # policy folder, or clip name
    clip: str                      # the reference clip
    stand_in: bool                 # clip tracking (no policy of its own), or a better candidate was missing
    notes: tuple[str, ...] = ()    # why earlier candidates were passed over

    @property
    def controller(self) -> str:
        return f"clip_tracking:{self.source}" if self.kind == "clip_tracking" else f"policy:{Path(self.source).name}"


def candidate(text: str) -> tuple[str, str]:
    if text.startswith(CLIP_TRACKING):
        return "clip_tracking", text[len(CLIP_TRACKING):]
    return "policy", text[len(POLICY):] if text.startswith(POLICY) else text


def resolve_skill(spec: SkillSpec, load=None) -> Resolved:
    """The first candidate of a skill that is there (policy metadata readable, clip
    found); `load(kind, source)` may try harder (build the controller) and raise.
    Raises PolicySetError when none is."""
    from bob_retarget.clip import ClipError
    from bob_retarget.library import resolve_clip

    from ..checkpoints.checkpoint import CheckpointError, read_meta
    from ..checkpoints.library import resolve_policy

    notes = []
    for i, text in enumerate(spec.use):
        kind, source = candidate(text)
        try:
            if kind == "policy":
                folder = resolve_policy(source)
                clip = read_meta(folder)["config"]["env"]["clip"]
                source = str(folder)
            else:
                resolve_clip(source)
                clip = source
            if load is not None:
                load(kind, source)
        except (CheckpointError, ClipError, KeyError, ValueError, OSError) as exc:
            notes.append(f"skill {spec.name!r}: {text} is not available ({exc})")
            continue
        # A clip-tracking controller stands in for a policy even where the set lists it
        # alone: reports must not credit the skill with what its carried root did.
        return Resolved(spec.name, kind, source, clip, stand_in=i > 0 or kind == "clip_tracking",
                        notes=tuple(notes))
    raise PolicySetError("; ".join(notes) or f"skill {spec.name!r}: nothing to use")
