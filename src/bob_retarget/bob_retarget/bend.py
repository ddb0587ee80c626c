"""Turning clips from a straight one: the walk's root path bent into a circle.

The adversarial prior's dataset must cover turning both ways at 45 deg/s or more,
and no shipped capture turns steadily. A looping clip of period T is repeated N
times and its root is turned about the vertical at a constant rate
w = +-2 pi / (N T): the heading turns by w t, every step of the root path turns
with it, the joints stay as captured. After N cycles the path closes on itself (a
circle of radius v / w), so the bent clip loops again, with no cycle offset. N is
the smallest count that turns at least `min_rate` (walk: T = 1.27 s, N = 6 gives
47 deg/s and a radius of about 1.5 m).

Why bend rather than retarget turning captures: the CMU turns are short, varied and
one-shot (a looping specialist needs a steady gait), while the bent walk keeps the
walk's own style, so the dataset's straight and turning motion are one style.
What bending does not model: the lean into the turn and the feet's slight skate
(the stance foot turns with the path); the specialist's physics absorbs both.
"""
from __future__ import annotations

import math

import numpy as np

from .clip import Clip


def _yaw_quat(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle / 2), np.zeros_like(angle), np.zeros_like(angle), np.sin(angle / 2)], axis=-1)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def cycles_for(clip: Clip, min_rate_deg: float) -> int:
    """The most cycles whose full circle still turns at `min_rate_deg` or faster."""
    return max(1, int(math.floor(360.0 / (min_rate_deg * clip.duration))))


def bend(clip: Clip, direction: str, min_rate_deg: float = 45.0, name: str | None = None) -> Clip:
    """A looping clip bent into a circle turning `direction` ("left": counter-clockwise
    seen from above, "right": clockwise) at 360 / (N T) deg/s, N = cycles_for(...)."""
    if not clip.loop:
        raise ValueError(f"clip {clip.name!r} does not loop: only a steady cycle can be bent into a circle")
    if direction not in ("left", "right"):
        raise ValueError(f"direction {direction!r}: expected 'left' or 'right'")
    n = cycles_for(clip, min_rate_deg)
    period = clip.num_frames - 1                     # a loop's last frame is the next cycle's first
    total = n * period
    idx = np.arange(total + 1) % period
    cycle = np.arange(total + 1) // period
    step = clip.root_pos[-1] - clip.root_pos[0]      # the root's displacement per cycle
    pos = clip.root_pos[idx] + cycle[:, None] * np.array([step[0], step[1], 0.0])
    sign = 1.0 if direction == "left" else -1.0
    rate = sign * 2.0 * math.pi / (total * clip.dt)  # rad/s
    turn = rate * np.arange(total + 1) * clip.dt
    # Each step of the straight path, turned by the heading reached there: the path bends.
    delta = np.diff(pos[:, :2], axis=0)
    mid = 0.5 * (turn[1:] + turn[:-1])
    c, s = np.cos(mid), np.sin(mid)
    turned = np.stack([c * delta[:, 0] - s * delta[:, 1], s * delta[:, 0] + c * delta[:, 1]], axis=1)
    xy = np.concatenate([pos[:1, :2], pos[:1, :2] + np.cumsum(turned, axis=0)])
    xy[-1] = xy[0]                                  # the circle closes: spread its tiny residual
    residual = (pos[:1, :2] + np.cumsum(turned, axis=0))[-1] - pos[0, :2]
    xy -= np.linspace(0.0, 1.0, total + 1)[:, None] * residual
    xy[-1] = xy[0]
    root_pos = np.concatenate([xy, pos[:, 2:3]], axis=1)
    root_quat = _quat_mul(_yaw_quat(turn), clip.root_quat[idx])
    root_quat[-1] = root_quat[0]
    out = Clip(name=name or f"{clip.name}_turn_{direction}", fps=clip.fps, loop=True,
               joint_names=list(clip.joint_names), root_pos=root_pos, root_quat=root_quat,
               joint_pos=clip.joint_pos[idx].copy(),
               provenance={**clip.provenance, "bent": {"from": clip.name, "direction": direction, "cycles": n,
                                                       "rate_deg_s": math.degrees(rate),
                                                       "radius_m": float(np.linalg.norm(step[:2]) * n
                                                                         / (2 * math.pi))}})
    return out.finalize()
