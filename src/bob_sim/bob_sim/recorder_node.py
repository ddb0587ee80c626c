"""The recorder node: what `ros2 bag record` does, where rosbag2 is not installed.

Subscribes to the app's topics with `raw=True` (the CDR bytes as they arrived),
with each topic's QoS (transient_local for latched ones, so /robot_description
is caught however late the recorder starts), and writes them into a rosbag2
bag (bob_sim.bag: sqlite3, committed every second so a killed run keeps what
it had). Message time is the receive time on the wall clock, as rosbag2's.
"""
from __future__ import annotations

import signal
import sys
import time

import rclpy
from rclpy.node import Node

from bob_description.ros_node import run_node

from . import topics
from .bag import BagRecorder


class RecorderNode(Node):
    def __init__(self):
        super().__init__("bob_recorder")
        self.declare_parameter("output", "")
        self.declare_parameter("topics", [t.name for t in topics.RECORDED])
        self.declare_parameter("storage", "sqlite3")
        output = self.get_parameter("output").value
        if not output:
            raise ValueError("parameter 'output' (the bag folder to create) is required")
        names = list(self.get_parameter("topics").value)
        unknown = [n for n in names if n not in topics.BY_NAME]
        if unknown:
            raise ValueError(f"unknown topics {unknown}; known: {sorted(topics.BY_NAME)}")
        self.bag = BagRecorder(output, storage=self.get_parameter("storage").value)
        for name in names:
            topic = topics.BY_NAME[name]
            self.bag.add_topic(topic.name, topic.type, "latched" if topic.latched else "default")
            self.create_subscription(topics.message_class(topic.type), topic.name,
                                     lambda data, n=topic.name: self.bag.write_raw(n, time.time_ns(), data),
                                     topics.qos(topic, depth=1000, latched_depth=1000), raw=True)
        self.get_logger().info(f"recording {len(names)} topics into {output}")

    def close(self) -> None:
        if not self.bag.closed:
            self.bag.close()
            counts = self.bag.counts
            # print, not the logger: after Ctrl-C the ROS context (and /rosout) is gone.
            print(f"[bob_recorder] bag closed: {sum(counts.values())} messages on "
                  f"{sum(1 for c in counts.values() if c)} topics", file=sys.stderr)


def _interrupt(*_) -> None:
    # As Ctrl-C does: shut ROS down, so the spin ends between callbacks. (Raising
    # KeyboardInterrupt here landed inside a callback, cutting its write short.)
    rclpy.try_shutdown()


def _make() -> RecorderNode:
    node = RecorderNode()
    # SIGTERM (what a process manager sends) ends the run like Ctrl-C: close the bag.
    # Set after rclpy.init, which installs its own handlers.
    signal.signal(signal.SIGTERM, _interrupt)
    return node


def main(args=None) -> int:
    return run_node(_make, "bob_recorder", args, on_exit=RecorderNode.close)


if __name__ == "__main__":
    sys.exit(main())
