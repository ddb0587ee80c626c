"""Bob's observation vector, shared by training and the policy node.

Heading-invariant (everything in the pelvis heading frame), so a policy works
wherever and whichever way Bob faces:
  root height (1), root orientation as two axes (6), root linear and angular
  velocity (6), joint positions (J) and velocities x 0.1 (J), body positions
  relative to the root (3 x (B-1)), phase as cos/sin (2), and the reference's next
  frame: joint positions (J), root position relative to the root (3) and its
  orientation axes (6).
"""
from __future__ import annotations

import numpy as np

from bob_description.model import BobLayout

from .batch import SensorLayout
from .reference import ReferenceTrack
from .rotations import heading, quat_mul, quat_rotate, rotate_yaw, tangent_normal, yaw_quat


class ObservationBuilder:
    def __init__(self, layout: BobLayout, sensors: SensorLayout, ref: ReferenceTrack | None,
                 reference: bool = True):
        """`reference`: False for a policy that follows no clip (an adversarial prior's):
        Bob's own state only, the first part of the imitation observation."""
        self.layout, self.s, self.ref = layout, sensors, ref
        self.reference = reference
        j, b = layout.num_joints, len(layout.body_ids)
        self.size = 1 + 6 + 6 + 2 * j + 3 * (b - 1) + ((2 + j + 3 + 6) if reference else 0)

    def build(self, qpos: np.ndarray, qvel: np.ndarray, sensors: np.ndarray, frame: np.ndarray,
              targets: dict | None = None) -> np.ndarray:
        """From the batched simulator's arrays (MuJoCo qpos/qvel, sensordata); `targets`:
        the reference's next frame where the source is not this builder's one track."""
        lay, s = self.layout, self.s
        a, v = lay.root_qpos, lay.root_qvel
        root_quat = qpos[:, a + 3:a + 7]
        return self.from_targets(root_pos=qpos[:, a:a + 3], root_quat=root_quat,
                                 root_lin_vel=qvel[:, v:v + 3],
                                 root_ang_vel=quat_rotate(root_quat, qvel[:, v + 3:v + 6]),
                                 joint_pos=qpos[:, lay.qpos_idx], joint_vel=qvel[:, lay.qvel_idx],
                                 body_pos=sensors[:, s.body_pos],
                                 targets=(next_targets(self.ref, frame) if targets is None and self.reference
                                          else targets))

    def from_state(self, root_pos, root_quat, root_lin_vel, root_ang_vel, joint_pos, joint_vel, body_pos,
                   frame) -> np.ndarray:
        """From Bob's state in world terms (what /bob/state carries); velocities in the world frame."""
        return self.from_targets(root_pos, root_quat, root_lin_vel, root_ang_vel, joint_pos, joint_vel, body_pos,
                                 next_targets(self.ref, frame))

    def from_targets(self, root_pos, root_quat, root_lin_vel, root_ang_vel, joint_pos, joint_vel, body_pos,
                     targets: dict) -> np.ndarray:
        """The same, with the reference's next frame given (`next_targets`: phase, joint
        positions, world root position and orientation), as a multi-clip source gives it;
        None: no reference part (a policy that follows no clip)."""
        n = root_pos.shape[0]
        yaw = -heading(root_quat)
        inv = yaw_quat(yaw)
        local_quat = quat_mul(inv, root_quat)
        lin = rotate_yaw(yaw, root_lin_vel)
        ang = rotate_yaw(yaw, root_ang_vel)
        body = rotate_yaw(yaw, body_pos[:, 1:] - root_pos[:, None, :])
        own = [root_pos[:, 2:3], tangent_normal(local_quat), lin, ang, joint_pos, 0.1 * joint_vel, body.reshape(n, -1)]
        if targets is None:
            return np.concatenate(own, axis=1)
        phase = 2 * np.pi * targets["phase"]
        ref_root = targets["root_pos"] - root_pos
        ref_quat = quat_mul(inv, targets["root_quat"])
        return np.concatenate(own + [np.cos(phase)[:, None], np.sin(phase)[:, None],
                                     targets["joint_pos"], rotate_yaw(yaw, ref_root), tangent_normal(ref_quat)], axis=1)


def next_targets(ref: ReferenceTrack, frame: np.ndarray) -> dict:
    """What the observation shows of the reference: the phase at absolute `frame`, and
    its next frame's joint positions and root pose (world frame, cycles carried on)."""
    i_next, _ = ref.index(frame + 1)
    return {"phase": ref.phase(frame), "joint_pos": ref.joint_pos[i_next],
            "root_pos": ref.root_pos[i_next] + ref.offset(frame + 1), "root_quat": ref.root_quat[i_next]}
