"""Batched rotation helpers on (..., 4) quaternions in MuJoCo's (w, x, y, z) order."""
from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross moves axes and broadcasts generically: twice as slow here (128 x 15
    # vectors), and it was the largest numpy cost of the env step and the policy node.
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def heading(q: np.ndarray) -> np.ndarray:
    """Yaw angle of the body's forward (x) axis in the world's XY plane."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    fx = 1 - 2 * (y * y + z * z)
    fy = 2 * (x * y + z * w)
    return np.arctan2(fy, fx)


def rotate_yaw(yaw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (N, ..., 3) about the vertical by angles yaw (N,): the same as
    quat_rotate(yaw_quat(yaw), v), at a third of the cost (the heading-frame
    transforms of every body, every step, are most of the env's own time)."""
    yaw = np.asarray(yaw).reshape(np.shape(yaw) + (1,) * (v.ndim - 1 - np.ndim(yaw)))
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = v[..., 0], v[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, v[..., 2]], axis=-1)


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    half = 0.5 * yaw
    return np.stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)], -1)


def quat_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, pi] of unit quaternions."""
    return 2.0 * np.arccos(np.clip(np.abs(q[..., 0]), 0.0, 1.0))


def tangent_normal(q: np.ndarray) -> np.ndarray:
    """A continuous 6-number encoding of an orientation: its x and z axes."""
    m = quat_to_mat(q)
    return np.concatenate([m[..., :, 0], m[..., :, 2]], axis=-1)
