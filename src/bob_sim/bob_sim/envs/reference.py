"""A clip's reference kinematics at the control rate, precomputed for every frame.

The clip is resampled to the control rate (30 Hz) once; every control step then
advances one frame, so the environment reads arrays instead of interpolating.
Looping clips continue cycle after cycle with the root shifted by the cycle's
displacement (DeepMimic's cycle offset).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from bob_description.model import BobLayout
from bob_retarget.clip import Clip
from bob_retarget.sampler import ClipSampler


@dataclass
class ReferenceTrack:
    name: str
    loop: bool
    num_frames: int           # frames in one cycle (a loop's last frame is the next cycle's first)
    dt: float
    cycle_offset: np.ndarray  # (3,) root displacement per cycle
    root_pos: np.ndarray      # (F, 3)
    root_quat: np.ndarray     # (F, 4)
    root_lin_vel: np.ndarray  # (F, 3)
    root_ang_vel: np.ndarray  # (F, 3)
    joint_pos: np.ndarray     # (F, J)
    joint_vel: np.ndarray     # (F, J)
    body_pos: np.ndarray      # (F, B, 3)
    com: np.ndarray           # (F, 3)
    com_vel: np.ndarray       # (F, 3)

    @classmethod
    def build(cls, clip: Clip, model: mujoco.MjModel, layout: BobLayout, control_dt: float) -> "ReferenceTrack":
        sampler = ClipSampler(clip)
        n = max(2, int(round(clip.duration / control_dt)))
        count = n + 1
        times = np.arange(count) * control_dt
        poses = [sampler.sample(t if clip.loop else min(t, clip.duration)) for t in times]
        root_pos = np.array([p.root_pos for p in poses])
        root_quat = np.array([p.root_quat for p in poses])
        joint_pos = np.array([p.joint_pos for p in poses])
        data = mujoco.MjData(model)
        body_pos = np.empty((count, len(layout.body_ids), 3))
        com = np.empty((count, 3))
        pelvis = model.body("pelvis").id
        for i in range(count):
            a = layout.root_qpos
            data.qpos[a:a + 3], data.qpos[a + 3:a + 7] = root_pos[i], root_quat[i]
            data.qpos[layout.qpos_idx] = joint_pos[i]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            body_pos[i] = data.xpos[layout.body_ids]
            com[i] = data.subtree_com[pelvis]
        com_vel = np.gradient(com, control_dt, axis=0)
        if clip.loop:
            # Central difference across the seam: frame n is the next cycle's frame 0.
            com_vel[0] = com_vel[-1] = (com[1] - (com[-2] - sampler.cycle_offset)) / (2 * control_dt)
        return cls(name=clip.name, loop=clip.loop, num_frames=n if clip.loop else count, dt=control_dt,
                   cycle_offset=sampler.cycle_offset.copy(),
                   root_pos=root_pos, root_quat=root_quat,
                   root_lin_vel=np.array([p.root_lin_vel for p in poses]),
                   root_ang_vel=np.array([p.root_ang_vel for p in poses]),
                   joint_pos=joint_pos, joint_vel=np.array([p.joint_vel for p in poses]),
                   body_pos=body_pos, com=com, com_vel=com_vel)

    def index(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(frame within the cycle, cycle number) for absolute frame counts."""
        if self.loop:
            return frame % self.num_frames, frame // self.num_frames
        return np.minimum(frame, self.num_frames - 1), np.zeros_like(frame)

    def phase(self, frame: np.ndarray) -> np.ndarray:
        i, _ = self.index(frame)
        return i / self.num_frames if self.loop else i / max(self.num_frames - 1, 1)

    def offset(self, frame: np.ndarray) -> np.ndarray:
        """(N, 3) root shift of each absolute frame's cycle."""
        _, cycle = self.index(frame)
        return cycle[:, None] * self.cycle_offset[None, :]
