"""The simulator core's state and events as ROS messages (geometry: bob_description.ros_tf)."""
from __future__ import annotations

from bob_description.ros_tf import point, pose, stamp, vector
from bob_interfaces.msg import BobState, TaskEvent

from .simulator import SimState
from .tasks import Event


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
