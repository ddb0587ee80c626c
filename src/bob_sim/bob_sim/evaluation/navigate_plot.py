"""The navigate app's picture of a run, from a RunReport: Bob's path on the floor from
above, each navigate goal where the simulator placed it (its success radius drawn),
coloured by how it ended, numbered in the order set, with where Bob fell and got up."""
from __future__ import annotations

from pathlib import Path

import numpy as np

OUTCOME_COLOR = {"success": "tab:green", "timeout": "tab:orange", "fall": "tab:red", "replaced": "tab:gray",
                 "failed": "tab:red", "open": "tab:blue"}


def plot_navigate(report, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(6.4, 6.0), dpi=110)
    track = np.asarray(report.series.get("pelvis", []), dtype=float).reshape(-1, 3)
    if len(track):
        ax.plot(track[:, 1], track[:, 2], color="black", lw=1.2, label="pelvis path")
        ax.plot(track[:1, 1], track[:1, 2], "o", color="black", ms=5, label="start")
    seen = set()
    for i, g in enumerate(report.navigate.get("list", []), 1):
        x, y = g["position"]
        color = OUTCOME_COLOR.get(g["outcome"], "tab:blue")
        ax.add_patch(Circle((x, y), g["radius"], color=color, alpha=0.35, lw=0))
        ax.plot([x], [y], "+", color=color, ms=9, label=None if g["outcome"] in seen else g["outcome"])
        seen.add(g["outcome"])
        ax.annotate(f"{i} {g['id']}", (x, y), textcoords="offset points", xytext=(5, 5), fontsize=7)
    for times, (marker, color, label) in ((report.falls_at, ("v", "tab:red", "fall")),
                                          (report.respawns_at, ("^", "tab:green", "back on his feet"))):
        for t in times:
            if len(track):
                j = min(int(np.searchsorted(track[:, 0], t)), len(track) - 1)
                ax.plot([track[j, 1]], [track[j, 2]], marker, color=color, ms=8,
                        label=None if label in seen else label)
                seen.add(label)
    nav = report.navigate
    rate = nav.get("success_rate")
    ax.set_title(f"Navigate goals: {nav.get('success', 0)} of {nav.get('judged', 0)} reached"
                 + (f" ({rate:.0%})" if rate is not None else "") + f", {nav.get('falls', 0)} falls", fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
