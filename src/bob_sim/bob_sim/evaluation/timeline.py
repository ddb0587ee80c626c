"""A run's skill timeline and strike attempts, from its events. ROS-free.

The inputs are what a bag holds: SKILL_CHANGED events (the policy node's, detail
= skill name), the references it sent (/bob/reference: which controller drove
each skill, and whether it was a stand-in), the strike goals (/task_goal) and
the simulator's GOAL_SET, HIT, FAILED, TIMEOUT and FALL events.

A strike attempt is a strike goal the simulator took (GOAL_SET). It ends with
the first HIT, FAILED or TIMEOUT for its id, or when another goal replaces it,
or is still open when the run ends. Hit rate: hits over attempts (open and
replaced ones count as misses). Time to hit: from GOAL_SET to HIT.

A run can hold several episodes (a reset, a restarted simulator), each with its
own clock from its start: `RunClock` lays them end to end on the run's time
(simulated seconds since the run began), and every time here is on it.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional, Sequence

import numpy as np

from ..core.tasks import EventType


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


@dataclass
class Episode:
    """One episode of a run: its states' stamps and steps, where it lies on the run's time."""
    number: int                 # BobState.episode (a restarted simulator counts from 1 again)
    first_stamp: float
    last_stamp: float
    first_step: int
    last_step: int
    first_recv: int             # receive times (ns) of its first and last state
    last_recv: int
    states: int = 1
    start: float = 0.0          # run time of its first state

    @property
    def seconds(self) -> float:
        return self.last_stamp - self.first_stamp

    @property
    def steps(self) -> int:
        return self.last_step - self.first_step

    @property
    def end(self) -> float:
        return self.start + self.seconds


class RunClock:
    """The episodes of a run, from its states in the order received (episode, step,
    stamp, receive time), and the run time of anything stamped in one of them. A new
    episode begins where the state's episode changes or its step or stamp goes back.
    The first episode keeps its own stamps; each next one starts where the one before
    ended. A message stamped t (simulated time, as the simulator stamps all it sends
    in a step) is placed in the episode with a state stamped t received nearest to it,
    else the episode whose stamps span t received nearest, else the nearest."""

    KEY = 1e6                   # stamps compared to the microsecond

    def __init__(self, states: list[tuple[int, int, float, int]]):
        self.episodes: list[Episode] = []
        self._by_stamp: dict[int, list[tuple[int, int]]] = {}
        for number, step, t, recv in states:
            e = self.episodes[-1] if self.episodes else None
            if e is None or number != e.number or step < e.last_step or t < e.last_stamp - 1e-9:
                start = e.end if e is not None else t
                e = Episode(number, t, t, step, step, recv, recv, 0, start)
                self.episodes.append(e)
            e.last_stamp, e.last_step, e.last_recv, e.states = t, step, recv, e.states + 1
            self._by_stamp.setdefault(round(t * self.KEY), []).append((recv, len(self.episodes) - 1))

    @property
    def end(self) -> float:
        return self.episodes[-1].end if self.episodes else 0.0

    @property
    def boundaries(self) -> list[float]:
        """Run times where an episode gave way to the next."""
        return [e.start for e in self.episodes[1:]]

    def episode_of(self, t: float, recv: int) -> int:
        """The index of the episode a message stamped t, received at `recv` (ns), belongs to."""
        if not self.episodes:
            return -1
        same = self._by_stamp.get(round(t * self.KEY))
        if same:
            return min(same, key=lambda r: abs(r[0] - recv))[1]
        spans = [i for i, e in enumerate(self.episodes) if e.first_stamp - 1e-6 <= t <= e.last_stamp + 1e-6]
        return min(spans or range(len(self.episodes)), key=lambda i: self._recv_distance(i, recv))

    def _recv_distance(self, i: int, recv: int) -> int:
        e = self.episodes[i]
        return max(e.first_recv - recv, recv - e.last_recv, 0)

    def run_time(self, t: float, recv: int) -> float:
        """A stamp on the run's time (unchanged without states)."""
        i = self.episode_of(t, recv)
        if i < 0:
            return t
        e = self.episodes[i]
        return e.start + t - e.first_stamp


def skill_segments(events: list[EventRecord], references: list[ReferenceRecord], end: float,
                   breaks: Sequence[float] = ()) -> list[Segment]:
    """Which skill ran when: one segment per SKILL_CHANGED, with its controller. A segment
    ends at the next change, or at the first of `breaks` (episode boundaries) after it
    started: a new episode's skill starts with its own SKILL_CHANGED."""
    changes = sorted((e for e in events if e.type == EventType.SKILL_CHANGED), key=lambda e: e.time)
    refs = sorted(references, key=lambda r: r.time)
    out: list[Segment] = []
    for i, e in enumerate(changes):
        stop = changes[i + 1].time if i + 1 < len(changes) else end
        stop = min([stop] + [b for b in breaks if b > e.time + 1e-9])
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
    """Every strike goal the simulator took and how it ended, where it placed it (its
    GOAL_SET). `goals`: goal id -> (limb, position) from /task_goal, where known (the limb)."""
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
                # Where the simulator placed it (a `bob` goal's message holds it in Bob's frame).
                limb = goals.get(e.goal_id, ("", None))[0]
                current = Attempt(e.goal_id, e.time, limb, tuple(float(v) for v in e.position))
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


# -- one network, several skills: selections, switches and how they went -----------------
@dataclass(frozen=True)
class SwitchRule:
    """How a run's selections are measured (`./bob eval-bag`'s `styles`, `./bob eval-styles`)."""
    measure_from_s: float = 1.0         # a skill's tracking error counts from this long after it started
    fall_window_s: float = 2.0          # a fall this soon after a change is the change's
    # The error has settled from the first moment after which it stays within
    # max(tolerance_cm, relative x steady) of the selection's steady error: its median
    # over the selection's last steady_s (a fall: never settled).
    settle_tolerance_cm: float = 1.0
    settle_relative: float = 0.5
    steady_s: float = 1.0


@dataclass(frozen=True)
class Selection:
    """A skill held from `start` to `end`, taken over from `previous` (None: it began an
    episode or Bob's recovery after a fall, not a change)."""
    skill: str
    start: float
    end: float
    previous: Optional[str] = None


def settle_time(t: np.ndarray, err: np.ndarray, start: float, end: float, rule: SwitchRule) -> Optional[float]:
    """Seconds after `start` from which the error (cm) stays settled until `end`
    (SwitchRule); None where it never did, or the selection is too short to tell
    (`long_enough`)."""
    if not long_enough(start, end, rule):
        return None
    inside = (t >= start - 1e-9) & (t < end - 1e-9)
    tt, e = t[inside], err[inside]
    steady = e[tt >= end - rule.steady_s - 1e-9]
    if not steady.size:
        return None
    level = float(np.median(steady))
    above = np.flatnonzero(e > level + max(rule.settle_tolerance_cm, rule.settle_relative * level))
    if not above.size:
        return 0.0
    last = int(above[-1])
    return None if last + 1 >= tt.size else float(tt[last + 1] - start)


def long_enough(start: float, end: float, rule: SwitchRule) -> bool:
    """Whether a selection is held long enough to tell if its error settled: 2 x steady_s."""
    return end - start >= 2 * rule.steady_s - 1e-9


def measure_selections(selections: Sequence[Selection], t, err: dict, falls_at: Sequence[float],
                       rule: SwitchRule = SwitchRule()) -> list[dict]:
    """Per selection: whether Bob fell in it (and how long after its start), its tracking
    error (cm; `err`: global and root_relative series on times `t`) from
    `rule.measure_from_s` after its start up to a fall, and whether and when the error
    settled (`settled`: None where the selection was too short to tell; a fall: False)."""
    t = np.asarray(t, dtype=float)
    series = {k: np.asarray(v, dtype=float) for k, v in err.items()}
    falls = np.asarray(sorted(falls_at), dtype=float)
    out = []
    for s in selections:
        fell = falls[(falls >= s.start - 1e-9) & (falls < s.end - 1e-9)]
        stop = float(fell[0]) if fell.size else s.end
        counted = (t >= s.start + rule.measure_from_s - 1e-9) & (t < stop - 1e-9)
        settle = None if fell.size else settle_time(t, series["root_relative"], s.start, s.end, rule)
        told = bool(fell.size) or long_enough(s.start, s.end, rule)
        out.append({
            "skill": s.skill, "previous": s.previous, "start": s.start, "end": s.end,
            "held_s": s.end - s.start, "fell": bool(fell.size),
            "fell_after_s": float(fell[0] - s.start) if fell.size else None,
            "samples": int(counted.sum()),
            "error_cm": {k: float(v[counted].mean()) for k, v in series.items()} if counted.any() else None,
            "settle_s": settle, "settled": (settle is not None) if told else None})
    return out


def _stats(values) -> Optional[dict]:
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if not v.size:
        return None
    return {"mean": float(v.mean()), "median": float(np.median(v)), "p90": float(np.percentile(v, 90)),
            "max": float(v.max())}


def styles_summary(measured: list[dict], skills: Sequence[str], rule: SwitchRule = SwitchRule(),
                   settle_within_s: float = 1.0) -> dict:
    """Per skill (tracking error from `measure_from_s` after each start, weighted by
    samples; survival over its selections), per change (falls within `fall_window_s`,
    settle times) and per ordered pair of skills, from `measure_selections`' rows."""
    per_skill = {}
    for name in skills:
        mine = [m for m in measured if m["skill"] == name]
        n = sum(m["samples"] for m in mine)
        err = {k: sum(m["error_cm"][k] * m["samples"] for m in mine if m["error_cm"]) / n
               for k in ("root_relative", "global")} if n else None
        falls = sum(m["fell"] for m in mine)
        per_skill[name] = {"selections": len(mine), "seconds": float(sum(m["held_s"] for m in mine)),
                           "tracking_error_cm": err, "falls": falls,
                           "survival": 1 - falls / len(mine) if mine else None}
    changes = [m for m in measured if m["previous"] is not None]

    def switch_numbers(rows: list[dict]) -> dict:
        falls = [m for m in rows if m["fell"] and m["fell_after_s"] <= rule.fall_window_s + 1e-9]
        settled = [m["settle_s"] for m in rows if m["settled"]]
        told = [m for m in rows if m["settled"] is not None]
        return {"changes": len(rows), "falls_within_window": len(falls),
                "fall_rate": len(falls) / len(rows) if rows else None,
                "settle_s": _stats(settled), "never_settled": sum(m["settled"] is False and not m["fell"] for m in rows),
                # Of the changes whose settling could be told (a fall, or held 2 x steady_s).
                f"settled_within_{settle_within_s:g}s": (sum(s <= settle_within_s + 1e-9 for s in settled)
                                                          / len(told)) if told else None}

    pairs = {f"{a}->{b}": switch_numbers([m for m in changes if m["previous"] == a and m["skill"] == b])
             for a in skills for b in skills if a != b}
    return {"rule": asdict(rule), "per_skill": per_skill, "switches": switch_numbers(changes),
            "pairs": pairs, "pairs_missing": [k for k, v in pairs.items() if not v["changes"]]}


def selections_from_segments(segments: list[Segment], restarts: Sequence[float] = ()) -> list[Selection]:
    """A run's selections from its skill timeline: each segment (but those left on the
    step they started), taken over from the one before unless it starts an episode (a
    gap before it, or the first) or at one of `restarts` (an episode's start, Bob put
    back on his feet after a fall), or repeats the skill before it."""
    out: list[Selection] = []
    for s in segments:
        if s.end - s.start < 1e-6:
            continue            # left on the step it started (a recovery on the way to the skill wanted)
        before = out[-1] if out else None
        change = (before is not None and abs(before.end - s.start) < 1e-6 and before.skill != s.skill
                  and not any(abs(r - s.start) < 1e-6 for r in restarts))
        out.append(Selection(s.skill, s.start, s.end, before.skill if change else None))
    return out


# -- navigate goals: how each one went -------------------------------------------------------
CLOSE_M, FAR_M = 15.0, 25.0         # issue 18's bands: close goals under 15 m, far ones over 25 m


@dataclass
class NavigateGoal:
    id: str
    set_at: float
    frame: str = "world"             # the frame it was sent in (/task_goal)
    sent: tuple = ()                 # its position in that frame, as sent
    position: tuple = (0.0, 0.0)     # where the simulator placed it (world, on the ground)
    radius: float = 0.5              # m: success
    distance_m: float = 0.0          # from the pelvis when set
    time_limit_s: float = 0.0
    outcome: str = "open"            # success, timeout, fall, replaced, open
    ended_at: Optional[float] = None
    time_s: Optional[float] = None   # from set to its end (or to the run's end, open)
    path_m: float = 0.0              # the pelvis's path on the ground meanwhile
    final_distance_m: Optional[float] = None
    falls: int = 0                   # falls while it was open (a fall ends it)
    detail: str = ""

    @property
    def band(self) -> str:
        return "close" if self.distance_m < CLOSE_M else "far" if self.distance_m > FAR_M else "middle"


def navigate_goals(events: list[EventRecord], path: Sequence[tuple], end: float,
                   sent: Optional[dict] = None) -> list[NavigateGoal]:
    """Every navigate goal the simulator took (GOAL_SET "navigate") and how it ended: its
    SUCCESS, TIMEOUT, FALL, or the FAILED "replaced" of a goal that took its place; still
    open at the run's end `end` otherwise. `path`: (run time, x, y) of Bob's pelvis, in
    time order; `sent`: goal id -> (frame, position, radius) as /task_goal carried it."""
    from ..core.navigation import SUCCESS_RADIUS, ground_distance
    from ..core.tasks import REPLACED

    sent = sent or {}
    p = np.asarray(path, dtype=float).reshape(-1, 3)
    goals: list[NavigateGoal] = []
    current: Optional[NavigateGoal] = None

    def pelvis_at(t: float) -> Optional[np.ndarray]:
        i = int(np.searchsorted(p[:, 0], t + 1e-9)) - 1
        return p[i, 1:] if i >= 0 else (p[0, 1:] if len(p) else None)

    def close(g: NavigateGoal, outcome: str, t: float, detail: str = "") -> None:
        g.outcome, g.ended_at, g.detail = outcome, t, detail
        inside = p[(p[:, 0] >= g.set_at - 1e-9) & (p[:, 0] <= t + 1e-9), 1:]
        g.time_s = t - g.set_at
        g.path_m = float(np.linalg.norm(np.diff(inside, axis=0), axis=1).sum()) if len(inside) > 1 else 0.0
        at = pelvis_at(t)
        g.final_distance_m = float(ground_distance(at, g.position)) if at is not None else None

    ends = {EventType.SUCCESS: "success", EventType.TIMEOUT: "timeout", EventType.FALL: "fall"}
    for e in sorted(events, key=lambda e: e.time):
        if e.type == EventType.GOAL_SET:
            current = None
            if e.detail == "navigate":
                frame, position, radius = sent.get(e.goal_id, ("world", e.position[:2], SUCCESS_RADIUS))
                at = pelvis_at(e.time)
                current = NavigateGoal(e.goal_id, e.time, frame, tuple(float(v) for v in position),
                                       (float(e.position[0]), float(e.position[1])), float(radius),
                                       float(ground_distance(at, e.position)) if at is not None else 0.0,
                                       float(e.value))
                goals.append(current)
        elif current is not None and e.goal_id == current.id and current.outcome == "open":
            if e.type in ends:
                close(current, ends[e.type], e.time, e.detail)
                current.falls = int(e.type == EventType.FALL)
            elif e.type == EventType.FAILED:
                close(current, REPLACED if e.detail.startswith(REPLACED) else "failed", e.time, e.detail)
    for g in goals:
        if g.outcome == "open":
            close(g, "open", max(end, g.set_at))
            g.outcome, g.ended_at = "open", None
    return goals


def navigate_summary(goals: list[NavigateGoal], rejected: Sequence[dict] = ()) -> dict:
    """Outcomes over a run's navigate goals, their success rate (replaced and open ones
    not counted: their end was not the policy's), times and paths, per distance band."""
    def rates(rows: list[NavigateGoal]) -> dict:
        judged = [g for g in rows if g.outcome in ("success", "timeout", "fall", "failed")]
        done = [g for g in rows if g.outcome == "success"]
        return {"goals": len(rows), "judged": len(judged), "success": len(done),
                "success_rate": len(done) / len(judged) if judged else None,
                "falls": sum(g.falls for g in rows)}

    done = [g for g in goals if g.outcome == "success"]
    return {
        **rates(goals),
        "outcomes": {k: sum(g.outcome == k for g in goals)
                     for k in ("success", "timeout", "fall", "replaced", "failed", "open")},
        "time_to_success_s": _stats([g.time_s for g in done]),
        "path_m": _stats([g.path_m for g in goals if g.outcome != "open"]),
        "bands": {b: rates([g for g in goals if g.band == b]) for b in ("close", "middle", "far")},
        "band_rule": f"close: under {CLOSE_M:g} m, far: over {FAR_M:g} m (from the pelvis when set)",
        "rejected": list(rejected),
        "list": [{**asdict(g), "band": g.band} for g in goals],
    }


def navigate_lines(summary: dict) -> list[str]:
    """The per-goal report as text, one line a goal, then the totals."""
    out = [f"{'goal':12s} {'frame':5s} {'dist m':>7s} {'limit s':>7s} {'outcome':9s} {'time s':>7s} "
           f"{'path m':>7s} {'left m':>7s} falls"]
    for g in summary.get("list", []):
        out.append(f"{g['id'][:12]:12s} {g['frame']:5s} {g['distance_m']:7.2f} {g['time_limit_s']:7.2f} "
                   f"{g['outcome']:9s} {_num(g['time_s']):>7s} {g['path_m']:7.2f} {_num(g['final_distance_m']):>7s} "
                   f"{g['falls']:5d}")
    rate = summary.get("success_rate")
    out.append(f"{summary.get('success', 0)} of {summary.get('judged', 0)} judged goals reached"
               + (f" ({rate:.0%})" if rate is not None else "") + f"; {summary.get('falls', 0)} falls; outcomes "
               + ", ".join(f"{k} {v}" for k, v in summary.get("outcomes", {}).items() if v))
    for r in summary.get("rejected", []):
        out.append(f"rejected {r['id']}: {r['reason']}")
    return out


def _num(v) -> str:
    return "-" if v is None else f"{v:.2f}"
