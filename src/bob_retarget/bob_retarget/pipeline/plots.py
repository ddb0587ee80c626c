"""A picture per retargeted clip: the scaled source skeleton above Bob at the
same frames (side view along the character's initial heading, floor drawn),
and below them the knee flexion of both over time (source: the angle between
thigh and shin; Bob: his knee hinge), with the stance frames shaded."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .contacts import SIDES

SOURCE_BONES = [("pelvis", "right_thigh"), ("right_thigh", "right_shin"), ("right_shin", "right_foot"),
                ("right_foot", "right_foot*"), ("pelvis", "left_thigh"), ("left_thigh", "left_shin"),
                ("left_shin", "left_foot"), ("left_foot", "left_foot*"), ("pelvis", "torso"), ("torso", "head"),
                ("head", "head*"), ("torso", "right_upper_arm"), ("right_upper_arm", "right_forearm"),
                ("right_forearm", "right_hand"), ("right_hand", "right_hand*"), ("torso", "left_upper_arm"),
                ("left_upper_arm", "left_forearm"), ("left_forearm", "left_hand"), ("left_hand", "left_hand*")]
# Points on Bob's links (link frame) that end the drawn chains.
BOB_TIPS = {"right_foot": (0.185, 0.0, -0.067), "left_foot": (0.185, 0.0, -0.067), "head": (0.02, 0.0, 0.24),
            "right_hand": (0.0, 0.0, -0.1), "left_hand": (0.0, 0.0, -0.1)}


def _source_points(result) -> dict[str, np.ndarray]:
    src = result.source
    scale = result.clip.provenance["scale"]
    shift = np.array([0.0, 0.0, scale["floor_shift_m"]])
    pts = {}
    for link, c in src.joints.items():
        pts[link] = scale["leg"] * src.pos[:, c] - shift
        pts[link + "*"] = scale["leg"] * src.end_pos[:, c] - shift
    # Draw the source pelvis at its hips' midpoint, as Bob's.
    pts["pelvis"] = 0.5 * (pts["left_thigh"] + pts["right_thigh"])
    return pts


def _bob_points(clip) -> dict[str, np.ndarray]:
    from scipy.spatial.transform import Rotation
    idx = {n: i for i, n in enumerate(clip.body_names)}
    pts = {n: clip.body_pos[:, i] for n, i in idx.items()}
    for link, tip in BOB_TIPS.items():
        q = clip.body_quat[:, idx[link]][:, [1, 2, 3, 0]]
        pts[link + "*"] = pts[link] + Rotation.from_quat(q).apply(tip)
    return pts


def knee_flexion_source(result) -> dict[str, np.ndarray]:
    p = _source_points(result)
    out = {}
    for s in SIDES:
        a = p[f"{s}_shin"] - p[f"{s}_thigh"]
        b = p[f"{s}_foot"] - p[f"{s}_shin"]
        cos = np.sum(a * b, 1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out[s] = np.arccos(np.clip(cos, -1, 1))
    return out


def draw(result, path: Path, columns: int = 6) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    clip = result.clip
    src, bob = _source_points(result), _bob_points(clip)
    heading = clip.body_quat[0, 0]
    from scipy.spatial.transform import Rotation
    fwd = Rotation.from_quat(heading[[1, 2, 3, 0]]).apply([1.0, 0, 0])
    fwd[2] = 0.0
    fwd = fwd / (np.linalg.norm(fwd) + 1e-9)
    frames = np.linspace(0, clip.num_frames - 1, columns).round().astype(int)
    fig = plt.figure(figsize=(2.3 * columns, 8.2))
    gs = fig.add_gridspec(3, columns, height_ratios=[1, 1, 0.7])
    colours = {"right": "#c0392b", "left": "#2471a3", "mid": "#444444"}

    def colour(a, b):
        for s in SIDES:
            if a.startswith(s) or b.startswith(s):
                return colours[s]
        return colours["mid"]

    bob_bones = [(a, b) for a, b in SOURCE_BONES if a in bob and b in bob]
    for row, (pts, bones, label) in enumerate([(src, SOURCE_BONES, "source (scaled)"), (bob, bob_bones, "Bob")]):
        for col, t in enumerate(frames):
            ax = fig.add_subplot(gs[row, col])
            centre = pts["pelvis"][t] @ fwd
            for a, b in bones:
                if a not in pts or b not in pts:
                    continue
                pa, pb = pts[a][t], pts[b][t]
                ax.plot([pa @ fwd - centre, pb @ fwd - centre], [pa[2], pb[2]], "-o", ms=2.5, lw=2,
                        color=colour(a, b))
            ax.axhline(0.0, color="#7f8c8d", lw=1)
            ax.set_xlim(-1.0, 1.0)
            ax.set_ylim(-0.1, 2.0)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([] if col else [0, 0.5, 1.0, 1.5])
            if row == 0:
                ax.set_title(f"t = {t / clip.fps:.2f} s")
            if col == 0:
                ax.set_ylabel(label)
    ax = fig.add_subplot(gs[2, :])
    t = np.arange(clip.num_frames) / clip.fps
    src_knee = knee_flexion_source(result)
    for s in SIDES:
        k = clip.joint_names.index(f"{s}_knee")
        ax.plot(t, np.degrees(src_knee[s]), "--", color=colours[s], lw=1, label=f"source {s} knee (unsigned)")
        ax.plot(t, np.degrees(clip.joint_pos[:, k]), "-", color=colours[s], lw=1.6, label=f"Bob {s}_knee")
    contact = clip.foot_contact.any(axis=1)
    ax.fill_between(t, 0, 1, where=contact, transform=ax.get_xaxis_transform(), color="#95a5a6", alpha=0.25,
                    label="a foot in contact")
    for f in frames:
        ax.axvline(f / clip.fps, color="#bbbbbb", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("knee flexion (deg)")
    ax.legend(fontsize=7, ncol=3, loc="upper right")
    s = clip.quality.get("summary", {})
    fig.suptitle(f"{clip.name}: {clip.provenance.get('source', '')} ({clip.provenance.get('mapping', '')}) -> Bob; "
                 f"penetration {s.get('penetration_cm', 0):.2f} cm, slide {s.get('stance_slide_mean_cm_s', 0):.1f} cm/s, "
                 f"end-effector {s.get('ee_error_mean_cm', 0):.1f} cm, limit violations {s.get('limit_violations', 0)}",
                 fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
