"""What a discriminator sees of Bob: DeepMimic's AMP observation, ROS-free.

For one state: root height (1), root orientation as two axes, in the heading
frame (6), joint angles (J: every joint of Bob is a hinge), the end effectors
(feet and hands) relative to the root in the heading frame (12), root linear and
angular velocity in the heading frame (6), joint velocities (J). A pair (s, s')
is both states in the heading frame of the later one, as DeepMimic builds it, so
the pair tells how Bob turned and moved between them. APP's pairs are (s, a):
the state's features and the absolute PD targets the simulator received.
"""
from __future__ import annotations

import numpy as np

from bob_sim.envs.rotations import heading, quat_mul, rotate_yaw, tangent_normal, yaw_quat

END_EFFECTORS = ("right_foot", "left_foot", "right_hand", "left_hand")
STATE_KEYS = ("root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "joint_pos", "joint_vel", "body_pos")


def state_size(num_joints: int) -> int:
    return 1 + 6 + num_joints + 3 * len(END_EFFECTORS) + 6 + num_joints


def state_features(state: dict, end_effectors: np.ndarray, yaw: np.ndarray | None = None) -> np.ndarray:
    """(N, state_size): one state per row, in the heading frame `yaw` (default: its own)
    -- world-frame velocities in, as BobState and the env's bob_state() give them."""
    root_pos, root_quat = state["root_pos"], state["root_quat"]
    yaw = -heading(root_quat) if yaw is None else yaw
    local = quat_mul(yaw_quat(yaw), root_quat)
    ee = rotate_yaw(yaw, state["body_pos"][:, end_effectors] - root_pos[:, None, :])
    return np.concatenate([root_pos[:, 2:3], tangent_normal(local), state["joint_pos"],
                           ee.reshape(len(root_pos), -1), rotate_yaw(yaw, state["root_lin_vel"]),
                           rotate_yaw(yaw, state["root_ang_vel"]), state["joint_vel"]], axis=1)


def pair_features(before: dict, after: dict, end_effectors: np.ndarray) -> np.ndarray:
    """AMP's (s, s'): both states in the heading frame of the later one."""
    yaw = -heading(after["root_quat"])
    # The earlier state's root height and end effectors stay its own; its orientation and
    # velocities are turned into the later heading, so the pair carries the turn.
    return np.concatenate([state_features(before, end_effectors, yaw), state_features(after, end_effectors, yaw)],
                          axis=1)


def end_effector_index(body_names) -> np.ndarray:
    return np.array([list(body_names).index(n) for n in END_EFFECTORS])


def clip_pairs(track, rng: np.random.Generator, n: int, end_effectors: np.ndarray) -> np.ndarray:
    """AMP's dataset: n pairs (frame t - 1, t) at random times of a reference track
    (bob_sim.envs.reference.ReferenceTrack at the control rate), looping clips
    across their seam."""
    last = track.num_frames if track.loop else track.num_frames - 1
    t = rng.integers(1, last + 1, size=n)
    i1, c1 = track.index(t)
    i0, c0 = track.index(t - 1)

    def state(i, c):
        off = c[:, None] * track.cycle_offset[None, :]
        return {"root_pos": track.root_pos[i] + off, "root_quat": track.root_quat[i],
                "root_lin_vel": track.root_lin_vel[i], "root_ang_vel": track.root_ang_vel[i],
                "joint_pos": track.joint_pos[i], "joint_vel": track.joint_vel[i],
                "body_pos": track.body_pos[i] + off[:, None, :]}
    return pair_features(state(i0, c0), state(i1, c1), end_effectors)
