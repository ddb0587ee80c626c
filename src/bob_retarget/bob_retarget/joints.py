"""Bob's joint rotations <-> his hinge angles.

A three-hinge joint's local rotation is R = R(a1, h1) @ R(a2, h2) @ R(a3, h3) in
the spec's hinge order (what MuJoCo and the URDF compose); decomposing is an
intrinsic Euler decomposition (scipy), with axis signs applied. Tracks are
unwrapped over time so an Euler flip near gimbal lock never reaches a clip as a
2*pi jump, then clamped to the joint's range.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bob_description.spec import BobSpec, Link


def _order_and_signs(link: Link) -> tuple[str, np.ndarray]:
    order = "".join(h.axis_name.lstrip("-").upper() for h in link.hinges)
    signs = np.array([-1.0 if h.axis_name.startswith("-") else 1.0 for h in link.hinges])
    return order, signs


def compose(link: Link, angles: np.ndarray) -> np.ndarray:
    """(T, n) hinge angles -> (T, 3, 3) local rotations."""
    order, signs = _order_and_signs(link)
    angles = np.atleast_2d(angles) * signs
    if len(order) == 1:
        axis = np.zeros((len(angles), 3))
        axis[:, "XYZ".index(order)] = angles[:, 0]
        return Rotation.from_rotvec(axis).as_matrix()
    return Rotation.from_euler(order, angles).as_matrix()


def decompose(link: Link, rotations: np.ndarray, unwrap: bool = True) -> np.ndarray:
    """(T, 3, 3) local rotations -> (T, n) hinge angles (not yet clamped).

    For a one-hinge joint the rotation is projected onto its axis (the swing
    about other axes, which a knee cannot make, is dropped).
    """
    order, signs = _order_and_signs(link)
    rot = Rotation.from_matrix(rotations)
    if len(order) == 1:
        rotvec = rot.as_rotvec()
        angles = rotvec[:, ["XYZ".index(order)]]
    else:
        with np.errstate(all="ignore"):
            angles = rot.as_euler(order)
    if unwrap:
        angles = np.unwrap(angles, axis=0)
        # Unwrapping can leave a whole track shifted by 2*pi; bring its mean into (-pi, pi].
        shift = np.round(angles.mean(axis=0) / (2 * np.pi)) * 2 * np.pi
        angles = angles - shift
    return angles * signs


def clamp_to_limits(spec: BobSpec, joint_pos: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """Clamp (T, J) canonical angles into the joint ranges; report the worst excess per joint (rad)."""
    lo = np.array([h.range[0] for h in spec.hinges])
    hi = np.array([h.range[1] for h in spec.hinges])
    excess = np.maximum(lo - joint_pos, joint_pos - hi).max(axis=0)
    report = {name: float(e) for name, e in zip(spec.joint_names, excess) if e > 1e-9}
    return np.clip(joint_pos, lo, hi), report


def actuated_links(spec: BobSpec) -> list[Link]:
    return [link for link in spec.links if link.hinges]


def flip_frames(joint_pos: np.ndarray, spec: BobSpec, max_step: float) -> list[int]:
    """Frames t (>= 1) where some 3-hinge joint's angles step more than max_step
    while its rotation steps less than half as much: an Euler branch flip."""
    out = set()
    col = 0
    for link in actuated_links(spec):
        k = len(link.hinges)
        if k == 3:
            a = joint_pos[:, col:col + 3]
            step = np.abs(np.diff(a, axis=0)).max(axis=1)
            cand = np.nonzero(step > max_step)[0]
            if cand.size:
                Rm = compose(link, a)
                rot_step = Rotation.from_matrix(np.swapaxes(Rm[cand], -1, -2) @ Rm[cand + 1]).magnitude()
                out.update(int(t) + 1 for t, rs, st in zip(cand, rot_step, step[cand]) if rs < 0.5 * st)
        col += k
    return sorted(out)
