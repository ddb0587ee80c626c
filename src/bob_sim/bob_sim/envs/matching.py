"""The reference frame nearest to Bob's pose: how a skill switch picks where the new
skill's reference starts, shared by the skill manager (bob_policy.skills.manager) and the
training env's transition starts (transitions.py), so a policy trains on the
switches the app makes."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .reference import ReferenceTrack
from .rotations import heading, rotate_yaw


def local_bodies(body_pos: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
    """Points (..., B, 3) in the pelvis heading frame (yaw removed), origin at the pelvis."""
    return rotate_yaw(-heading(root_quat), body_pos - root_pos[..., None, :])


class FrameMatcher:
    """Distance of a pose to reference frames: mean body-position distance in the
    heading frame plus `velocity_weight` x the root velocity difference in that frame."""

    def __init__(self, track: ReferenceTrack, frames: Sequence[int], velocity_weight: float):
        self.track = track
        self.frames = np.asarray(frames, dtype=int)
        t, f = track, self.frames
        self.bodies = local_bodies(t.body_pos[f], t.root_pos[f], t.root_quat[f])
        self.vel = rotate_yaw(-heading(t.root_quat[f]), t.root_lin_vel[f])
        self.w = velocity_weight

    def distances(self, body_pos, root_pos, root_quat, root_lin_vel) -> np.ndarray:
        """(N, F) for N poses (arrays with a leading N), or (F,) for one."""
        bodies = local_bodies(body_pos, root_pos, root_quat)
        vel = rotate_yaw(-heading(root_quat), root_lin_vel)
        pose = np.linalg.norm(self.bodies - bodies[..., None, :, :], axis=-1).mean(-1)
        return pose + self.w * np.linalg.norm(self.vel - vel[..., None, :], axis=-1)

    def nearest(self, body_pos, root_pos, root_quat, root_lin_vel) -> tuple[np.ndarray, np.ndarray]:
        """(frame, distance) of the nearest frame per pose."""
        d = self.distances(body_pos, root_pos, root_quat, root_lin_vel)
        i = np.argmin(d, axis=-1)
        return self.frames[i], np.take_along_axis(d, np.expand_dims(i, -1), -1)[..., 0]
