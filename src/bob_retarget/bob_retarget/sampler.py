"""Reference kinematics of a clip at any time, looping with the root carried forward.

For a looping clip, cycle k is the clip shifted horizontally by k times the
clip's net displacement (DeepMimic's cycle offset), so a walk keeps walking.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .clip import Clip


@dataclass(frozen=True)
class ReferencePose:
    root_pos: np.ndarray      # (3,)
    root_quat: np.ndarray     # (4,) w, x, y, z
    joint_pos: np.ndarray     # (J,)
    root_lin_vel: np.ndarray  # (3,)
    root_ang_vel: np.ndarray  # (3,)
    joint_vel: np.ndarray     # (J,)
    phase: float              # [0, 1) within the cycle
    cycle: int


def _slerp(q0: np.ndarray, q1: np.ndarray, a: float) -> np.ndarray:
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + a * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(d)
    return (np.sin((1 - a) * theta) * q0 + np.sin(a * theta) * q1) / np.sin(theta)


class ClipSampler:
    def __init__(self, clip: Clip):
        self.clip = clip
        self.cycle_offset = np.zeros(3)
        if clip.loop:
            self.cycle_offset[:2] = clip.root_pos[-1, :2] - clip.root_pos[0, :2]

    def sample(self, t: float) -> ReferencePose:
        c = self.clip
        duration = c.duration
        if c.loop:
            cycle = int(np.floor(t / duration))
            local = t - cycle * duration
        else:
            cycle, local = 0, min(max(t, 0.0), duration)
        x = local * c.fps
        i = min(int(np.floor(x)), c.num_frames - 2)
        a = float(np.clip(x - i, 0.0, 1.0))

        def lerp(arr):
            return (1 - a) * arr[i] + a * arr[i + 1]

        return ReferencePose(root_pos=lerp(c.root_pos) + cycle * self.cycle_offset,
                             root_quat=_slerp(c.root_quat[i], c.root_quat[i + 1], a),
                             joint_pos=lerp(c.joint_pos), root_lin_vel=lerp(c.root_lin_vel),
                             root_ang_vel=lerp(c.root_ang_vel), joint_vel=lerp(c.joint_vel),
                             phase=local / duration, cycle=cycle)
