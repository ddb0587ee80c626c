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

from .kinematics import UrdfKinematics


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


def tf_tree(kin: UrdfKinematics, root_pos, root_quat, joint_names, joint_pos, t, prefix: str = "") -> list:
    """Every edge of Bob's TF tree: world -> root link, then each URDF joint."""
    root = np.eye(4)
    root[:3, 3] = root_pos
    root[:3, :3] = quat_to_matrix(root_quat)
    out = [transform("world", kin.root, t, root, prefix)]
    out += [transform(parent, child, t, mat, prefix)
            for parent, child, mat in kin.joint_transforms(dict(zip(joint_names, joint_pos)))]
    return out
