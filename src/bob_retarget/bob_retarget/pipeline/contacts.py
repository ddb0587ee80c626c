"""Foot contacts: find stance, pin it, and measure what is left (float, slide).

Bob's foot is a rigid box; its sole has a heel edge and a toe edge, two corners
each. Stance is found per edge, not per foot, because a step rolls: the heel
lands alone, the foot lies flat, the toe pushes off alone. An edge is in contact
while its centre is within `height` of the floor and moves slower than `speed` (both from the rotation transfer, before any fixing); runs shorter
than `min_frames` are dropped and gaps of one frame closed.

A contact run is pinned: its corners get one horizontal position each (their
mean over the run, so the foot does not slide) on the floor (z = 0, so it does
not float or sink); the IK holds them with a weight that ramps in and out over
`ramp_frames` horizontally (so that the foot is not snapped sideways at
touch-down) and holds its height on every contact frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bob_description.spec import BobSpec

SIDES = ("right", "left")
EDGES = ("heel", "toe")


def sole_corners(spec: BobSpec, side: str) -> np.ndarray:
    """(4, 3) bottom corners of the foot box in the foot frame: heel (2), toe (2)."""
    box = next(s for s in spec.link(f"{side}_foot").shapes if s.type == "box")
    cx, cy, cz = box.pos
    hx, hy, hz = box.half
    return np.array([[cx - hx, cy - hy, cz - hz], [cx - hx, cy + hy, cz - hz],
                     [cx + hx, cy - hy, cz - hz], [cx + hx, cy + hy, cz - hz]])


@dataclass(frozen=True)
class ContactRules:
    height: float = 0.03
    speed: float = 0.5
    min_frames: int = 2
    ramp_frames: int = 2
    still_height: float = 0.12
    still_speed: float = 0.15


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of the True runs of a 1-D mask."""
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]))


def clean_mask(mask: np.ndarray, min_frames: int) -> np.ndarray:
    out = mask.copy()
    for s, e in _runs(~out):                      # close one-frame gaps inside stance
        if e - s == 1 and s > 0 and e < len(out):
            out[s:e] = True
    for s, e in _runs(out):
        if e - s < min_frames:
            out[s:e] = False
    return out


def detect(edge_pos: np.ndarray, fps: float, rules: ContactRules) -> np.ndarray:
    """(T, E) contact of E sole edges from their centres (T, E, 3), floor at z = 0."""
    # Full 3-D speed: a foot leaving the floor fast (a backflip's take-off) is not
    # in stance while it is still low.
    vel = np.gradient(edge_pos, 1.0 / fps, axis=0) if len(edge_pos) > 1 else np.zeros_like(edge_pos)
    speed = np.linalg.norm(vel, axis=-1)
    raw = ((edge_pos[..., 2] < rules.height) & (speed < rules.speed)) | \
          ((edge_pos[..., 2] < rules.still_height) & (speed < rules.still_speed))
    return np.stack([clean_mask(raw[:, e], rules.min_frames) for e in range(raw.shape[1])], axis=1)


def pins(corners: np.ndarray, contact: np.ndarray, rules: ContactRules):
    """Targets (T, C, 3) and per-axis weights (T, C, 3) pinning sole corners
    (T, C, 3) during the contact runs of `contact` (T, C). Height is held fully on
    every contact frame (no float, no sink); the horizontal pin ramps in and out."""
    T, C = contact.shape
    target = corners.copy()
    weight = np.zeros((T, C, 3))
    ramp = max(int(rules.ramp_frames), 0)
    for c in range(C):
        for s, e in _runs(contact[:, c]):
            target[s:e, c, :2] = corners[s:e, c, :2].mean(axis=0)
            target[s:e, c, 2] = 0.0
            w = np.ones(e - s)
            for k in range(min(ramp, (e - s) // 2)):
                w[k] = w[-1 - k] = (k + 1) / (ramp + 1)
            weight[s:e, c, :2] = w[:, None]
            weight[s:e, c, 2] = 1.0
    return target, weight


def stance_metrics(corners: np.ndarray, contact: np.ndarray, fps: float) -> dict:
    """Float and slide of sole corners (T, C, 3) over their contact frames (T, C)."""
    if not contact.any():
        return {"stance_frames": 0, "float_max_cm": 0.0, "float_mean_cm": 0.0, "sink_max_cm": 0.0,
                "slide_mean_cm_s": 0.0, "slide_max_cm_frame": 0.0, "slide_per_stance_max_cm": 0.0}
    z = corners[..., 2][contact]
    both = contact[1:] & contact[:-1]
    step = np.linalg.norm(np.diff(corners[..., :2], axis=0), axis=-1)     # (T-1, C)
    per_run = [float(np.linalg.norm(corners[e - 1, c, :2] - corners[s, c, :2]))
               for c in range(contact.shape[1]) for s, e in _runs(contact[:, c]) if e - s > 1]
    slides = step[both]
    return {"stance_frames": int(contact.any(axis=1).sum()),
            "float_max_cm": round(100 * float(max(z.max(), 0.0)), 2),
            "float_mean_cm": round(100 * float(np.clip(z, 0, None).mean()), 2),
            "sink_max_cm": round(100 * float(max(-z.min(), 0.0)), 2),
            "slide_mean_cm_s": round(100 * float(slides.mean() * fps) if slides.size else 0.0, 2),
            "slide_max_cm_frame": round(100 * float(slides.max()) if slides.size else 0.0, 2),
            "slide_per_stance_max_cm": round(100 * max(per_run, default=0.0), 2)}
