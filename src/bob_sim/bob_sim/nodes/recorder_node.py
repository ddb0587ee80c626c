"""The recorder node: what `ros2 bag record` does, where rosbag2 is not installed.

Subscribes to the app's topics with `raw=True` (the CDR bytes as they arrived),
with each topic's QoS (transient_local for latched ones, so /robot_description
is caught however late the recorder starts), and writes them into a rosbag2
bag (bob_sim.bags.bag: sqlite3, committed every second so a killed run keeps what
it had; or MCAP with the parameter `storage:=mcap`, readable once closed).
Message time is the receive time on the wall clock, as rosbag2's.
SIGINT, SIGTERM (what a process manager sends) and SIGHUP end the run between
callbacks (bob_description.ros.stopping): the recorder first takes in what is still on its way,
until nothing has come for DRAIN_IDLE_S (at most DRAIN_MAX_S; a second signal:
at once), then closes the bag. On a loaded machine it ran seconds behind a
lock-step simulator (what it has not taken yet waits in its subscriptions' queues),
and a fixed half second lost the run's last 99 states.

Lock-step (`step_done:=true`; the apps set it and name this node in the simulator's
`wait_for_done`): once a /bob/state is written, the recorder answers it with a
StepDone, as the script node does, so the simulator steps no faster than the bag
takes the run in. Outside the loop, a recorder slower than a long run fell more than
its queues behind and they dropped their oldest messages: the 10-minute soak's bag
held 12,020 of its 18,000 states. In real time nothing waits for the recorder (a
slow disk must not slow the app); each topic queues up to `queue_depth` messages,
and states that never arrive (gaps in an episode's steps) are counted: a warning at
most every REPORT_EVERY_S, and the count in the line that says the bag is closed.
"""
from __future__ import annotations

import sys
import time

from rclpy.node import Node
from rclpy.serialization import deserialize_message

from bob_description.ros.node import run_node
from bob_description.ros.stopping import StopRequest
from bob_interfaces.msg import BobState, StepDone

from ..bags.bag import DEFAULT_STORAGE, BagRecorder
from . import topics

DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 60.0
REPORT_EVERY_S = 5.0


class MissedStates:
    """The simulator's states that never reached the recorder: gaps in an episode's
    steps. A state sent again (the same step) is no gap. An episode seen from a step
    past 0 misses the steps before it, unless it is the first one seen (the recorder
    may start after the simulator); a step back within an episode is a restarted
    simulator, counted the same way."""

    def __init__(self):
        self.count = 0                  # in all
        self.recent = 0                 # since the last report
        self._last: tuple[int, int] | None = None      # (episode, step)

    def see(self, episode: int, step: int) -> None:
        last, self._last = self._last, (episode, step)
        if last is None:
            return
        missed = step - last[1] - 1 if episode == last[0] and step >= last[1] else step
        if missed > 0:
            self.count += missed
            self.recent += missed


class RecorderNode(Node):
    def __init__(self):
        super().__init__("bob_recorder")
        self.declare_parameter("output", "")
        self.declare_parameter("topics", [t.name for t in topics.RECORDED])
        self.declare_parameter("storage", DEFAULT_STORAGE)      # or "mcap"; another: refused, with the choices
        # Answer each /bob/state with a StepDone once written (lock-step: wait_for_done names this node).
        self.declare_parameter("step_done", False)
        # Messages each topic's subscription queues before the oldest is dropped (where nothing
        # waits for the recorder: real time, or input from outside the loop). 1,000 is 33 s of states.
        self.declare_parameter("queue_depth", 1000)
        output = self.get_parameter("output").value
        if not output:
            raise ValueError("parameter 'output' (the bag folder to create) is required")
        names = list(self.get_parameter("topics").value)
        unknown = [n for n in names if n not in topics.BY_NAME]
        if unknown:
            raise ValueError(f"unknown topics {unknown}; known: {sorted(topics.BY_NAME)}")
        depth = int(self.get_parameter("queue_depth").value)
        if depth < 1:
            raise ValueError(f"parameter queue_depth must be >= 1, got {depth}")
        step_done = bool(self.get_parameter("step_done").value)
        if step_done and topics.STATE.name not in names:
            raise ValueError(f"step_done answers {topics.STATE.name}, which is not among the topics {names}")
        self.bag = BagRecorder(output, storage=self.get_parameter("storage").value)
        self.last_message = time.monotonic()
        self.stop = StopRequest(repeat_raises=False)     # a second signal must not land inside a write
        self.missed = MissedStates()
        self._reported = -float("inf")            # the first gap is said at once
        self.pub_done = (self.create_publisher(StepDone, topics.STEP_DONE.name, topics.qos(topics.STEP_DONE))
                         if step_done else None)
        for name in names:
            topic = topics.BY_NAME[name]
            self.bag.add_topic(topic.name, topic.type, "latched" if topic.latched else "default")
            take = self._on_state if name == topics.STATE.name else lambda data, n=topic.name: self._write(n, data)
            self.create_subscription(topics.message_class(topic.type), topic.name, take,
                                     topics.qos(topic, depth=depth, latched_depth=depth), raw=True)
        self.get_logger().info(f"recording {len(names)} topics into {output} (queues of {depth}"
                               + ("; in lock-step: StepDone for each state)" if step_done else ")"))

    def _write(self, topic: str, data: bytes) -> None:
        self.last_message = time.monotonic()
        self.bag.write_raw(topic, time.time_ns(), data)

    def _on_state(self, data: bytes) -> None:
        self._write(topics.STATE.name, data)
        state = deserialize_message(data, BobState)
        self.missed.see(state.episode, state.step)
        if self.pub_done is not None:
            self.pub_done.publish(StepDone(episode=state.episode, step=state.step, node=self.get_name()))
        if self.missed.recent and time.monotonic() - self._reported >= REPORT_EVERY_S:
            self._report_missed()

    def _report_missed(self) -> None:
        self.get_logger().warning(f"{self.missed.recent} states never reached the recorder since the last report "
                                  f"({self.missed.count} in all): it runs behind and its queues dropped them; "
                                  "the bag misses them")
        self.missed.recent, self._reported = 0, time.monotonic()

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
                  f"{sum(1 for c in counts.values() if c)} topics; {self.missed.count} states missed "
                  "(never reached the recorder)", file=sys.stderr)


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
