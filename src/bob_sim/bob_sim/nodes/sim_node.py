"""The simulation node: Bob's MuJoCo world on ROS 2 topics.

Publishes /clock, /robot_description (latched), /joint_states, /tf (world ->
pelvis and every URDF link, as robot_state_publisher would), /bob/state,
/bob/events and /markers; with a reference clip also the ghost under the TF
prefix `reference/` and /reference/joint_states. Takes PD targets on
/bob/command, goals on /task_goal, resets on /bob/reset and the reference to
follow on /bob/reference (the policy node's skill: clip, clip time and where it
lies in the world; root mode `reference` carries Bob's root along it; one with
`respawn` puts Bob on it: recovery after a fall, reported as a RESPAWN event).
/joint_states, /tf, /reference/joint_states and /markers (for RViz and the
recorder) are built only while something subscribes to them.

Modes:
- lockstep: one control step per command whose `step` matches the state it
  answers; reproducible whatever the machine's speed. The last state is
  re-sent every `lockstep_resend` s while no command comes (late controllers);
  a command that follows a skill change's reference waits for it up to
  `reference_timeout` s.
  Nodes named in `wait_for_done` (the script node) are waited for too: the
  next step comes once each has sent its StepDone for the state (a node that
  goes away is no longer waited for).
- realtime: steps on a wall-clock timer at the control rate with the latest
  command (zero-order hold), times `realtime_factor`.
Bad input (a NaN or wrong-length command, a target more than `command_margin`
rad past its joint's range, an unknown reset mode, a bad goal, a missing clip)
is refused with a logged reason and a REJECTED event, and the last valid command
is kept; the simulation keeps running. Targets past a range by less than the
margin are clipped to it and counted (a log line at most once a simulated second).

NAVIGATE goals (frames `world` and `bob`) follow bob_sim.core.navigation's rules: placed
on the ground when they take effect (`bob`: from Bob's pelvis then), refused when
off the floor or more than `navigate_max_distance` m from him (the goal open then
stays open), judged SUCCESS (at once where he already stands on it), TIMEOUT (their
own `timeout`, else distance / 0.7 m/s + 5 s: GOAL_SET's value) or FALL (he fell
while it was open); one that replaces an open one ends it with a FAILED "replaced".
STRIKE goals come in frames `world`, `bob` (placed from Bob's pelvis when they take
effect, z above the floor) and `reference` (world coordinates its sender placed on the
running skill's reference); GOAL_SET's position is where the goal is in the world.
A /bob/reference with no clip is a skill that follows none (a prior policy): no
ghost while it runs, and Bob's root his own.

Faults and lifecycle:
- A dead controller. Once a controller has answered, no command for
  `command_timeout` wall seconds (default 1 in real time, twice the policy node's
  longest wait on a state; 5 in lock-step, where a loaded machine can stall a step
  that long; 0: never) declares it lost: a
  warning and a TIMEOUT event with no goal id. The declared safe behaviour is to
  *hold the last PD targets* (the servos keep the last valid command: in real time
  physics goes on with it, in lock-step nothing moves until a command comes). The
  first command after that is answered with a fresh start the user can see: a reset
  (`default`, below; a RESET event saying why), never a run on with Bob fallen.
- `/bob/reset` mode `default`: with a reference clip (the app's start clip: in the
  strike app the initial skill's), Bob on that clip's first frame at the origin,
  its pose and velocities, as each run starts; the policy node recognises him on
  its initial skill's reference there and carries on from it. Without a clip, the
  rest pose ("stand" keyframe). Mode `clip` is unchanged.
- `duration` counts simulated time over the whole run (every episode), not since
  the last reset.
- SIGINT, SIGTERM and SIGHUP end the node between callbacks (bob_description.ros.stopping):
  no timer publishes into a context already shut down.
"""
from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Optional

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from bob_description.kinematics import UrdfKinematics
from bob_description.model import default_urdf_path
from bob_description.ros.node import run_node
from bob_description.ros.stopping import StopRequest
from bob_description.ros.tf import TfTree, point, quaternion, stamp, stamp_to_sec
from bob_interfaces.msg import BobState, JointCommand, ReferenceMotion, StepDone, TaskEvent, TaskGoal
from bob_interfaces.srv import ResetSim
from bob_retarget.clip import ClipError, load_clip
from bob_retarget.library import resolve_clip

from . import topics

from ..core.navigation import NavigateRules
from ..core.placement import Placement
from ..core.simulator import BobSimulator, CommandError
from ..core.tasks import Event, EventType, Goal, GoalError, GoalType, place_navigate, place_strike
from ..core.world import WorldConfig
from .ros_convert import StateMessages, event_msg, floats

SOURCE = "bob_sim"


class SimNode(Node):
    def __init__(self):
        super().__init__("bob_sim")
        self.declare_parameter("mode", "lockstep")
        self.declare_parameter("reference_clip", "")
        self.declare_parameter("root_mode", "free")
        self.declare_parameter("reset_mode", "default")
        self.declare_parameter("world_config", "")
        self.declare_parameter("duration", 0.0)          # simulated seconds; 0 runs until stopped
        self.declare_parameter("realtime_factor", 1.0)
        self.declare_parameter("lockstep_resend", 0.5)   # wall seconds
        # Lock-step waits up to this long (wall s) for a command's reference (a skill
        # change's, `after_reference`) before stepping without it. It is the one case a
        # lock-step run's course depends on wall-clock time, so the wait is long: a
        # reference late on loaded cores must still be taken in (0.5 s was not, at load 15).
        self.declare_parameter("reference_timeout", 10.0)
        self.declare_parameter("publish_reference", True)
        # Lock-step waits (up to `wait_timeout` wall s) for this many /bob/state
        # subscribers (controller, recorder) before its first step, so no step is missed.
        self.declare_parameter("min_subscribers", 1)
        # ... and for these nodes by name (comma-separated): other listeners (a test, a
        # benchmark) must not make the count while the app's own nodes are still starting.
        self.declare_parameter("wait_for", "")
        self.declare_parameter("wait_timeout", 60.0)   # a node starting slowly on loaded cores is still waited for
        # Lock-step also waits for these nodes' StepDone (comma-separated names): a script
        # node outside the loop would otherwise trail a fast simulator by seconds.
        self.declare_parameter("wait_for_done", "")
        # ... and for these nodes (comma-separated: the recorder) to be subscribed to /bob/events.
        self.declare_parameter("wait_for_events", "")
        # A command with a target further than this (rad) past its joint's range is refused.
        self.declare_parameter("command_margin", 0.5)
        # A NAVIGATE goal farther than this (m) from Bob's pelvis is out of reach (bob_sim.core.navigation).
        self.declare_parameter("navigate_max_distance", NavigateRules().max_distance)
        p = lambda name: self.get_parameter(name).value  # noqa: E731

        self.mode = p("mode")
        if self.mode not in ("lockstep", "realtime"):
            raise ValueError(f"parameter mode must be 'lockstep' or 'realtime', got {self.mode!r}")
        # Wall seconds without a command before the controller counts as lost (0: never). Over
        # the policy node's longest wait on a state (0.5 s for a goal message it names: TaskSync).
        self.declare_parameter("command_timeout", 1.0 if self.mode == "realtime" else 5.0)
        self.command_timeout = _non_negative("command_timeout", p("command_timeout"))
        self.command_margin = _non_negative("command_margin", p("command_margin"))
        self.navigate_rules = NavigateRules(max_distance=_non_negative("navigate_max_distance",
                                                                       p("navigate_max_distance")))
        self.stop = StopRequest().install()
        self.duration = float(p("duration"))
        self.publish_reference = bool(p("publish_reference"))
        config = WorldConfig.load(p("world_config") or None)
        self._pending_events: list[Event] = []
        clip = self._load_clip(p("reference_clip")) if p("reference_clip") else None
        # root_mode `skill`: free physics or the root carried, as the running skill's
        # reference says (ReferenceMotion.hold_root): a clip-tracking stand-in has no
        # balance of its own, a trained policy needs the physics. It starts carried; a
        # trained skill taking over from a carried one starts on its reference.
        self.root_per_skill = p("root_mode") == "skill"
        root_mode = "reference" if self.root_per_skill else p("root_mode")
        if root_mode == "reference" and clip is None:
            self._reject(f"root_mode 'reference' needs a reference clip; using 'free'")
            root_mode = "free"
        self.sim = BobSimulator(config, root_mode=root_mode, reference=clip)
        self.home_clip = clip               # where a `default` reset puts Bob: its first frame
        reset_mode = p("reset_mode") if clip is not None else "default"
        self._pending_events.append(self.sim.reset(reset_mode))
        self.run_steps = 0                  # steps over the whole run, every episode (duration)
        self.clipped = ClipCount()
        # Liveness: wall time of the first state no command has answered since (None: answered).
        self._unanswered_since: Optional[float] = None
        self._answered = False              # a controller has answered at all
        self._suspect = False               # over the timeout at the last check
        self._lost_since: Optional[float] = None

        self.urdf_text = default_urdf_path().read_text()
        self.kin = UrdfKinematics(self.urdf_text)
        self.joint_names = list(self.sim.layout.joint_names)
        self.body_names = list(self.sim.layout.body_names)
        self._index = {n: i for i, n in enumerate(self.joint_names)}
        # Messages refilled every step (building them anew cost more than the physics).
        self.tf_bob = TfTree(self.kin, self.joint_names)
        self.tf_reference = TfTree(self.kin, self.joint_names, topics.REFERENCE_PREFIX)
        self.state_messages = StateMessages(self.joint_names, self.body_names)
        self.targets = self.sim.data.ctrl[self.sim.layout.actuator_idx].copy()
        self.goal_marker: Optional[Goal] = None
        self.scheduled_goal: Optional[tuple[float, Goal]] = None     # (simulation time, goal)
        self.hit_marker: Optional[tuple[tuple, float]] = None

        pub = lambda t, cls: self.create_publisher(cls, t.name, topics.qos(t))  # noqa: E731
        self.pub_clock = pub(topics.CLOCK, Clock)
        self.pub_description = pub(topics.ROBOT_DESCRIPTION, String)
        self.pub_joints = pub(topics.JOINT_STATES, JointState)
        self.pub_tf = pub(topics.TF, TFMessage)
        self.pub_state = pub(topics.STATE, BobState)
        self.pub_events = pub(topics.EVENTS, TaskEvent)
        self.pub_markers = pub(topics.MARKERS, MarkerArray)
        self.pub_ref_joints = pub(topics.REFERENCE_JOINT_STATES, JointState)
        self.create_subscription(JointCommand, topics.COMMAND.name, self.on_command, topics.qos(topics.COMMAND))
        self.create_subscription(TaskGoal, topics.TASK_GOAL.name, self.on_goal, topics.qos(topics.TASK_GOAL))
        self.create_subscription(ReferenceMotion, topics.REFERENCE.name, self.on_reference,
                                 topics.qos(topics.REFERENCE))
        self._clips = {p("reference_clip"): clip} if clip is not None else {}
        self.create_service(ResetSim, topics.RESET_SERVICE, self.on_reset)
        self._done_names = [n for n in str(p("wait_for_done")).split(",") if n]
        self._done: dict[str, tuple[int, int]] = {}      # node -> (episode, step) it is done with
        self._done_alive: set[str] = set()               # of those, the ones seen publishing
        self._commanded = -1                             # the step whose command is in (lock-step)
        self._needs_reference = False                    # ... and that command follows a reference
        self._reference_wait_since: Optional[float] = None   # wall time the reference has been waited for since
        # Which state the last reference answered: a serial that every new state (a step,
        # a reset, Bob put on a reference and that state sent again) moves on, so a
        # command after a reference waits for one sent on its own state.
        self._state_serial = 0
        self._referenced = -1
        if self._done_names:
            self.create_subscription(StepDone, topics.STEP_DONE.name, self.on_step_done,
                                     topics.qos(topics.STEP_DONE))
        self.pub_description.publish(String(data=self.urdf_text))

        self.done = False
        self._last_publish_wall = 0.0
        self._started = False
        self._created = time.monotonic()
        self._ready_since = None
        if self.mode == "realtime":
            period = self.sim.control_dt / max(float(p("realtime_factor")), 1e-3)
            self.create_timer(period, self.on_realtime_tick)
        # Both modes wait for their subscribers before the first step (a real-time run
        # must not be half over before its controller has come up); lock-step also
        # re-sends its last state while no command comes.
        self.create_timer(0.05, self.on_lockstep_watchdog)
        self.get_logger().info(
            f"Bob simulated in {self.mode} mode at {1 / self.sim.control_dt:.0f} Hz "
            f"({self.sim.substeps} x {self.sim.model.opt.timestep * 1e3:.2f} ms), root {self.sim.root_mode}, "
            f"reference clip {clip.name if clip else 'none'}")

    # -- input -------------------------------------------------------------------
    def _load_clip(self, name: str):
        try:
            return load_clip(resolve_clip(name))
        except ClipError as exc:
            self._reject(f"reference clip: {exc}")
            return None

    def _reject(self, why: str, goal_id: str = "") -> None:
        self.get_logger().warning(f"rejected: {why}")
        event = Event(EventType.REJECTED, why, goal_id)
        if hasattr(self, "pub_events"):
            self.pub_events.publish(event_msg(event, self.sim.time, SOURCE))
        else:
            self._pending_events.append(event)

    def _targets_from(self, msg: JointCommand) -> np.ndarray:
        if not msg.joint_names:
            return self.sim.validate_command(msg.positions, self.command_margin)
        if len(msg.joint_names) != len(msg.positions):
            raise CommandError(f"{len(msg.joint_names)} joint names but {len(msg.positions)} positions")
        unknown = [n for n in msg.joint_names if n not in self._index]
        if unknown:
            raise CommandError(f"unknown joints {unknown[:4]}")
        targets = self.targets.copy()
        targets[[self._index[n] for n in msg.joint_names]] = msg.positions
        return self.sim.validate_command(targets, self.command_margin)

    def on_command(self, msg: JointCommand) -> None:
        if self.done or (self.mode == "lockstep" and not self._started):
            return
        if self._started and self._controller_answers():
            return
        try:
            targets = self._targets_from(msg)
        except CommandError as exc:
            self._reject(f"command for step {msg.step}: {exc}; keeping the last valid one")
            return
        self._count_clipped(targets)
        self.targets = targets
        if self.mode == "lockstep":
            if msg.step != self.sim.step_count:
                return      # a stale or duplicate answer: lock-step ignores it
            self._commanded = msg.step
            self._needs_reference = msg.after_reference
            self._reference_wait_since = time.monotonic() if msg.after_reference else None
            self._step_if_ready()

    def _controller_answers(self) -> bool:
        """A command came (valid or not: the controller is there). True when it ends a
        loss: the simulator has reset, and the command, an answer to a state of the
        episode before, is not taken."""
        now = time.monotonic()
        self._unanswered_since, self._answered, self._suspect = None, True, False
        if self._lost_since is None:
            return False
        gone, self._lost_since = now - self._lost_since, None
        self.get_logger().warning(f"a controller answers again, {gone:.2f} s after it was declared lost: "
                                  "a fresh start (reset)")
        self._reset("default", why=f"the controller came back after {gone:.2f} s lost")
        return True

    def _check_controller(self, now: float) -> None:
        """Declare the controller lost once no command has answered a state for
        `command_timeout` s, seen on two checks in a row (a command queued behind
        this timer, as after a stall of this process, gets its turn in between)."""
        since = self._unanswered_since
        over = (self.command_timeout > 0 and self._answered and self._lost_since is None
                and since is not None and now - since > self.command_timeout)
        if not over or not self._suspect:
            self._suspect = over
            return
        self._suspect, self._lost_since = False, now
        hold = ("holding Bob's last PD targets while physics goes on" if self.mode == "realtime"
                else "Bob holds still (lock-step waits for a command)")
        why = (f"controller lost: no command for {now - since:.2f} s (command_timeout {self.command_timeout:g} s); "
               f"{hold}; a controller that answers again gets a reset")
        self.get_logger().warning(why)
        self.pub_events.publish(event_msg(Event(EventType.TIMEOUT, why), self.sim.time, SOURCE))

    def _count_clipped(self, targets: np.ndarray) -> None:
        past = self.sim.range_excess(targets)
        if not past.any():
            return
        self.clipped.add(past, self.joint_names)
        if self.sim.time - self.clipped.logged_at >= 1.0 or self.clipped.logged_at > self.sim.time:
            self.get_logger().warning(self.clipped.report(self.sim.time))

    def on_step_done(self, msg: StepDone) -> None:
        self._done[msg.node] = (msg.episode, msg.step)
        if self.mode == "lockstep" and self._started and not self.done:
            self._step_if_ready()

    def _step_if_ready(self) -> None:
        """Lock-step: the next step once the command for this one is in, and each node
        of `wait_for_done` that is still there is done with this state."""
        if self._commanded != self.sim.step_count:
            return
        if self._needs_reference and self._referenced != self._state_serial:
            return      # the skill change's reference is still on its way: the root mode it sets applies now
        now = (self.sim.episode, self.sim.step_count)
        if any(self._done.get(n, (-1, -1)) != now for n in self._done_alive):
            return
        self._commanded, self._needs_reference = -1, False
        self.advance()

    def _refresh_done_nodes(self) -> None:
        there = {i.node_name for i in self.get_publishers_info_by_topic(topics.STEP_DONE.name)}
        alive = {n for n in self._done_names if n in there}
        for gone in sorted(self._done_alive - alive):
            self.get_logger().warning(f"{gone} no longer sends StepDone: stepping on without waiting for it")
        for came in sorted(alive - self._done_alive):
            self.get_logger().info(f"lock-step waits for {came}'s StepDone too")
        self._done_alive = alive

    def on_goal(self, msg: TaskGoal) -> None:
        try:
            goal = Goal.checked(msg.type, (msg.position.x, msg.position.y, msg.position.z), msg.radius,
                                msg.limb, msg.min_speed, msg.timeout, msg.id, self.sim.config.strike,
                                frame=msg.header.frame_id)
        except GoalError as exc:
            self._reject(f"goal {msg.id!r}: {exc}{self._kept()}", msg.id)
            return
        at = stamp_to_sec(msg.header.stamp)
        if at > self.sim.time + 1e-9:
            # Scheduled: it takes effect with the first step at or after its stamp.
            self.scheduled_goal = (at, goal)
            return
        self._set_goal(goal)

    def _set_goal(self, goal: Goal) -> None:
        self.scheduled_goal = None
        if goal.type == GoalType.NAVIGATE:
            # Placed now, from where Bob is (a `bob` goal; its time limit); out of reach: refused,
            # and the goal open now stays open.
            s = self.sim.state()
            try:
                goal = place_navigate(goal, s.root_pos, s.root_quat, self.navigate_rules, self.sim.config.floor_size)
            except GoalError as exc:
                self._reject(f"goal {goal.id!r}: {exc}{self._kept()}", goal.id)
                return
        elif goal.type == GoalType.STRIKE:
            # In the world from now (a `bob` goal from Bob's pelvis now): GOAL_SET says where.
            s = self.sim.state()
            goal = place_strike(goal, s.root_pos, s.root_quat)
        # An open navigate goal that this one replaces ends, with an event that says so.
        self._publish_events(self.sim.goals.replaced_by(goal, self.sim.time))
        self.sim.set_goal(goal)
        self.goal_marker = goal if goal.type != GoalType.NONE else None
        kind = GoalType(goal.type).name.lower()
        limit = goal.timeout if goal.type == GoalType.NAVIGATE else 0.0     # the time limit, s
        self.pub_events.publish(event_msg(Event(EventType.GOAL_SET, kind, goal.id, tuple(goal.position), limit),
                                          self.sim.time, SOURCE))
        self._publish_events(self.sim.goals.navigate_started(self.sim.data, self.sim.time))
        if _listened(self.pub_markers):
            self.publish_markers()

    def _kept(self) -> str:
        """What a refused goal leaves open, for its REJECTED event."""
        goal = self.sim.goals.goal
        return f"; goal {goal.id!r} stays open" if goal is not None else ""

    def _publish_events(self, events: list[Event]) -> None:
        """A step's (or a goal's) events, out: a goal's end takes its marker away, a hit
        shows where it was, and a fall ends an open navigate goal (its FALL names it)."""
        for e in events:
            if e.type == EventType.FALL:
                e = self.sim.goals.fell(e)
            self.pub_events.publish(event_msg(e, self.sim.time, SOURCE))
            if e.type in (EventType.HIT, EventType.SUCCESS, EventType.FAILED, EventType.TIMEOUT) or (
                    e.type == EventType.FALL and e.goal_id):
                self.goal_marker = None
                if e.type == EventType.HIT:
                    self.hit_marker = (e.position, self.sim.time)

    def on_reference(self, msg: ReferenceMotion) -> None:
        if msg.episode != self.sim.episode or msg.step > self.sim.step_count:
            # Sent for an episode that is over (a reset crossed it), or by a run before this
            # simulator started (a step it has not reached): the policy node resends.
            self.get_logger().info(f"ignoring the reference for episode {msg.episode}, step {msg.step} "
                                   f"(now episode {self.sim.episode}, step {self.sim.step_count})")
            return
        # Taken in, or refused with the reason: either way a command waiting on it may go
        # (noted first: putting Bob on it below sends a new state).
        self._referenced = self._state_serial
        try:
            self._take_reference(msg)
        finally:
            if self.mode == "lockstep" and self._started and not self.done:
                self._step_if_ready()

    def _take_reference(self, msg: ReferenceMotion) -> None:
        if not msg.clip:
            self._take_no_reference(msg)
            return
        numbers = (msg.clip_time, msg.yaw, msg.offset.x, msg.offset.y, msg.offset.z)
        try:
            if not all(np.isfinite(numbers)):
                raise ValueError("NaN or infinite clip time, yaw or offset")
            clip = self._clips.get(msg.clip) or load_clip(resolve_clip(msg.clip))
            placement = Placement(msg.clip_time, stamp_to_sec(msg.header.stamp), msg.yaw,
                                  np.array([msg.offset.x, msg.offset.y, msg.offset.z]))
            held = self.sim.root_mode == "reference"
            self.sim.set_reference(clip, placement)
            if self.root_per_skill:
                self.sim.set_root_mode("reference" if msg.hold_root else "free")
            if msg.respawn:
                # Recovery after a fall: Bob on the reference, and that state sent again.
                self.pub_events.publish(event_msg(self.sim.respawn(msg.skill), self.sim.time, SOURCE))
                self._send_new_state()
            elif self.root_per_skill and held and not msg.hold_root:
                # A trained skill takes over from a carried one: Bob on its reference, and
                # that state sent again (same step), which the policy node answers.
                self.sim.place_on_reference()
                self._send_new_state()
        except (ValueError, ClipError) as exc:
            self._reject(f"reference {msg.clip!r} for skill {msg.skill!r}: {exc}")
            return
        self._clips[msg.clip] = clip
        self.get_logger().info(f"reference: skill {msg.skill} ({msg.controller}), clip {msg.clip} "
                               f"from {msg.clip_time:.2f} s at step {msg.step}, root {self.sim.root_mode}")

    def _take_no_reference(self, msg: ReferenceMotion) -> None:
        """A skill that follows no clip (a prior policy, bob_policy.skills.strike_prior): no
        ghost while it runs, and Bob's root his own; nothing to put him on."""
        try:
            if msg.respawn:
                raise ValueError("a respawn needs a clip to put Bob on")
            if self.sim.root_mode == "reference" and not self.root_per_skill:
                raise ValueError("root_mode 'reference' carries Bob's root along a clip, and this skill follows none")
            self.sim.set_root_mode("free")
            self.sim.set_reference(None)
        except ValueError as exc:
            self._reject(f"reference for skill {msg.skill!r}: {exc}")
            return
        self.get_logger().info(f"reference: skill {msg.skill} ({msg.controller}) follows no clip from step "
                               f"{msg.step}: no ghost, root free")

    def on_reset(self, request: ResetSim.Request, response: ResetSim.Response):
        try:
            clip = load_clip(resolve_clip(request.clip)) if request.clip else None
            event = self._reset(request.mode, clip=clip, phase=request.phase)
        except (ValueError, ClipError) as exc:
            self._reject(f"reset: {exc}")
            response.success, response.message = False, str(exc)
            response.episode = self.sim.episode
            return response
        response.success, response.message, response.episode = True, event.detail, self.sim.episode
        return response

    def _reset(self, mode: str, clip=None, phase: float = 0.0, why: str = "") -> Event:
        """A new episode (ValueError, nothing changed, for a bad request); its RESET event
        and first state go out."""
        if mode == "default" and self.home_clip is not None:
            # `default`: a state the running skill can carry on from. The rest pose is not
            # one: no skill was trained to start from it (the trained walk fell 1.2-2.1 s
            # after such resets, 3 of 3). Bob goes on the app's start clip (the strike app's
            # initial skill's) at its first frame, at the origin, as every run starts; the
            # policy node's new episode finds him on its initial skill's reference there and
            # keeps it (SkillManager._start_episode).
            self.sim.set_reference(self.home_clip)
            event = self.sim.reset("clip", phase=0.0)
            event = replace(event, detail=f"episode {self.sim.episode} (default: {self.home_clip.name} "
                                          "at its first frame)")
        else:
            event = self.sim.reset(mode, clip=clip, phase=phase)
        if why:
            event = replace(event, detail=f"{event.detail}: {why}")
        self.targets = self.sim.data.ctrl[self.sim.layout.actuator_idx].copy()
        self._commanded, self._needs_reference = -1, False
        self._state_serial += 1
        self.get_logger().info(f"reset: {event.detail}")
        self.pub_events.publish(event_msg(event, self.sim.time, SOURCE))
        self.publish_all()
        return event

    # -- stepping --------------------------------------------------------------------
    def advance(self) -> None:
        events = self.sim.step(self.targets)
        self._state_serial += 1
        self._publish_events(events)
        # A scheduled goal due now is watched from the coming step: set before this state
        # goes out, so the state says so (BobState.goal_id) and the policy answers it with
        # the goal in view, however late the goal's own message reaches the policy node.
        if self.scheduled_goal is not None and self.sim.time >= self.scheduled_goal[0] - 1e-9:
            self._set_goal(self.scheduled_goal[1])
        self.publish_all()
        self.run_steps += 1
        # Simulated time over the whole run: a reset starts the episode's clock again, not the run's.
        if self.duration > 0 and self.run_steps * self.sim.control_dt >= self.duration - 1e-9:
            self.done = True
            self.get_logger().info(f"reached duration {self.duration:g} s after {self.run_steps} steps "
                                   f"(episode {self.sim.episode}, step {self.sim.step_count})")

    def finished(self) -> bool:
        """The spin loop's end: the duration reached, or a stop signal (then no callback
        steps or publishes any more, and the node shuts down between callbacks)."""
        if self.stop.requested and not self.done:
            self.done = True
            self.get_logger().info(f"{self.stop.signal}: stopping after {self.run_steps} steps")
        return self.done

    def on_realtime_tick(self) -> None:
        if self._started and not self.done:
            self.advance()

    def on_lockstep_watchdog(self) -> None:
        if self.done:
            return
        now = time.monotonic()
        if self._started:
            self._check_controller(now)
        if self._done_names:
            before = len(self._done_alive)
            self._refresh_done_nodes()
            if self._started and len(self._done_alive) < before:
                self._step_if_ready()       # a node that went away is waited for no more
        if not self._started:
            wanted = int(self.get_parameter("min_subscribers").value)
            if self.pub_state.get_subscription_count() >= wanted and not self._missing_subscribers():
                # Matched on /bob/state; give discovery of the other topics a moment.
                self._ready_since = self._ready_since or now
                if now - self._ready_since < 0.5:
                    return
            elif now - self._created < float(self.get_parameter("wait_timeout").value):
                return
            else:
                self.get_logger().warning(f"starting with {self.pub_state.get_subscription_count()} of "
                                          f"{wanted} /bob/state subscribers (missing: "
                                          f"{self._missing_subscribers() or 'none by name'})")
            self._started = True
            self.publish_all()
            return
        if self.mode != "lockstep":
            return
        since = self._reference_wait_since
        if (self._needs_reference and self._commanded == self.sim.step_count and since is not None
                and now - since > float(self.get_parameter("reference_timeout").value)):
            # Its reference never came (refused as another episode's, lost): step on the command.
            self.get_logger().warning(f"step {self.sim.step_count}: the command's reference did not arrive in "
                                      f"{now - since:.1f} s; stepping without it")
            self._needs_reference, self._reference_wait_since = False, None
            self._step_if_ready()
            return
        if now - self._last_publish_wall > float(self.get_parameter("lockstep_resend").value):
            self.publish_state()

    def _missing_subscribers(self) -> list[str]:
        names = [n for n in str(self.get_parameter("wait_for").value).split(",") if n]
        if not names:
            return []
        there = {i.node_name for i in self.get_subscriptions_info_by_topic(topics.STATE.name)}
        missing = [n for n in names if n not in there]
        events = [n for n in str(self.get_parameter("wait_for_events").value).split(",") if n]
        if events:
            listening = {i.node_name for i in self.get_subscriptions_info_by_topic(topics.EVENTS.name)}
            missing += [f"{n} (on {topics.EVENTS.name})" for n in events if n not in listening and n not in missing]
        # A node lock-step waits for must be waited for from the first step on.
        return missing + [n for n in self._done_names if n not in self._done_alive and n not in missing]

    # -- output ------------------------------------------------------------------------
    def publish_all(self) -> None:
        for e in self._pending_events:
            self.pub_events.publish(event_msg(e, self.sim.time, SOURCE))
        self._pending_events.clear()
        t = stamp(self.sim.time)
        self.pub_clock.publish(Clock(clock=t))
        s = self.sim.state()
        # What only RViz and the recorder read is built only while one of them listens:
        # Bob's and the ghost's 62 transforms cost a lock-step step more than its physics.
        if _listened(self.pub_joints):
            js = JointState(name=self.joint_names, position=floats(s.joint_pos), velocity=floats(s.joint_vel),
                            effort=floats(self.sim.data.actuator_force[self.sim.layout.actuator_idx]))
            js.header.stamp = t
            self.pub_joints.publish(js)
        want_tf, want_ref = _listened(self.pub_tf), _listened(self.pub_ref_joints)
        ref = self.sim.reference_pose() if self.publish_reference and (want_tf or want_ref) else None
        if want_tf:
            tfs = list(self.tf_bob.edges(s.root_pos, s.root_quat, s.joint_pos, t))
            if ref is not None:
                tfs += self.tf_reference.edges(ref.root_pos, ref.root_quat, ref.joint_pos, t)
            self.pub_tf.publish(TFMessage(transforms=tfs))
        if ref is not None and want_ref:
            rjs = JointState(name=self.joint_names, position=floats(ref.joint_pos), velocity=floats(ref.joint_vel))
            rjs.header.stamp = t
            self.pub_ref_joints.publish(rjs)
        if _listened(self.pub_markers):
            self.publish_markers()
        self.publish_state(s)

    def _send_new_state(self) -> None:
        """Bob was put somewhere new within this step: that state, as a new one (a
        command after a reference must wait for one sent on it)."""
        self._state_serial += 1
        self.publish_state()

    def publish_state(self, s=None) -> None:
        s = s or self.sim.state()
        self.pub_state.publish(self.state_messages.fill(s))
        self._last_publish_wall = time.monotonic()
        if self._unanswered_since is None:
            self._unanswered_since = self._last_publish_wall

    def publish_markers(self) -> None:
        t = stamp(self.sim.time)
        markers = []
        target = Marker(ns="target", id=0, type=Marker.SPHERE)
        target.header.frame_id, target.header.stamp = "world", t
        goal = self.goal_marker
        if goal is None:
            target.action = Marker.DELETE
        else:
            target.action = Marker.ADD
            target.pose.position = point(goal.position)
            target.pose.orientation = quaternion((1, 0, 0, 0))
            d = 2 * goal.radius
            if goal.type == GoalType.NAVIGATE:
                target.type = Marker.CYLINDER
                target.pose.position.z = 0.01
                target.scale.x, target.scale.y, target.scale.z = d, d, 0.02
            else:
                target.scale.x = target.scale.y = target.scale.z = d
            target.color.r, target.color.g, target.color.b, target.color.a = 0.9, 0.2, 0.2, 0.6
        markers.append(target)
        markers.append(self._goal_pole(goal, t))
        hit = Marker(ns="hit", id=0, type=Marker.SPHERE)
        hit.header.frame_id, hit.header.stamp = "world", t
        if self.hit_marker is not None and self.sim.time - self.hit_marker[1] < 1.0:
            hit.action = Marker.ADD
            hit.pose.position = point(self.hit_marker[0])
            hit.pose.orientation = quaternion((1, 0, 0, 0))
            hit.scale.x = hit.scale.y = hit.scale.z = 0.12
            hit.color.r, hit.color.g, hit.color.b, hit.color.a = 0.1, 0.9, 0.2, 0.9
        else:
            hit.action = Marker.DELETE
        markers.append(hit)
        self.pub_markers.publish(MarkerArray(markers=markers))

    @staticmethod
    def _goal_pole(goal: Optional[Goal], t) -> Marker:
        """A navigate goal's pole (ns `goal_pole`): a thin 1.8 m post on its disc, to be seen
        from afar; DELETE while no navigate goal is open."""
        pole = Marker(ns="goal_pole", id=0, type=Marker.CYLINDER)
        pole.header.frame_id, pole.header.stamp = "world", t
        if goal is None or goal.type != GoalType.NAVIGATE:
            pole.action = Marker.DELETE
            return pole
        pole.action = Marker.ADD
        pole.pose.position = point((goal.position[0], goal.position[1], 0.9))
        pole.pose.orientation = quaternion((1, 0, 0, 0))
        pole.scale.x, pole.scale.y, pole.scale.z = 0.06, 0.06, 1.8
        pole.color.r, pole.color.g, pole.color.b, pole.color.a = 0.9, 0.2, 0.2, 0.9
        return pole


class ClipCount:
    """Targets clipped to their joint ranges (past them by less than `command_margin`):
    counted, and reported at most once a simulated second."""

    def __init__(self):
        self.commands = self.targets = 0               # since the start
        self.recent = 0                                # commands since the last report
        self.worst = 0.0                               # rad past, since the last report
        self.joints: set = set()
        self.logged_at = -float("inf")

    def add(self, past: np.ndarray, names) -> None:
        self.commands += 1
        self.recent += 1
        self.targets += int(np.count_nonzero(past))
        self.worst = max(self.worst, float(past.max()))
        self.joints.update(names[i] for i in np.flatnonzero(past))

    def report(self, now: float) -> str:
        line = (f"clipped to the joint ranges: {self.recent} command(s) since the last report, up to "
                f"{self.worst:.3f} rad past ({', '.join(sorted(self.joints)[:4])}); {self.commands} commands, "
                f"{self.targets} targets in all")
        self.recent, self.worst, self.joints, self.logged_at = 0, 0.0, set(), now
        return line


def _non_negative(name: str, value) -> float:
    v = float(value)
    if not v >= 0.0:
        raise ValueError(f"parameter {name} must be >= 0, got {value!r}")
    return v


def _listened(pub) -> bool:
    return pub.get_subscription_count() > 0


def _finish(node: SimNode, wait_s: float = 5.0) -> None:
    # What was published last reaches every reliable subscriber before this process goes (a
    # recorder that runs behind would lose the run's last steps with the writer), at most wait_s.
    end = time.monotonic() + wait_s
    for pub in (node.pub_state, node.pub_events, node.pub_tf, node.pub_joints, node.pub_clock, node.pub_markers,
                node.pub_ref_joints):
        try:
            pub.wait_for_all_acked(Duration(seconds=max(end - time.monotonic(), 0.0)))
        except Exception:       # the context already gone (a second Ctrl-C): nothing to wait for
            break
    if node.clipped.commands:
        # print, not the logger: the ROS context may be gone (a second Ctrl-C).
        print(f"[bob_sim] {node.clipped.commands} commands had targets clipped to the joint ranges "
              f"({node.clipped.targets} targets)", file=sys.stderr)


def main(args=None) -> int:
    return run_node(SimNode, "bob_sim", args, until=SimNode.finished, on_exit=_finish)


if __name__ == "__main__":
    sys.exit(main())
