"""Measures of a recorded run, from its bag alone.

Tracking error (DESIGN.md's definition): per frame, the mean over Bob's bodies
of the distance between simulated and reference body positions, both globally
and root-relative (each pose expressed in its own pelvis heading frame); read
from /tf, where Bob's links and the reference ghost's (prefix `reference/`) are.
In the strike app the ghost is the running skill's clip, placed where the skill
started (/bob/reference), so this is the error against the selected clip.
Events (falls, hits, rejections) come from /bob/events; the skill timeline and
the strike attempts (bob_sim.timeline) from them, /bob/reference and /task_goal.
"""
from __future__ import annotations

import json
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import topics
from .bag import bag_summary, read_bag
from .bag_view import _compose, _stamp, _tf_matrix
from .tasks import EventType
from .timeline import (EventRecord, ReferenceRecord, skill_segments, skills_summary, strike_attempts,
                       strike_summary)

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
    steps: int
    sim_seconds: float
    wall_seconds: float
    tracking_error_cm: dict = field(default_factory=dict)   # global / root_relative: mean, max
    events: dict = field(default_factory=dict)
    rejected: list = field(default_factory=list)
    falls: int = 0
    falls_at: list = field(default_factory=list)            # simulated s
    respawns_at: list = field(default_factory=list)         # simulated s: put back on his feet after a fall
    skills: dict = field(default_factory=dict)              # timeline, per skill (time, controller, error)
    strike: dict = field(default_factory=dict)              # attempts, hits, hit rate, time to hit
    notes: list = field(default_factory=list)               # what a reader must know (stand-ins)
    series: dict = field(default_factory=dict, repr=False)  # time, global, root_relative (cm)

    def to_json(self) -> dict:
        d = asdict(self)
        d.pop("series")
        return d


def evaluate_bag(bag: Path) -> RunReport:
    summary = bag_summary(bag)
    edges: dict = {}
    times, err_global, err_local = [], [], []
    events: Counter = Counter()
    rejected = []
    records: list[EventRecord] = []
    references: list[ReferenceRecord] = []
    goals: dict = {}
    steps = 0
    sim_end = 0.0
    wanted = [t.name for t in (topics.TF, topics.EVENTS, topics.STATE, topics.REFERENCE, topics.TASK_GOAL)
              if t.name in summary.topics]
    for topic, _type, _t, msg in read_bag(bag, wanted):
        if topic == topics.EVENTS.name:
            name = EventType(msg.type).name if msg.type in EventType._value2member_map_ else str(msg.type)
            events[name] += 1
            if msg.type == EventType.REJECTED:
                rejected.append(msg.detail)
            p = msg.position
            records.append(EventRecord(_stamp(msg.header.stamp), msg.type, msg.source, msg.goal_id, msg.detail,
                                       float(msg.value), (p.x, p.y, p.z)))
            continue
        if topic == topics.REFERENCE.name:
            references.append(ReferenceRecord(_stamp(msg.header.stamp), msg.skill, msg.controller,
                                              bool(msg.stand_in), msg.clip))
            continue
        if topic == topics.TASK_GOAL.name:
            goals[msg.id] = (msg.limb, (msg.position.x, msg.position.y, msg.position.z))
            continue
        if topic == topics.STATE.name:
            steps = max(steps, msg.step)
            sim_end = max(sim_end, _stamp(msg.header.stamp))
            continue
        for tr in msg.transforms:
            edges[tr.child_frame_id] = (tr.header.frame_id, _tf_matrix(tr))
        poses = _compose(edges)
        ref = topics.REFERENCE_PREFIX
        if not all(b in poses and ref + b in poses for b in BODIES):
            continue
        sim = np.array([poses[b][:3, 3] for b in BODIES])
        kin = np.array([poses[ref + b][:3, 3] for b in BODIES])
        o1, r1 = _heading_frame(poses["pelvis"])
        o2, r2 = _heading_frame(poses[ref + "pelvis"])
        local = np.linalg.norm((sim - o1) @ r1 - (kin - o2) @ r2, axis=1)
        times.append(_stamp(msg.transforms[0].header.stamp))
        err_global.append(np.linalg.norm(sim - kin, axis=1).mean() * 100)
        err_local.append(local.mean() * 100)
    tracking = {}
    if times:
        tracking = {"global": {"mean": float(np.mean(err_global)), "max": float(np.max(err_global))},
                    "root_relative": {"mean": float(np.mean(err_local)), "max": float(np.max(err_local))},
                    "frames": len(times)}
    segments = skill_segments(records, references, sim_end)
    series = {"time": times, "global": err_global, "root_relative": err_local}
    skills = skills_summary(segments, times, {"global": err_global, "root_relative": err_local}) if segments else {}
    attempts = strike_attempts(records, segments, goals)
    strike = strike_summary(attempts) if attempts else {}
    notes = [f"skill {s} is a stand-in (clip tracking, not a trained policy): hits and tracking error "
             "measure the stand-in, not the skill" for s in skills.get("stand_ins", [])]
    return RunReport(bag=str(bag), steps=steps, sim_seconds=sim_end, wall_seconds=summary.duration_ns / 1e9,
                     tracking_error_cm=tracking, events=dict(events), rejected=rejected,
                     falls=events.get("FALL", 0),
                     falls_at=[r.time for r in records if r.type == EventType.FALL],
                     respawns_at=[r.time for r in records if r.type == EventType.RESPAWN],
                     skills=skills, strike=strike, notes=notes, series=series)


def write_report(report: RunReport, out: Path) -> dict[str, Path]:
    """report.json; where there was a reference, a tracking-error plot; where skills ran
    (the strike app), the timeline plot (timeline.png)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = {"report": out / "report.json"}
    paths["report"].write_text(json.dumps(report.to_json(), indent=2) + "\n")
    if report.series.get("time"):
        fig, ax = plt.subplots(figsize=(7, 3), dpi=110)
        ax.plot(report.series["time"], report.series["global"], label="global")
        ax.plot(report.series["time"], report.series["root_relative"], label="root-relative")
        ax.set_xlabel("simulated time (s)")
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
    return paths
