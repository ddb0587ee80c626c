"""The policy node: turns /bob/state into PD targets on /bob/command.

Answers every state with one command carrying the state's step, so it drives the
simulator in lock-step as well as in real time. The controller comes from the
`controller` parameter: `clip_tracking` (follow the `clip` parameter's
reference as PD targets) or `policy` (a trained policy: the `policy` parameter
names a shipped policy, e.g. `walk`, or a checkpoint folder).
"""
from __future__ import annotations

import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node

from bob_interfaces.msg import BobState, JointCommand, TaskEvent
from bob_retarget.clip import ClipError, load_clip
from bob_retarget.library import resolve_clip
from bob_sim import topics

from .controllers import ClipTracking, LearnedImitation, Observation
from .library import resolve_policy

CONTROL_DT = 1.0 / 30.0


class PolicyNode(Node):
    def __init__(self):
        super().__init__("bob_policy")
        self.declare_parameter("controller", "clip_tracking")
        self.declare_parameter("clip", "walk")
        self.declare_parameter("policy", "walk")
        self.declare_parameter("control_rate", 30.0)
        kind = self.get_parameter("controller").value
        dt = 1.0 / float(self.get_parameter("control_rate").value)
        if kind == "clip_tracking":
            clip_name = self.get_parameter("clip").value
            try:
                clip = load_clip(resolve_clip(clip_name))
            except ClipError as exc:
                raise ValueError(f"clip {clip_name!r}: {exc}") from None
            self.controller = ClipTracking(clip, dt)
        elif kind == "policy":
            self.controller = LearnedImitation(resolve_policy(self.get_parameter("policy").value), dt)
        else:
            raise ValueError(f"unknown controller {kind!r}; available: clip_tracking, policy")
        self.pub = self.create_publisher(JointCommand, topics.COMMAND.name, topics.qos(topics.COMMAND))
        self.pub_events = self.create_publisher(TaskEvent, topics.EVENTS.name, topics.qos(topics.EVENTS))
        self.create_subscription(BobState, topics.STATE.name, self.on_state, topics.qos(topics.STATE))
        self.latencies: list[float] = []
        self.get_logger().info(f"controller {self.controller.name}")

    def on_state(self, msg: BobState) -> None:
        start = time.perf_counter()
        try:
            targets = self.controller.act(observation(msg))
        except ValueError as exc:       # e.g. NaN in the state: say so, send nothing
            self.get_logger().error(f"step {msg.step}: {exc}")
            return
        cmd = JointCommand(step=msg.step, positions=np.asarray(targets, dtype=float).tolist())
        cmd.header.stamp = msg.header.stamp
        self.pub.publish(cmd)
        self.latencies.append(time.perf_counter() - start)


def _xyz(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def observation(msg: BobState) -> Observation:
    """A controller's view of a BobState message."""
    q = msg.root_pose.orientation
    return Observation(time=msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, step=msg.step,
                       root_pos=_xyz(msg.root_pose.position), root_quat=np.array([q.w, q.x, q.y, q.z]),
                       joint_pos=np.asarray(msg.joint_positions), joint_vel=np.asarray(msg.joint_velocities),
                       root_lin_vel=_xyz(msg.root_twist.linear), root_ang_vel=_xyz(msg.root_twist.angular),
                       body_pos=np.array([_xyz(p.position) for p in msg.body_poses]))


def main(args=None) -> int:
    rclpy.init(args=args)
    try:
        node = PolicyNode()
    except Exception as exc:
        print(f"bob_policy: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        if node.latencies:
            lat = np.array(node.latencies) * 1e3
            # print, not the logger: after Ctrl-C the ROS context (and /rosout) is gone.
            print(f"[bob_policy] {len(lat)} commands, latency p50 {np.percentile(lat, 50):.2f} ms "
                  f"p99 {np.percentile(lat, 99):.2f} ms", file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
