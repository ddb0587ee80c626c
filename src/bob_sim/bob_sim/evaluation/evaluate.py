"""Measures of a recorded run, from its bag alone.

Tracking error (DESIGN.md's definition): per frame, the mean over Bob's bodies
of the distance between simulated and reference body positions, both globally
and root-relative (each pose expressed in its own pelvis heading frame); read
from /tf, where Bob's links and the reference ghost's (prefix `reference/`) are.
In the strike app the ghost is the running skill's clip, placed where the skill
started (/bob/reference), so this is the error against the selected clip; a skill
that follows no clip (a prior policy) has no ghost, and no error is measured while it runs.
Events (falls, hits, rejections) come from /bob/events; the skill timeline and
the strike attempts (bob_sim.evaluation.timeline) from them, /bob/reference and /task_goal.
Where one network drove several skills (the styles app: every reference names the
same controller), `styles` has each selection measured (bob_sim.evaluation.timeline.SwitchRule):
per skill the tracking error from 1 s after each change and survival, per change the
falls within 2 s and the time until the error settled, per ordered pair of skills.
Where navigate goals ran (the navigate app), `navigate` has each one: where it was
sent and placed, its distance and time limit, its outcome (SUCCESS, TIMEOUT, FALL,
replaced, open), the time it took, the pelvis's path length and the falls, and the
totals (bob_sim.evaluation.timeline.navigate_goals; Bob's path from /bob/state).
A run with several episodes (resets, a restarted simulator; /bob/state says) is
reported in total and per episode, on the run's time (bob_sim.evaluation.timeline.RunClock);
its plots break at the episodes' boundaries.
"""
from __future__ import annotations

import json
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..bags.bag import bag_summary, read_bag
from ..bags.bag_view import _compose, _stamp, _tf_matrix, drop_absent_ghost
from ..core.tasks import EventType, GoalType
from ..nodes import topics
from .timeline import (EventRecord, ReferenceRecord, RunClock, measure_selections, navigate_goals, navigate_summary,
                       selections_from_segments, skill_segments, skills_summary, strike_attempts, strike_summary,
                       styles_summary)

BODIES = ("pelvis", "torso", "head", "right_thigh", "right_shin", "right_foot", "right_upper_arm",
          "right_forearm", "right_hand", "left_thigh", "left_shin", "left_foot", "left_upper_arm",
          "left_forearm", "left_hand")


def _heading_frame(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origin and yaw-only rotation of a pelvis pose (Z up)."""
    fwd = pose[:3, 0]
    yaw = np.arctan2(fwd[1], fwd[0])
    c, s = np.cos(yaw), np.sin(yaw)
    return pose[:3, 3], np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass
class RunReport:
    bag: str
    steps: int                                              # over the whole run, every episode
    sim_seconds: float                                      # simulated seconds over the whole run
    wall_seconds: float
    tracking_error_cm: dict = field(default_factory=dict)   # global / root_relative: mean, max
    events: dict = field(default_factory=dict)
    rejected: list = field(default_factory=list)
    falls: int = 0
    falls_at: list = field(default_factory=list)            # run time (s)
    respawns_at: list = field(default_factory=list)         # run time (s): put back on his feet after a fall
    skills: dict = field(default_factory=dict)              # timeline, per skill (time, controller, error)
    strike: dict = field(default_factory=dict)              # attempts, hits, hit rate, time to hit
    styles: dict = field(default_factory=dict)              # one network, several skills: selections, switches
    navigate: dict = field(default_factory=dict)            # navigate goals: per goal and in total
    notes: list = field(default_factory=list)               # what a reader must know (stand-ins)
    # Per episode (a reset or a restarted simulator starts one): where it lies on the run's
    # time, its steps, seconds, tracking error, falls and strikes.
    episodes: list = field(default_factory=list)
    series: dict = field(default_factory=dict, repr=False)  # time (run time), global, root_relative (cm), episode

    def to_json(self) -> dict:
        d = asdict(self)
        d.pop("series")
        return d


def _tracking(err_global, err_local) -> dict:
    if not len(err_global):
        return {}
    return {"global": {"mean": float(np.mean(err_global)), "max": float(np.max(err_global))},
            "root_relative": {"mean": float(np.mean(err_local)), "max": float(np.max(err_local))},
            "frames": len(err_global)}


def evaluate_bag(bag: Path) -> RunReport:
    """The run in a bag. Times in the report are on the run's time (bob_sim.evaluation.timeline.RunClock):
    simulated seconds since the run began, each episode after the one before it."""
    summary = bag_summary(bag)
    edges: dict = {}
    errors = []                         # (stamp, receive time, global cm, root-relative cm)
    events: Counter = Counter()
    rejected = []
    raw_events, raw_references = [], []     # (stamp, receive time, message)
    goals: dict = {}
    states = []                             # (episode, step, stamp, receive time)
    pelvis = []                             # (stamp, receive time, x, y) of each state
    sent = {}                               # navigate goal id -> (frame, position, radius as sent)
    wanted = [t.name for t in (topics.TF, topics.EVENTS, topics.STATE, topics.REFERENCE, topics.TASK_GOAL)
              if t.name in summary.topics]
    for topic, _type, recv, msg in read_bag(bag, wanted):
        if topic == topics.EVENTS.name:
            name = EventType(msg.type).name if msg.type in EventType._value2member_map_ else str(msg.type)
            events[name] += 1
            if msg.type == EventType.REJECTED:
                rejected.append(msg.detail)
            raw_events.append((_stamp(msg.header.stamp), recv, msg))
            continue
        if topic == topics.REFERENCE.name:
            raw_references.append((_stamp(msg.header.stamp), recv, msg))
            continue
        if topic == topics.TASK_GOAL.name:
            goals[msg.id] = (msg.limb, (msg.position.x, msg.position.y, msg.position.z))
            if msg.type == GoalType.NAVIGATE:
                sent[msg.id] = (msg.header.frame_id or "world", (msg.position.x, msg.position.y), msg.radius)
            continue
        if topic == topics.STATE.name:
            states.append((msg.episode, msg.step, _stamp(msg.header.stamp), recv))
            pelvis.append((_stamp(msg.header.stamp), recv, msg.root_pose.position.x, msg.root_pose.position.y))
            continue
        for tr in msg.transforms:
            edges[tr.child_frame_id] = (tr.header.frame_id, _tf_matrix(tr))
        drop_absent_ghost(edges, msg.transforms)        # no ghost this step: nothing to measure against
        poses = _compose(edges)
        ref = topics.REFERENCE_PREFIX
        if not all(b in poses and ref + b in poses for b in BODIES):
            continue
        sim = np.array([poses[b][:3, 3] for b in BODIES])
        kin = np.array([poses[ref + b][:3, 3] for b in BODIES])
        o1, r1 = _heading_frame(poses["pelvis"])
        o2, r2 = _heading_frame(poses[ref + "pelvis"])
        local = np.linalg.norm((sim - o1) @ r1 - (kin - o2) @ r2, axis=1)
        errors.append((_stamp(msg.transforms[0].header.stamp), recv, np.linalg.norm(sim - kin, axis=1).mean() * 100,
                       local.mean() * 100))

    clock = RunClock(states)
    records = []
    for t, recv, msg in raw_events:
        p = msg.position
        records.append(EventRecord(clock.run_time(t, recv), msg.type, msg.source, msg.goal_id, msg.detail,
                                   float(msg.value), (p.x, p.y, p.z)))
    references = [ReferenceRecord(clock.run_time(t, recv), m.skill, m.controller, bool(m.stand_in), m.clip)
                  for t, recv, m in raw_references]
    placed = sorted((clock.run_time(t, recv), clock.episode_of(t, recv), g, r) for t, recv, g, r in errors)
    times = [p[0] for p in placed]
    err_global, err_local = [p[2] for p in placed], [p[3] for p in placed]
    run_end = clock.end if clock.episodes else max(times, default=0.0)
    segments = skill_segments(records, references, run_end, clock.boundaries)
    series = {"time": times, "global": err_global, "root_relative": err_local, "episode": [p[1] for p in placed]}
    skills = skills_summary(segments, times, {"global": err_global, "root_relative": err_local}) if segments else {}
    attempts = strike_attempts(records, segments, goals)
    strike = strike_summary(attempts) if attempts else {}
    notes = [f"skill {s} is a stand-in (clip tracking, not a trained policy): hits and tracking error "
             "measure the stand-in, not the skill" for s in skills.get("stand_ins", [])]
    if len(clock.episodes) > 1:
        notes.append(f"{len(clock.episodes)} episodes (resets or a restarted simulator): times are on the run's "
                     "time, each episode after the one before; `episodes` has each one's numbers")
    falls_at = [r.time for r in records if r.type == EventType.FALL]
    respawns_at = [r.time for r in records if r.type == EventType.RESPAWN]
    styles = _styles(segments, series, falls_at, respawns_at + clock.boundaries)
    path = sorted((clock.run_time(t, recv), x, y) for t, recv, x, y in pelvis)
    navigate = _navigate(records, path, run_end, sent)
    if navigate:
        series["pelvis"] = path             # the navigate picture's path
    return RunReport(bag=str(bag), steps=sum(e.steps for e in clock.episodes),
                     sim_seconds=sum(e.seconds for e in clock.episodes), wall_seconds=summary.duration_ns / 1e9,
                     tracking_error_cm=_tracking(err_global, err_local), events=dict(events), rejected=rejected,
                     falls=len(falls_at), falls_at=falls_at,
                     respawns_at=respawns_at, skills=skills, strike=strike, styles=styles, navigate=navigate,
                     notes=notes,
                     episodes=_per_episode(clock, placed, records, attempts), series=series)


def _styles(segments: list, series: dict, falls_at: list, restarts: list) -> dict:
    """The selections of a run where one network drove two or more skills (the styles
    app), measured; {} for any other run."""
    drivers = {s.controller for s in segments}
    skills = list(dict.fromkeys(s.skill for s in segments))
    if len(drivers) != 1 or len(skills) < 2 or any(s.stand_in for s in segments):
        return {}
    measured = measure_selections(selections_from_segments(segments, restarts), series["time"],
                                  {"global": series["global"], "root_relative": series["root_relative"]}, falls_at)
    return {"controller": drivers.pop(), **styles_summary(measured, skills), "selections": measured}


def _navigate(records: list, path: list, end: float, sent: dict) -> dict:
    """The run's navigate goals, measured; {} where there were none (sent or set)."""
    if not sent and not any(r.type == EventType.GOAL_SET and r.detail == "navigate" for r in records):
        return {}
    rejected = [{"id": r.goal_id, "time": r.time, "reason": r.detail} for r in records
                if r.type == EventType.REJECTED and r.goal_id in sent]
    return navigate_summary(navigate_goals(records, path, end, sent), rejected)


def _per_episode(clock: RunClock, placed: list, records: list, attempts: list) -> list[dict]:
    out = []
    last = len(clock.episodes) - 1
    for i, e in enumerate(clock.episodes):
        lo, hi = e.start - 1e-9, e.end + 1e-9
        inside = (lambda t: lo <= t < e.end - 1e-9) if i < last else (lambda t: lo <= t <= hi)
        mine = [p for p in placed if p[1] == i]
        set_here = [a for a in attempts if inside(a.set_at)]
        out.append({"episode": e.number, "start": e.start, "end": e.end, "seconds": e.seconds, "steps": e.steps,
                    "states": e.states, "stamps": [e.first_stamp, e.last_stamp],
                    "tracking_error_cm": _tracking([p[2] for p in mine], [p[3] for p in mine]),
                    "falls": sum(r.type == EventType.FALL and inside(r.time) for r in records),
                    "respawns": sum(r.type == EventType.RESPAWN and inside(r.time) for r in records),
                    "strikes": {"attempts": len(set_here), "hits": sum(a.outcome == "hit" for a in set_here)}})
    return out


def write_report(report: RunReport, out: Path) -> dict[str, Path]:
    """report.json; where there was a reference, a tracking-error plot; where skills ran
    (the strike app), the timeline plot (timeline.png); where navigate goals ran, Bob's
    path and the goals from above (navigate.png)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = {"report": out / "report.json"}
    paths["report"].write_text(json.dumps(report.to_json(), indent=2) + "\n")
    if report.series.get("time"):
        from .timeline_plot import broken_series, mark_episodes
        lines = broken_series(report.series)
        fig, ax = plt.subplots(figsize=(7, 3), dpi=110)
        ax.plot(lines["time"], lines["global"], label="global")
        ax.plot(lines["time"], lines["root_relative"], label="root-relative")
        mark_episodes(ax, report)
        ax.set_xlabel("simulated time over the run (s)")
        ax.set_ylabel("tracking error (cm)")
        ax.set_title("Mean body-position error against the reference clip")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        paths["plot"] = out / "tracking_error.png"
        fig.savefig(paths["plot"])
        plt.close(fig)
    if report.skills or report.strike:
        from .timeline_plot import plot_timeline
        paths["timeline"] = plot_timeline(report, out / "timeline.png")
    if report.navigate:
        from .navigate_plot import plot_navigate
        paths["navigate"] = plot_navigate(report, out / "navigate.png")
    return paths
