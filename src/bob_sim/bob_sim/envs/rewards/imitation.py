"""DeepMimic's imitation terms: pose, velocity, end effectors, root and centre of mass.

Each compares Bob with the reference at the same frame (`StepState`: both states,
and both sets of bodies in their own heading frames) and returns exp(-scale * err).
"""
from __future__ import annotations

import numpy as np

from ..rotations import quat_angle, quat_conj, quat_mul
from . import reward_term


def root_rotation_error(step) -> np.ndarray:
    """Squared angle between Bob's and the reference's root orientation, once per step
    (the pose and root terms share it)."""
    if step.cache.get("root_rot_err") is None:
        step.cache["root_rot_err"] = quat_angle(quat_mul(step.bob["root_quat"],
                                                         quat_conj(step.ref["root_quat"]))) ** 2
    return step.cache["root_rot_err"]


@reward_term("pose")
def pose(step, scale: float) -> np.ndarray:
    w = step.joint_weights
    err = ((step.bob["joint_pos"] - step.ref["joint_pos"]) ** 2 * w).sum(1) * 3 + root_rotation_error(step)
    return np.exp(-scale * err)


@reward_term("velocity")
def velocity(step, scale: float) -> np.ndarray:
    w = step.joint_weights
    err = ((step.bob["joint_vel"] - step.ref["joint_vel"]) ** 2 * w).sum(1) * 3
    return np.exp(-scale * err)


@reward_term("end_effector")
def end_effector(step, scale: float) -> np.ndarray:
    ee = step.end_effectors
    return np.exp(-scale * ((step.bob["local"][:, ee] - step.ref["local"][:, ee]) ** 2).sum((1, 2)))


@reward_term("root")
def root(step, scale: float) -> np.ndarray:
    cur, ref = step.bob, step.ref
    err = (((cur["root_pos"] - ref["root_pos"]) ** 2).sum(1) + 0.1 * root_rotation_error(step)
           + 0.01 * ((cur["root_lin_vel"] - ref["root_lin_vel"]) ** 2).sum(1)
           + 0.001 * ((cur["root_ang_vel"] - ref["root_ang_vel"]) ** 2).sum(1))
    return np.exp(-scale * err)


@reward_term("com")
def com(step, scale: float) -> np.ndarray:
    return np.exp(-scale * ((step.bob["com_vel"] - step.ref["com_vel"]) ** 2).sum(1))
