"""A run's skill timeline and strike attempts, from its events. ROS-free.

The inputs are what a bag holds: SKILL_CHANGED events (the policy node's, detail
= skill name), the references it sent (/bob/reference: which controller drove
each skill, and whether it was a stand-in), the strike goals (/task_goal) and
the simulator's GOAL_SET, HIT, FAILED, TIMEOUT and FALL events.

A strike attempt is a strike goal the simulator took (GOAL_SET). It ends with
the first HIT, FAILED or TIMEOUT for its id, or when another goal replaces it,
or is still open when the run ends. Hit rate: hits over attempts (open and
replaced ones count as misses). Time to hit: from GOAL_SET to HIT.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from .tasks import EventType


@dataclass(frozen=True)
class EventRecord:
    time: float
    type: int
    source: str = ""
    goal_id: str = ""
    detail: str = ""
    value: float = 0.0
    position: tuple = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ReferenceRecord:
    time: float
    skill: str
    controller: str
    stand_in: bool
    clip: str


@dataclass
class Segment:
    skill: str
    start: float
    end: float
    controller: str = ""
    stand_in: bool = False
    clip: str = ""


@dataclass
class Attempt:
    id: str
    set_at: float
    limb: str = ""
    position: tuple = (0.0, 0.0, 0.0)
    outcome: str = "open"            # hit, failed, timeout, replaced, open
    ended_at: Optional[float] = None
    time_to_hit: Optional[float] = None
    speed: Optional[float] = None    # limb speed toward the target at the hit, m/s
    skill: str = ""                  # running up to its end (for an open one: when it was set)
    stand_in: bool = False
    detail: str = ""


def skill_segments(events: list[EventRecord], references: list[ReferenceRecord], end: float) -> list[Segment]:
    """Which skill ran when: one segment per SKILL_CHANGED, with its controller."""
    changes = sorted((e for e in events if e.type == EventType.SKILL_CHANGED), key=lambda e: e.time)
    refs = sorted(references, key=lambda r: r.time)
    out: list[Segment] = []
    for i, e in enumerate(changes):
        stop = changes[i + 1].time if i + 1 < len(changes) else end
        # The reference sent with the change (same simulated time, same skill).
        ref = next((r for r in refs if r.skill == e.detail and abs(r.time - e.time) < 1e-6), None)
        out.append(Segment(e.detail, e.time, max(stop, e.time), ref.controller if ref else "",
                           ref.stand_in if ref else False, ref.clip if ref else ""))
    return out


def skill_at(segments: list[Segment], t: float) -> Optional[Segment]:
    """The segment running up to time t: a switch stamped t itself (the skill manager's
    answer to a hit at t) comes after what happened at t."""
    for s in reversed(segments):
        if s.start < t - 1e-9:
            return s
    return segments[0] if segments and segments[0].start <= t + 1e-9 else None


def strike_attempts(events: list[EventRecord], segments: list[Segment], goals: Optional[dict] = None) -> list[Attempt]:
    """Every strike goal the simulator took and how it ended. `goals`: goal id -> (limb,
    position) from /task_goal, where known."""
    goals = goals or {}
    ordered = sorted(events, key=lambda e: e.time)
    attempts: list[Attempt] = []
    current: Optional[Attempt] = None

    def close(a: Attempt, outcome: str, t: float, detail: str = "") -> None:
        a.outcome, a.ended_at, a.detail = outcome, t, detail
        seg = skill_at(segments, t)
        a.skill, a.stand_in = (seg.skill, seg.stand_in) if seg else ("", False)

    for e in ordered:
        if e.type == EventType.GOAL_SET:
            if current is not None and current.outcome == "open":
                close(current, "replaced", e.time)
            current = None
            if e.detail == "strike":
                limb, pos = goals.get(e.goal_id, ("", e.position))
                current = Attempt(e.goal_id, e.time, limb, tuple(float(v) for v in pos))
                attempts.append(current)
        elif current is not None and current.outcome == "open" and e.goal_id == current.id:
            if e.type == EventType.HIT:
                close(current, "hit", e.time, e.detail)
                current.time_to_hit, current.speed = e.time - current.set_at, float(e.value)
            elif e.type in (EventType.FAILED, EventType.TIMEOUT):
                close(current, EventType(e.type).name.lower(), e.time, e.detail)
    for a in attempts:
        if a.outcome == "open":
            seg = skill_at(segments, a.set_at)
            a.skill, a.stand_in = (seg.skill, seg.stand_in) if seg else ("", False)
    return attempts


def strike_summary(attempts: list[Attempt]) -> dict:
    hits = [a for a in attempts if a.outcome == "hit"]
    times = np.array([a.time_to_hit for a in hits], dtype=float)
    outcomes = {k: sum(a.outcome == k for a in attempts) for k in ("hit", "failed", "timeout", "replaced", "open")}
    return {
        "attempts": len(attempts), "hits": len(hits),
        "hit_rate": len(hits) / len(attempts) if attempts else None,
        "outcomes": outcomes,
        "time_to_hit_s": ({"mean": float(times.mean()), "median": float(np.median(times)),
                           "max": float(times.max())} if hits else None),
        "hits_by_stand_ins": sum(a.stand_in for a in hits),
        "list": [asdict(a) for a in attempts],
    }


def skills_summary(segments: list[Segment], series_time, series_err: dict) -> dict:
    """The timeline, time per skill and tracking error per skill (against that skill's clip)."""
    t = np.asarray(series_time, dtype=float)
    per_skill: dict = {}
    for seg in segments:
        entry = per_skill.setdefault(seg.skill, {"seconds": 0.0, "controller": seg.controller,
                                                 "stand_in": seg.stand_in, "clip": seg.clip, "_idx": []})
        entry["seconds"] += seg.end - seg.start
        if t.size:
            entry["_idx"].append(np.flatnonzero((t >= seg.start - 1e-9) & (t < seg.end - 1e-9)))
    for entry in per_skill.values():
        parts = entry.pop("_idx")
        idx = np.concatenate(parts) if parts else np.array([], dtype=int)
        entry["tracking_error_cm"] = {k: float(np.mean(np.asarray(v)[idx])) for k, v in series_err.items()} \
            if idx.size else {}
    stand_ins = sorted({f"{s.skill}: {s.controller}" for s in segments if s.stand_in})
    return {"timeline": [asdict(s) for s in segments], "switches": max(len(segments) - 1, 0),
            "per_skill": per_skill, "stand_ins": stand_ins}
