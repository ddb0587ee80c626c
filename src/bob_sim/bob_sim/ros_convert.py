"""Conversions between the simulator core's arrays and ROS messages."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion, TransformStamped, Vector3

from bob_interfaces.msg import BobState, TaskEvent

from .simulator import SimState
from .tasks import Event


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
    p, q = mat[:3, 3], matrix_to_quat_wxyz(mat[:3, :3])
    msg.transform.translation = vector(p)
    msg.transform.rotation = quaternion(q)
    return msg


def state_msg(s: SimState, joint_names, body_names) -> BobState:
    msg = BobState()
    msg.header.stamp = stamp(s.time)
    msg.header.frame_id = "world"
    msg.step = s.step
    msg.episode = s.episode
    msg.root_pose = pose(s.root_pos, s.root_quat)
    msg.root_twist.linear = vector(s.root_lin_vel)
    msg.root_twist.angular = vector(s.root_ang_vel)
    msg.joint_names = list(joint_names)
    msg.joint_positions = s.joint_pos.tolist()
    msg.joint_velocities = s.joint_vel.tolist()
    msg.body_names = list(body_names)
    msg.body_poses = [pose(p, q) for p, q in zip(s.body_pos, s.body_quat)]
    msg.body_linear_velocities = [vector(v) for v in s.body_lin_vel]
    msg.body_angular_velocities = [vector(v) for v in s.body_ang_vel]
    msg.body_ground_contact = [bool(c) for c in s.body_contact]
    msg.com = point(s.com)
    msg.com_velocity = vector(s.com_vel)
    msg.fallen = bool(s.fallen)
    return msg


def event_msg(e: Event, t: float, source: str) -> TaskEvent:
    msg = TaskEvent()
    msg.header.stamp = stamp(t)
    msg.header.frame_id = "world"
    msg.type = int(e.type)
    msg.source = source
    msg.goal_id = e.goal_id
    msg.detail = e.detail
    msg.position = point(e.position)
    msg.value = float(e.value)
    return msg
