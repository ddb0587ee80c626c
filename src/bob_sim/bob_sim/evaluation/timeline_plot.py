"""The strike app's picture of a run: tracking error over the skill timeline, with
strike goals, hits, misses and falls marked (from a RunReport). Times are the
run's; a run of several episodes has its lines broken and a dashed line at each
episode's start."""
from __future__ import annotations

from pathlib import Path

import numpy as np

OUTCOME_STYLE = {"hit": ("*", "tab:green", "hit"), "failed": ("X", "tab:red", "failed"),
                 "timeout": ("x", "tab:orange", "timeout"), "replaced": ("x", "tab:gray", "replaced"),
                 "open": ("x", "tab:gray", "open at the end")}


def broken_series(series: dict, keys=("global", "root_relative")) -> dict:
    """The tracking-error series with a gap (NaN) where one episode gives way to the
    next, so no line joins the end of one to the start of another."""
    t = np.asarray(series.get("time", []), float)
    ep = np.asarray(series.get("episode", np.zeros(t.size)), int)
    cut = np.flatnonzero(np.diff(ep) != 0) + 1 if t.size else np.array([], int)
    out = {"time": np.insert(t, cut, np.nan)}
    for k in keys:
        out[k] = np.insert(np.asarray(series[k], float), cut, np.nan)
    return out


def mark_episodes(ax, report, label: bool = True) -> None:
    """A dashed line where each episode after the first starts (a reset or a restart)."""
    for i, e in enumerate(report.episodes[1:]):
        ax.axvline(e["start"], color="black", lw=0.8, ls="--", label="new episode" if label and i == 0 else None)


def plot_timeline(report, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bar) = plt.subplots(2, 1, figsize=(9, 4.2), dpi=110, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    series = report.series
    if series.get("time"):
        lines = broken_series(series)
        ax.plot(lines["time"], lines["global"], lw=1, label="global")
        ax.plot(lines["time"], lines["root_relative"], lw=1, label="root-relative")
    mark_episodes(ax, report)
    mark_episodes(bar, report, label=False)
    ax.set_ylabel("tracking error (cm)")
    ax.set_title("Tracking error against the running skill's clip; skills, strikes, falls and recoveries")
    ax.grid(alpha=0.3)
    colors = plt.get_cmap("tab10")
    skills = list(dict.fromkeys(s["skill"] for s in report.skills.get("timeline", [])))
    for seg in report.skills.get("timeline", []):
        c = colors(skills.index(seg["skill"]) % 10)
        bar.broken_barh([(seg["start"], max(seg["end"] - seg["start"], 1e-3))], (0, 1), facecolors=c,
                        hatch="//" if seg["stand_in"] else None, edgecolor="white", alpha=0.85)
        if seg["end"] - seg["start"] > 0.6:
            bar.text(seg["start"] + 0.05, 0.5, seg["skill"], va="center", fontsize=7, color="white")
    seen = set()
    for a in report.strike.get("list", []):
        ax.axvline(a["set_at"], color="tab:blue", lw=0.6, ls=":")
        if a["ended_at"] is not None:
            marker, color, label = OUTCOME_STYLE[a["outcome"]]
            bar.plot([a["ended_at"]], [1.25], marker=marker, color=color, ms=9, clip_on=False,
                     label=None if label in seen else label)
            seen.add(label)
    # One network, several skills (report.styles): each change, and the time its error took to settle.
    for m in (report.styles or {}).get("selections", []):
        if m["previous"] is None:
            continue
        ax.axvline(m["start"], color="tab:purple", lw=0.6, ls="--")
        if m["settle_s"] is not None:
            ax.axvspan(m["start"], m["start"] + max(m["settle_s"], 1e-3), color="tab:purple", alpha=0.12, lw=0,
                       label=None if "settling" in seen else "settling after a change")
            seen.add("settling")
    for t in report.falls_at:
        bar.plot([t], [-0.25], marker="v", color="black", ms=8, clip_on=False,
                 label=None if "fall" in seen else "fall")
        seen.add("fall")
    for t in report.respawns_at:
        bar.plot([t], [-0.25], marker="^", color="tab:green", ms=8, clip_on=False,
                 label=None if "back on his feet" in seen else "back on his feet")
        seen.add("back on his feet")
    bar.set_ylim(-0.4, 1.4)
    bar.set_yticks([])
    bar.set_xlabel("simulated time (s)   (hatched: a stand-in drives the skill; dotted: a strike goal is set)")
    if report.episodes:
        bar.set_xlim(min(0.0, report.episodes[0]["start"]), report.episodes[-1]["end"])
    elif report.sim_seconds:
        bar.set_xlim(0, report.sim_seconds)
    handles = bar.get_legend_handles_labels()[0]
    if handles:
        bar.legend(loc="upper left", bbox_to_anchor=(1.0, 1.3), fontsize=7, frameon=False)
    if series.get("time"):
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
