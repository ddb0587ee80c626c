"""The recorder node: what `ros2 bag record` does, where rosbag2 is not installed.

Subscribes to the app's topics with `raw=True` (the CDR bytes as they arrived),
with each topic's QoS (transient_local for latched ones, so /robot_description
is caught however late the recorder starts), and writes them into a rosbag2
bag (bob_sim.bag: sqlite3, committed every second so a killed run keeps what
it had; or MCAP with the parameter `storage:=mcap`, readable once closed).
Message time is the receive time on the wall clock, as rosbag2's.
SIGINT, SIGTERM (what a process manager sends) and SIGHUP end the run between
callbacks (bob_sim.stopping): the recorder first takes in what is still on its way,
until nothing has come for DRAIN_IDLE_S (at most DRAIN_MAX_S; a second signal:
at once), then closes the bag. On a loaded machine it ran seconds behind a
lock-step simulator (what it has not taken yet waits in its subscriptions' queues),
and a fixed half second lost the run's last 99 states.
"""
from __future__ import annotations

import sys
import time

from rclpy.node import Node

from bob_description.ros_node import run_node

from . import topics
from .bag import DEFAULT_STORAGE, BagRecorder
from .stopping import StopRequest

DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 60.0


class RecorderNode(Node):
    def __init__(self):
        super().__init__("bob_recorder")
        self.declare_parameter("output", "")
        self.declare_parameter("topics", [t.name for t in topics.RECORDED])
        self.declare_parameter("storage", DEFAULT_STORAGE)      # or "mcap"; another: refused, with the choices
        output = self.get_parameter("output").value
        if not output:
            raise ValueError("parameter 'output' (the bag folder to create) is required")
        names = list(self.get_parameter("topics").value)
        unknown = [n for n in names if n not in topics.BY_NAME]
        if unknown:
            raise ValueError(f"unknown topics {unknown}; known: {sorted(topics.BY_NAME)}")
        self.bag = BagRecorder(output, storage=self.get_parameter("storage").value)
        self.last_message = time.monotonic()
        self.stop = StopRequest(repeat_raises=False)     # a second signal must not land inside a write
        for name in names:
            topic = topics.BY_NAME[name]
            self.bag.add_topic(topic.name, topic.type, "latched" if topic.latched else "default")
            self.create_subscription(topics.message_class(topic.type), topic.name,
                                     lambda data, n=topic.name: self._write(n, data),
                                     topics.qos(topic, depth=1000, latched_depth=1000), raw=True)
        self.get_logger().info(f"recording {len(names)} topics into {output}")

    def _write(self, topic: str, data: bytes) -> None:
        self.last_message = time.monotonic()
        self.bag.write_raw(topic, time.time_ns(), data)

    def drained(self) -> bool:
        """Asked to stop, and nothing more is on its way (or it has waited long enough)."""
        if not self.stop.requested:
            return False
        now = time.monotonic()
        return (now - self.last_message >= DRAIN_IDLE_S or now - self.stop.at >= DRAIN_MAX_S
                or self.stop.count > 1)

    def close(self) -> None:
        if not self.bag.closed:
            self.bag.close()
            counts = self.bag.counts
            # print, not the logger: after Ctrl-C the ROS context (and /rosout) is gone.
            print(f"[bob_recorder] bag closed: {sum(counts.values())} messages on "
                  f"{sum(1 for c in counts.values() if c)} topics", file=sys.stderr)


def _make() -> RecorderNode:
    # A signal only notes the stop: the spin ends between callbacks (raising
    # KeyboardInterrupt in the handler landed inside a callback, cutting its write short).
    node = RecorderNode()
    node.stop.install()     # after rclpy.init, which installs its own handlers
    return node


def main(args=None) -> int:
    return run_node(_make, "bob_recorder", args, on_exit=RecorderNode.close, until=RecorderNode.drained)


if __name__ == "__main__":
    sys.exit(main())
