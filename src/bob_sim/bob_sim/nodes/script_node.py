"""The script node: sends a script's skill selections, strike goals and navigate
goals at their simulated times (bob_sim.core.script has the format).

Watches /bob/state (simulated time, Bob's pose for `bob`-frame targets) and
/bob/reference (the running skill's reference, for `reference`-frame targets);
publishes /skill_select and /task_goal as a user would. An action is sent with
the first state at or after its time, so in lock-step it lands within a control
step of it. A target it cannot place is logged and skipped; the run goes on.
After each state it sends a StepDone: in lock-step the simulator waits for it
(the strike app's `wait_for_done`), so the actions land on the same step in every
run, whatever the machine's load.
"""
from __future__ import annotations

import sys

import numpy as np
from rclpy.node import Node

from bob_description.ros.node import run_node
from bob_description.ros.stopping import StopRequest
from bob_description.ros.tf import stamp, stamp_to_sec
from bob_interfaces.msg import BobState, ReferenceMotion, SkillSelect, StepDone, TaskGoal

from ..core.placement import Placement
from ..core.script import Script, ScriptError, target_position
from ..core.strike_points import drift, next_strike
from . import topics


class ScriptNode(Node):
    def __init__(self):
        super().__init__("bob_script")
        self.declare_parameter("script", "")
        name = self.get_parameter("script").value
        if not name:
            raise ValueError("parameter 'script' (a script name or YAML path) is required")
        self.script = Script.load(name)
        self.pub_select = self.create_publisher(SkillSelect, topics.SKILL_SELECT.name, topics.qos(topics.SKILL_SELECT))
        self.pub_goal = self.create_publisher(TaskGoal, topics.TASK_GOAL.name, topics.qos(topics.TASK_GOAL))
        self.pub_done = self.create_publisher(StepDone, topics.STEP_DONE.name, topics.qos(topics.STEP_DONE))
        self.create_subscription(BobState, topics.STATE.name, self.on_state, topics.qos(topics.STATE))
        self.create_subscription(ReferenceMotion, topics.REFERENCE.name, self.on_reference,
                                 topics.qos(topics.REFERENCE))
        self.reference = None             # (track, placement) of the running skill
        self.skill = ""
        self._tracks: dict = {}
        self._root = None                   # Bob's pelvis in the last state
        self._model = None
        self.stop = StopRequest().install()     # signals end the spin between callbacks
        self.get_logger().info(f"script {self.script.source}: {len(self.script.actions)} actions")

    def on_reference(self, msg: ReferenceMotion) -> None:
        if not msg.clip:            # a skill that follows no clip (a prior policy): no strike ahead on one
            self.skill, self.reference = msg.skill, None
            return
        try:
            track = self._track(msg.clip)
        except (ValueError, OSError) as exc:
            self.get_logger().warning(f"reference {msg.clip!r}: {exc}")
            return
        self.skill = msg.skill
        self.reference = (track, Placement(msg.clip_time, stamp_to_sec(msg.header.stamp), msg.yaw,
                                           np.array([msg.offset.x, msg.offset.y, msg.offset.z])))

    def _track(self, clip_name: str):
        if clip_name not in self._tracks:
            from bob_description.model import load_bob
            from bob_retarget.clip import load_clip
            from bob_retarget.library import resolve_clip

            from ..envs.reference import ReferenceTrack
            if self._model is None:
                self._model = load_bob()[:2]
            model, layout = self._model
            self._tracks[clip_name] = ReferenceTrack.build(load_clip(resolve_clip(clip_name), layout), model,
                                                           layout, 1.0 / 30.0)
        return self._tracks[clip_name]

    def _strike(self, limb: str, now: float, lead: float):
        if self.reference is None:
            return None
        track, placement = self.reference
        layout = self._model[1]
        if limb not in layout.body_names:
            return None
        found = next_strike(track, placement, layout.body_names.index(limb), now, lead)
        if found is None or self._root is None:
            return found
        return found[0], found[1] + drift(track, placement, now, self._root)

    def on_state(self, msg: BobState) -> None:
        try:
            self._send_due(msg)
        finally:
            # After the actions (so they are on their way first), even if one failed.
            self.pub_done.publish(StepDone(episode=msg.episode, step=msg.step, node=self.get_name()))

    def _send_due(self, msg: BobState) -> None:
        now = stamp_to_sec(msg.header.stamp)
        p = msg.root_pose.position
        self._root = np.array([p.x, p.y, p.z])
        for number, action in self.script.due(now, self.skill):
            if action.select is not None:
                sel = SkillSelect(name=str(action.select.get("name", "")), index=int(action.select.get("index", -1)),
                                  one_hot=[float(v) for v in action.select.get("one_hot", [])])
                sel.header.stamp = msg.header.stamp
                self.pub_select.publish(sel)
            else:
                goal, at, frame = TaskGoal(type=TaskGoal.NONE, id="clear"), now, "world"
                if action.navigate is not None:
                    # Sent in its own frame: the simulator places a `bob` goal from Bob's pose
                    # when it takes effect (bob_sim.core.navigation).
                    n = action.navigate
                    goal, frame = TaskGoal(id=n.id, type=TaskGoal.NAVIGATE, radius=n.radius, timeout=n.timeout), n.frame
                    goal.position.x, goal.position.y = (float(v) for v in n.position)
                elif action.strike is not None:
                    s = action.strike
                    q = msg.root_pose.orientation
                    try:
                        pos, at = target_position(s, now, (msg.root_pose.position.x, msg.root_pose.position.y,
                                                           msg.root_pose.position.z), (q.w, q.x, q.y, q.z),
                                                  self._strike)
                    except ScriptError as exc:
                        self.get_logger().warning(f"t={now:.2f} s: skipped: {exc}")
                        self.script.mark_sent(number)
                        continue
                    goal = TaskGoal(id=s.id, type=TaskGoal.STRIKE, radius=s.radius, limb=s.limb,
                                    min_speed=s.min_speed, timeout=s.timeout)
                    goal.position.x, goal.position.y, goal.position.z = (float(v) for v in pos)
                    # World coordinates either way; `reference` says the target is for the running
                    # skill (on its reference's strike), which a policy node with a prior keeps apart.
                    frame = "reference" if s.frame == "reference" else "world"
                # In effect from then (the simulator holds it); one sent for now, from just after
                # it: the next step, whether the goal reaches the simulator before this StepDone
                # or after (two topics keep no order), so lock-step runs set it on the same step.
                goal.header.stamp = stamp(max(at, now + 1e-6))
                goal.header.frame_id = frame
                self.pub_goal.publish(goal)
            self.script.mark_sent(number)
            self.get_logger().info(f"t={now:.2f} s: {action.describe()}"
                                   + (f", in effect at t={at:.2f} s" if action.strike is not None and at > now else ""))


def main(args=None) -> int:
    return run_node(ScriptNode, "bob_script", args, until=lambda n: n.stop.requested)


if __name__ == "__main__":
    sys.exit(main())
