"""ROS messages for Bob's kinematics: geometry conversions and the /tf tree.

What robot_state_publisher does (a TransformStamped per URDF joint from joint
positions) plus the floating base `world -> pelvis`, for every node that shows
a Bob: the simulator (Bob and the reference ghost) and the retarget node
(a clip played back). Imports rclpy message types: node-side code only.
"""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion, TransformStamped, Vector3

from ..kinematics import UrdfKinematics


def stamp(t: float) -> Time:
    ns = int(round(t * 1e9))          # round once, then split: 5.9999999999 s is 6 s, not 5 s
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_to_sec(s: Time) -> float:
    return s.sec + s.nanosec * 1e-9


def point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def vector(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def quaternion(q_wxyz) -> Quaternion:
    return Quaternion(w=float(q_wxyz[0]), x=float(q_wxyz[1]), y=float(q_wxyz[2]), z=float(q_wxyz[3]))


def pose(p, q_wxyz) -> Pose:
    return Pose(position=point(p), orientation=quaternion(q_wxyz))


def quat_to_matrix(q_wxyz) -> np.ndarray:
    w, x, y, z = q_wxyz
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat_wxyz(r: np.ndarray) -> np.ndarray:
    """Rotation matrix -> unit quaternion (w, x, y, z), numerically robust (Shepperd)."""
    m = r
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    return q / np.linalg.norm(q)


def transform(parent: str, child: str, t, mat: np.ndarray, prefix: str = "") -> TransformStamped:
    """A TF edge from a 4x4 pose; `prefix` namespaces both frames except 'world'."""
    msg = TransformStamped()
    msg.header.stamp = t
    msg.header.frame_id = parent if parent == "world" else prefix + parent
    msg.child_frame_id = prefix + child
    msg.transform.translation = vector(mat[:3, 3])
    msg.transform.rotation = quaternion(matrix_to_quat_wxyz(mat[:3, :3]))
    return msg


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)


class TfTree:
    """Bob's TF edges (world -> root link, then each URDF joint) for one joint order,
    made for a node that publishes them every control step: all hinge rotations in one
    vectorized pass, and the same TransformStamped messages refilled each call (a fresh
    one costs about 17 us in rclpy, 31 of them per Bob; rclpy serializes a message when
    it is published, so refilling it for the next step is safe). The list returned is
    the builder's own: publish it before the next call."""

    def __init__(self, kin: UrdfKinematics, joint_names, prefix: str = ""):
        joints = kin.ordered_joints
        index = {n: i for i, n in enumerate(joint_names)}
        self.index = np.array([index.get(j.name, -1) for j in joints])
        self.revolute = np.array([j.type in ("revolute", "continuous") for j in joints], dtype=float)
        self.prismatic = np.array([j.type == "prismatic" for j in joints])
        self.axis = np.array([j.axis for j in joints])
        self.origin_t = np.array([j.origin[:3, 3] for j in joints])
        self.origin_r = np.array([j.origin[:3, :3] for j in joints])
        self.origin_q = np.array([matrix_to_quat_wxyz(j.origin[:3, :3]) for j in joints])
        self.messages = [self._edge("world", kin.root, prefix)] + [self._edge(j.parent, j.child, prefix)
                                                                  for j in joints]

    @staticmethod
    def _edge(parent: str, child: str, prefix: str) -> TransformStamped:
        msg = TransformStamped()
        msg.header.frame_id = parent if parent == "world" else prefix + parent
        msg.child_frame_id = prefix + child
        return msg

    def edges(self, root_pos, root_quat, joint_pos, t) -> list:
        pos = np.asarray(joint_pos, dtype=float)
        q = np.where(self.index >= 0, pos[np.maximum(self.index, 0)], 0.0)
        half = 0.5 * q * self.revolute
        motion = np.concatenate([np.cos(half)[:, None], self.axis * np.sin(half)[:, None]], axis=1)
        rot = _quat_mul(self.origin_q, motion)
        trans = self.origin_t.copy()
        if self.prismatic.any():
            m = self.prismatic
            trans[m] += np.einsum("eij,ej->ei", self.origin_r[m], self.axis[m] * q[m, None])
        rq = np.asarray(root_quat, dtype=float)
        rows = [(tuple(float(v) for v in root_pos), tuple((rq / np.linalg.norm(rq)).tolist()))]
        rows += list(zip(map(tuple, trans.tolist()), map(tuple, rot.tolist())))
        for msg, ((x, y, z), (qw, qx, qy, qz)) in zip(self.messages, rows):
            msg.header.stamp = t
            tr, r = msg.transform.translation, msg.transform.rotation
            tr.x, tr.y, tr.z = x, y, z
            r.w, r.x, r.y, r.z = qw, qx, qy, qz
        return self.messages


def tf_tree(kin: UrdfKinematics, root_pos, root_quat, joint_names, joint_pos, t, prefix: str = "") -> list:
    """Every edge of Bob's TF tree: world -> root link, then each URDF joint (fresh messages)."""
    return TfTree(kin, joint_names, prefix).edges(root_pos, root_quat, joint_pos, t)
