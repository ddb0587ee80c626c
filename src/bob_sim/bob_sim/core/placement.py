"""Where a reference clip lies in the world and in time. ROS-free.

A clip's kinematics are in its own frame (its root path starts where the capture
put it). When a skill starts mid-run, its reference must start where Bob is:
the skill manager picks a clip time and turns and shifts the clip's root path
onto Bob's pelvis (a turn about Z and a horizontal shift, so heights above the
floor and the clip's own tilt stay as recorded). The same placement drives the
simulator's ghost and root, the policy's observation and the script's targets,
and travels as bob_interfaces/ReferenceMotion.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..envs.rotations import heading, quat_mul, quat_rotate, yaw_quat


@dataclass(frozen=True)
class Placement:
    """Clip time `clip_time` at simulation time `start`; clip frame turned by `yaw` about Z, then shifted."""
    clip_time: float = 0.0
    start: float = 0.0
    yaw: float = 0.0
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def unmoved(self) -> bool:
        """The clip's frame is the world's (only the time may be shifted)."""
        return self.yaw == 0.0 and not np.any(self.offset)

    def clip_time_at(self, t: float) -> float:
        return self.clip_time + (t - self.start)

    # -- clip frame -> world ------------------------------------------------------
    # The turn as a matrix and a quaternion, made once: a carried root is placed at
    # every physics step, and building them per call was most of that cost.
    @cached_property
    def _rot_t(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])     # R transposed: v @ R.T

    @cached_property
    def _yaw_q(self) -> np.ndarray:
        return yaw_quat(np.asarray(self.yaw, dtype=float))

    def _q(self, shape=()) -> np.ndarray:
        return np.broadcast_to(self._yaw_q, shape + (4,))

    def vector_to_world(self, v: np.ndarray) -> np.ndarray:
        return np.asarray(v, dtype=float) @ self._rot_t

    def point_to_world(self, p: np.ndarray) -> np.ndarray:
        return self.vector_to_world(p) + self.offset

    def quat_to_world(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return quat_mul(self._q(q.shape[:-1]), q)

    def track_to_world(self, track):
        """A ReferenceTrack (bob_sim.envs.reference) with its root path, bodies and cycle
        offset in the world. Its frames are the same; only where they lie changes."""
        return replace(track, root_pos=self.point_to_world(track.root_pos),
                       root_quat=self.quat_to_world(track.root_quat),
                       root_lin_vel=self.vector_to_world(track.root_lin_vel),
                       root_ang_vel=self.vector_to_world(track.root_ang_vel),
                       body_pos=self.point_to_world(track.body_pos), com=self.point_to_world(track.com),
                       com_vel=self.vector_to_world(track.com_vel),
                       cycle_offset=self.vector_to_world(track.cycle_offset))

    # -- world -> clip frame --------------------------------------------------------
    def inverse(self) -> "Placement":
        """The placement that maps world coordinates back into the clip's frame."""
        inv_q = yaw_quat(np.asarray(-self.yaw, dtype=float))
        return Placement(self.start, self.clip_time, -self.yaw, -quat_rotate(inv_q, np.asarray(self.offset, float)))

    @staticmethod
    def aligning(clip_root_pos, clip_root_quat, root_pos, root_quat, clip_time: float, start: float) -> "Placement":
        """The placement that puts a clip root pose (at `clip_time`) on Bob's pelvis
        (at simulation time `start`): same heading, same spot on the floor."""
        yaw = float(heading(np.asarray(root_quat, float)) - heading(np.asarray(clip_root_quat, float)))
        yaw = float(np.arctan2(np.sin(yaw), np.cos(yaw)))
        turned = quat_rotate(yaw_quat(np.asarray(yaw)), np.asarray(clip_root_pos, float))
        offset = np.asarray(root_pos, float) - turned
        offset[2] = 0.0
        return Placement(float(clip_time), float(start), yaw, offset)
