"""The simulator core's state and events as ROS messages (geometry: bob_description.ros.tf)."""
from __future__ import annotations

import array

import numpy as np

from bob_description.ros.tf import point, stamp
from bob_interfaces.msg import BobState, TaskEvent

from ..core.simulator import SimState
from ..core.tasks import Event


def state_msg(s: SimState, joint_names, body_names) -> BobState:
    """A fresh BobState for a state (StateMessages refills one instead)."""
    return StateMessages(joint_names, body_names).fill(s)


class StateMessages:
    """state_msg for a node that publishes a state every control step: one BobState
    refilled in place (rclpy serializes at publish, so refilling after publishing is
    safe)."""

    def __init__(self, joint_names, body_names):
        self.msg = state_msg_template(joint_names, body_names)

    def fill(self, s: SimState) -> BobState:
        msg = self.msg
        msg.header.stamp = stamp(s.time)
        msg.step, msg.episode = s.step, s.episode
        _set(msg.root_pose.position, s.root_pos)
        o = msg.root_pose.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in s.root_quat)
        _set(msg.root_twist.linear, s.root_lin_vel)
        _set(msg.root_twist.angular, s.root_ang_vel)
        msg.joint_positions = floats(s.joint_pos)
        msg.joint_velocities = floats(s.joint_vel)
        msg.body_positions = floats(s.body_pos)
        msg.body_orientations = floats(s.body_quat[:, [1, 2, 3, 0]])     # w, x, y, z -> x, y, z, w
        msg.body_linear_velocities = floats(s.body_lin_vel)
        msg.body_angular_velocities = floats(s.body_ang_vel)
        msg.body_ground_contact = [bool(c) for c in s.body_contact]
        _set(msg.com, s.com)
        _set(msg.com_velocity, s.com_vel)
        msg.fallen = bool(s.fallen)
        msg.goal_id = s.goal_id
        return msg


def floats(a) -> array.array:
    """A float64[] field's value from a numpy array, flattened: array.array('d') is
    what rosidl stores and takes without checking element by element."""
    return array.array("d", np.ascontiguousarray(a, dtype=np.float64).tobytes())


def body_rows(field, width: int) -> np.ndarray:
    """A flat per-body float64[] field of BobState (from a message or a bag) as an
    (n_bodies, width) array."""
    a = np.asarray(field, dtype=np.float64)
    if a.size % width:
        raise ValueError(f"a per-body BobState array of {a.size} values is not {width} per body")
    return a.reshape(-1, width)


def _set(v, xyz) -> None:
    v.x, v.y, v.z = (float(a) for a in xyz)


def state_msg_template(joint_names, body_names) -> BobState:
    msg = BobState()
    msg.header.frame_id = "world"
    msg.joint_names = list(joint_names)
    msg.body_names = list(body_names)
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
