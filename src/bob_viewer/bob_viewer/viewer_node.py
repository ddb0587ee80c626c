"""The viewer node: Bob live in the browser, from what RViz reads, with controls.

    ./bob launch strike viewer:=true          (or ros2 launch bob_sim app_strike.launch.py viewer:=true)
    ros2 run bob_viewer viewer_node           (beside a running app; -p port:=8081 -p host:=0.0.0.0)

Serves a viser page (bob_viewer.page) and prints its URL. Draws Bob from
/robot_description and /tf, the reference ghost from the `reference/` frames, targets,
hits and goals from /markers; lists /bob/events and shows the running skill from
/bob/reference. Its controls go through the graph's own interfaces, as any client's:
skills on /skill_select, strike targets and navigation goals on /task_goal (both
latched, as the script node's), resets by calling /bob/reset. The skills offered are the
running policy set's: the parameter `policy_set`, else the policy node's own parameters
(`policy_node`, default bob_policy) asked over ROS, so the viewer works beside any app.

Not part of the lock-step loop (the simulator waits for no viewer): it draws the latest
/tf at most `rate_hz` times a wall second (config/viewer.yaml), and listens to /tf and
/markers only while a page is open (the simulator builds them only for a listener).
SIGINT, SIGTERM and SIGHUP stop it between callbacks (bob_description.ros.stopping).
"""
from __future__ import annotations

import itertools
import sys
import threading
import time
from typing import Optional

from bob_interfaces.msg import ReferenceMotion, SkillSelect, TaskEvent, TaskGoal
from bob_interfaces.srv import ResetSim
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from bob_description.ros.node import run_node
from bob_description.ros.stopping import StopRequest
from bob_description.ros.tf import stamp, stamp_to_sec
from bob_sim.bags.bag_view import update_markers
from bob_sim.nodes import topics

from .config import load_config
from .page import EVENT_NAMES, GoalRequest, Page
from .scene import Frame, TfTree

_GOAL_TYPES = {"strike": TaskGoal.STRIKE, "navigate": TaskGoal.NAVIGATE, "clear": TaskGoal.NONE}


def policy_set_skills(name: str) -> list[str]:
    """The skills a policy node running the set `name` offers: those it can run (as the
    strike app resolves them; a skill with nothing to run is left out)."""
    from bob_policy.skills.policy_sets import PolicySetError, load_policy_set, resolve_skill
    out = []
    for spec in load_policy_set(name).skills:
        try:
            resolve_skill(spec)
        except PolicySetError:
            continue
        out.append(spec.name)
    return out


class ViewerNode(Node):
    def __init__(self):
        super().__init__("bob_viewer")
        self.declare_parameter("host", "127.0.0.1")
        self.declare_parameter("port", 8080)
        self.declare_parameter("config", "")
        self.declare_parameter("policy_set", "")
        self.declare_parameter("policy_node", "bob_policy")
        p = lambda n: self.get_parameter(n).value  # noqa: E731
        self.config = load_config(p("config") or None)
        self.tf = TfTree()
        self.markers: dict = {}
        self._dirty = False
        self._tf_raw: Optional[bytes] = None
        self._last_draw = 0.0
        self._goal_ids = itertools.count(1)
        self._lock = threading.Lock()
        self.page = Page(self.config, host=str(p("host")), port=int(p("port")), controls=self)

        self.pub_select = self.create_publisher(SkillSelect, topics.SKILL_SELECT.name, topics.qos(topics.SKILL_SELECT))
        self.pub_goal = self.create_publisher(TaskGoal, topics.TASK_GOAL.name, topics.qos(topics.TASK_GOAL))
        self.reset_client = self.create_client(ResetSim, topics.RESET_SERVICE)
        for topic, cls, callback in ((topics.ROBOT_DESCRIPTION, String, self.on_description),
                                     (topics.EVENTS, TaskEvent, self.on_event),
                                     (topics.REFERENCE, ReferenceMotion, self.on_reference)):
            self.create_subscription(cls, topic.name, callback, topics.qos(topic))
        # /tf and /markers only while a page is open: the simulator builds them only while
        # someone listens (Bob's and the ghost's transforms cost a lock-step step more than
        # its physics), so a viewer nobody looks at costs the loop nothing. Depth 1: a
        # viewer behind takes the newest /tf, never a backlog.
        self._watch_subs: list = []
        self._unwatched_since: Optional[float] = None
        self.create_timer(1.0 / self.config.rate_hz, self.draw)
        self.create_timer(0.2, self._watch_while_a_page_is_open)

        self._param_client: Optional[AsyncParameterClient] = None
        if p("policy_set"):
            self._offer_skills(str(p("policy_set")))
        else:
            self._param_client = AsyncParameterClient(self, str(p("policy_node")))
            self._asked = False
            self.create_timer(0.5, self._ask_policy_node)
        self.get_logger().info(f"Bob in the browser: {self.page.url}")

    # -- the graph in --------------------------------------------------------------
    def on_description(self, msg: String) -> None:
        try:
            self.page.set_robot(msg.data)
        except ValueError as exc:       # a URDF with nothing to draw: say so in the page, keep running
            self.page.note(f"/robot_description: {exc}")
            self.get_logger().warning(f"/robot_description: {exc}")
        self._dirty = True

    def on_tf(self, raw: bytes) -> None:
        # Kept as it came (CDR): only the one drawn is deserialized. In lock-step /tf comes
        # several times faster than the page is drawn, and the simulator sends the whole
        # tree, Bob's and the ghost's, in each message.
        self._tf_raw = raw
        self._dirty = True
        self.draw()     # at once when a frame is due; else the timer draws the latest

    def on_markers(self, msg: MarkerArray) -> None:
        update_markers(self.markers, msg)       # drawn with the next /tf (published with it, each step)

    def on_event(self, msg: TaskEvent) -> None:
        name = EVENT_NAMES.get(msg.type, str(msg.type))
        text = " ".join(x for x in (msg.goal_id, msg.detail) if x)
        self.page.add_event(stamp_to_sec(msg.header.stamp), name, text)

    def on_reference(self, msg: ReferenceMotion) -> None:
        self.page.skill = msg.skill

    def _watch_while_a_page_is_open(self) -> None:
        now = time.monotonic()
        if self.page.server.get_clients():
            self._unwatched_since = None
            if not self._watch_subs:
                self._watch_subs = [
                    self.create_subscription(TFMessage, topics.TF.name, self.on_tf, topics.qos(topics.TF, depth=1),
                                             raw=True),
                    self.create_subscription(MarkerArray, topics.MARKERS.name, self.on_markers,
                                             topics.qos(topics.MARKERS, depth=10))]
        elif self._watch_subs:
            # A page reloading is gone for a moment: keep listening a few seconds.
            self._unwatched_since = self._unwatched_since or now
            if now - self._unwatched_since > 5.0:
                for s in self._watch_subs:
                    self.destroy_subscription(s)
                self._watch_subs = []

    def draw(self) -> None:
        """Send the latest frame to the page: if there is a new one, a page open, and the
        last went out at least a frame (1 / rate_hz) ago, give or take a tenth."""
        if (not self._dirty or self._tf_raw is None or time.monotonic() - self._last_draw < 0.9 / self.config.rate_hz
                or not self.page.server.get_clients()):
            return
        self._dirty = False
        self._last_draw = time.monotonic()
        self.tf.update(deserialize_message(self._tf_raw, TFMessage).transforms)
        if self.tf.stamp is not None:
            self.page.show(Frame(self.tf.stamp, self.tf.poses(), dict(self.markers)))

    # -- skills offered ------------------------------------------------------------
    def _offer_skills(self, policy_set: str) -> None:
        try:
            names = policy_set_skills(policy_set)
        except Exception as exc:        # a policy set that does not load: no buttons, and why
            self.page.set_skills([], note=f"*policy set {policy_set!r}: {exc}*")
            return
        self.page.set_skills(names)

    def _ask_policy_node(self) -> None:
        client = self._param_client
        if client is None or self._asked or not client.services_are_ready():
            return
        self._asked = True
        client.get_parameters(["controller", "policy_set"]).add_done_callback(self._on_policy_params)

    def _on_policy_params(self, future) -> None:
        try:
            controller, policy_set = (parameter_value_to_python(v) for v in future.result().values)
        except Exception as exc:        # the node went away, or has no such parameters
            self._asked = False
            self.get_logger().warning(f"cannot read the policy node's parameters: {exc}")
            return
        self._param_client = None
        if controller == "skills":
            self._offer_skills(str(policy_set))
        else:
            self.page.set_skills([], note=f"*the policy node runs one controller ({controller}): no skills to choose*")

    # -- the page's controls (Controls) -----------------------------------------------
    def select_skill(self, name: str) -> None:
        msg = SkillSelect(name=name, index=-1, one_hot=[])
        msg.header.stamp = stamp(self.tf.stamp or 0.0)
        self.pub_select.publish(msg)
        self.page.note(f"sent /skill_select {name!r}")

    def send_goal(self, goal: GoalRequest) -> None:
        with self._lock:
            goal_id = f"page{next(self._goal_ids)}"
        msg = TaskGoal(id=goal_id, type=_GOAL_TYPES[goal.kind], radius=float(goal.radius), limb=goal.limb,
                       timeout=float(goal.timeout))
        msg.position.x, msg.position.y, msg.position.z = (float(v) for v in goal.position)
        self.pub_goal.publish(msg)
        where = " ".join(f"{v:g}" for v in goal.position)
        self.page.note(f"sent /task_goal {goal_id}: {goal.kind} at {where}" + (f" ({goal.limb})" if goal.kind == "strike" else ""))

    def reset(self) -> None:
        if not self.reset_client.service_is_ready():
            self.page.note(f"{topics.RESET_SERVICE} is not there: no simulator running?")
            return
        future = self.reset_client.call_async(ResetSim.Request(mode="default"))
        future.add_done_callback(self._on_reset)

    def _on_reset(self, future) -> None:
        try:
            r = future.result()
        except Exception as exc:
            self.page.note(f"reset failed: {exc}")
            return
        self.page.note(f"reset: {'done, episode ' + str(r.episode) if r.success else 'refused: ' + r.message}")

    def close(self) -> None:
        self.page.close()


def _make() -> ViewerNode:
    node = ViewerNode()
    node.stop = StopRequest().install()     # after rclpy.init, which installs its own handlers
    return node


def main(args=None) -> int:
    return run_node(_make, "bob_viewer", args, on_exit=ViewerNode.close, until=lambda n: n.stop.requested)


if __name__ == "__main__":
    sys.exit(main())
