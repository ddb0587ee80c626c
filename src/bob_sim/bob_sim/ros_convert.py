"""The simulator core's state and events as ROS messages (geometry: bob_description.ros_tf)."""
from __future__ import annotations

from bob_description.ros_tf import point, pose, stamp, vector
from bob_interfaces.msg import BobState, TaskEvent

from .simulator import SimState
from .tasks import Event


def state_msg(s: SimState, joint_names, body_names) -> BobState:
    """A fresh BobState for a state (StateMessages refills one instead)."""
    return StateMessages(joint_names, body_names).fill(s)


class StateMessages:
    """state_msg for a node that publishes a state every control step: one BobState
    refilled in place (its 15 poses and 30 vectors cost more to create than to fill;
    rclpy serializes at publish, so refilling after publishing is safe)."""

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
        msg.joint_positions = s.joint_pos.tolist()
        msg.joint_velocities = s.joint_vel.tolist()
        for p, pos, quat in zip(msg.body_poses, s.body_pos.tolist(), s.body_quat.tolist()):
            p.position.x, p.position.y, p.position.z = pos
            p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = quat
        for v, lin in zip(msg.body_linear_velocities, s.body_lin_vel.tolist()):
            v.x, v.y, v.z = lin
        for v, ang in zip(msg.body_angular_velocities, s.body_ang_vel.tolist()):
            v.x, v.y, v.z = ang
        msg.body_ground_contact = [bool(c) for c in s.body_contact]
        _set(msg.com, s.com)
        _set(msg.com_velocity, s.com_vel)
        msg.fallen = bool(s.fallen)
        return msg


def _set(v, xyz) -> None:
    v.x, v.y, v.z = (float(a) for a in xyz)


def state_msg_template(joint_names, body_names) -> BobState:
    msg = BobState()
    msg.header.frame_id = "world"
    msg.joint_names = list(joint_names)
    msg.body_names = list(body_names)
    n = len(msg.body_names)
    msg.body_poses = [pose((0, 0, 0), (1, 0, 0, 0)) for _ in range(n)]
    msg.body_linear_velocities = [vector((0, 0, 0)) for _ in range(n)]
    msg.body_angular_velocities = [vector((0, 0, 0)) for _ in range(n)]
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
