"""The policy node: turns /bob/state into PD targets on /bob/command.

Answers every state with one command carrying the state's step, so it drives the
simulator in lock-step as well as in real time. The controller comes from the
`controller` parameter:
- `clip_tracking`: follow the `clip` parameter's reference as PD targets;
- `policy`: a trained policy (the `policy` parameter names a shipped policy,
  e.g. `walk`, or a checkpoint folder);
- `skills`: a policy set (`policy_set`: a name in config/policy_sets/ or a YAML
  path) run by the skill manager (bob_policy.skills.manager): skills switched on
  /skill_select and by strike goals on /task_goal, hits from /bob/events; each
  skill's reference goes out on /bob/reference, each switch as a SKILL_CHANGED
  event, refused input as a REJECTED event. A set with a prior (`prior:`; the
  `prior` parameter, a checkpoint folder or shipped name, in its place) hands it the
  strike goals it takes, shown where the simulator placed them (its GOAL_SET event:
  bob_policy.skills.strike_prior); a prior that is not a complete walk-and-strike
  prior is refused at start-up with the reason;
- `styles`: one multi-skill policy (`policy`) for the skills of a skill set
  (`skill_set`: a name in bob_sim's config/skill_sets/ or a YAML path), the skill
  chosen by the one-hot it feeds the network (bob_policy.skills.styles): /skill_select by
  name, index or one-hot, switched as training switches; the same skill manager,
  references, events and rejections as `skills`. A policy whose skill set is not the
  app's is refused at start-up with the reason.
- `navigate`: a prior policy (AMP or APP, `policy`: a checkpoint folder or a shipped
  navigate policy's name) that walks Bob to the NAVIGATE goal the simulator watches
  (BobState.goal_id), where the simulator placed it (its GOAL_SET event), with the
  training env's own observation and absolute PD targets (bob_policy.skills.navigate); a
  folder that is not a complete navigate policy is refused at start-up with the
  reason. Bob starts on the clip of its dataset's skill `initial_skill` (default
  stand), and after `recover_after_fall` s fallen he is put back on his feet there.
With `stats_file` set, the node writes its latency statistics there as JSON when
it exits (what `./bob bench app` reads).
"""
from __future__ import annotations

import gc
import json
import sys
import time
from pathlib import Path
from typing import Optional

import numpy as np
from rclpy.node import Node

from bob_description.ros.node import run_node
from bob_description.ros.stopping import StopRequest
from bob_description.ros.tf import stamp, stamp_to_sec, vector
from bob_interfaces.msg import BobState, JointCommand, ReferenceMotion, SkillSelect, TaskEvent, TaskGoal
from bob_retarget.clip import ClipError, load_clip
from bob_retarget.library import resolve_clip
from bob_sim.bench.timing import summary
from bob_sim.nodes import topics
from bob_sim.nodes.ros_convert import body_rows, event_msg

from ..skills.controllers import ClipTracking, LearnedImitation, Observation

CONTROL_DT = 1.0 / 30.0
SOURCE = "bob_policy"


class EarlyInputs:
    """Selections and goals that arrive before the state they were sent on. The script
    node answers each state with its selections (stamped with that state's time) and
    goals for now (stamped just after it) as this node answers it with a command; when
    the script is the quicker of the two, its input would apply to that same state,
    otherwise to the next: a lock-step run would switch one step earlier or later from
    run to run. Held here, it applies to the state after the one it was sent on, every
    time: held when stamped for a state this node has not answered yet (within a
    control step after the last one answered, or back in time: a new episode's), due
    once that state has been answered. A stamp further ahead (a goal scheduled for
    later, which selects its skill at once; a wall-clock stamp) is not held, and
    nothing is held longer than a control step past its stamp."""

    EPS = 1e-5          # s: stamps this close are the same state (goals are stamped 1 us after theirs)

    def __init__(self, dt: float):
        self.window = 1.5 * dt
        self.items: list[list] = []          # [sent_on, item, its state answered]
        self.answered: Optional[float] = None    # time of the last state answered

    def hold(self, sent_on: float, item) -> bool:
        a, w = self.answered, self.window
        if a is None:
            early = sent_on <= w             # before the first state: sent on one of the first
        else:
            early = a + self.EPS < sent_on <= a + w or sent_on < a - w
        if early:
            self.items.append([sent_on, item, False])
        return early

    def take_goal(self, goal_id: str) -> list:
        """A held goal the state being answered names (BobState.goal_id): the simulator
        watches it from this state on, so it applies now, however early it came."""
        out = [e[1] for e in self.items if goal_id and isinstance(e[1], TaskGoal) and e[1].id == goal_id]
        self.items = [e for e in self.items if not (goal_id and isinstance(e[1], TaskGoal) and e[1].id == goal_id)]
        return out

    def due(self, now: float) -> list:
        """The held items due on the state at `now`, which this node now answers."""
        out, keep = [], []
        for entry in self.items:
            sent_on, item, seen = entry
            if (seen and now > sent_on + self.EPS) or now > sent_on + self.window:
                out.append(item)
            else:
                entry[2] = seen or now >= sent_on - self.EPS
                keep.append(entry)
        self.items = keep
        self.answered = now
        return out


class TaskSync:
    """A state answered only with the task it names in view. The simulator says in each
    state which goal it watches (BobState.goal_id); the goal's own message (from the
    script or a user) and the event that ends it (HIT, TIMEOUT, FAILED) come on other
    topics, which keep no order with /bob/state: a strike policy would see a target one
    step early or late from run to run, and a lock-step run would not repeat. So a
    state waits here, for at most MAX_WAIT_S of wall-clock time, for
      - the TaskGoal it names, if this node has not had it yet, and for one shown where
        the simulator placed it (`placing`: a `bob` goal, a prior's), its GOAL_SET;
      - the end event of the goal this node pursues, once a state names no goal after
        one that named it (a goal replaced by another ends without one)."""

    MAX_WAIT_S = 0.5
    LATE = "the task the simulator reports did not reach this node in time; answering without it"

    def __init__(self):
        self.seen: set[str] = set()         # ids of the TaskGoals received
        self.placing: set[str] = set()      # ... of those, the ones shown where the simulator placed them
        self.placed: set[str] = set()       # ids of the goals the simulator set (GOAL_SET)
        self.named = ""                     # the goal the last state answered named
        self.held = None                    # the state waiting
        self._since: Optional[tuple[tuple, float]] = None    # (what is waited for, wall-clock) since when

    def wait_for(self, goal_id: str, pursued: Optional[str]) -> str:
        """"" to answer the state now, "goal" or "end" to wait, "late" to answer anyway.
        An end is waited for only where the state before named the pursued goal: one the
        simulator replaced by another (a goal this node does not pursue, say) ends without
        an event, and waiting for one stalled each such state MAX_WAIT_S (the soak's flood)."""
        why = ""
        if goal_id and (goal_id not in self.seen or (goal_id in self.placing and goal_id not in self.placed)):
            why = "goal"
        elif pursued and pursued == self.named and not goal_id:
            why = "end"
        if not why:
            self._since = None
            self.named = goal_id
            return ""
        now = time.monotonic()
        key = (why, goal_id if why == "goal" else pursued)
        if self._since is None or self._since[0] != key:
            self._since = (key, now)      # (in real time, later states wait for the same thing)
        if now - self._since[1] > self.MAX_WAIT_S:
            self._since = None
            self.seen.add(goal_id)
            self.placed.add(goal_id)
            self.named = goal_id
            return "late"
        return why


class PolicyNode(Node):
    def __init__(self):
        super().__init__("bob_policy")
        self.declare_parameter("controller", "clip_tracking")
        self.declare_parameter("clip", "walk")
        self.declare_parameter("policy", "walk")
        self.declare_parameter("policy_set", "strike")
        self.declare_parameter("initial_skill", "")
        self.declare_parameter("world_config", "")
        self.declare_parameter("control_rate", 30.0)
        self.declare_parameter("stats_file", "")
        self.declare_parameter("skill_set", "walk_styles")
        self.declare_parameter("recover_after_fall", 2.0)
        self.declare_parameter("prior", "")       # `skills`: the set's prior policy in place of its own
        # The simulator runs root_mode `skill`: at a handover it puts Bob on the new reference
        # and sends that state again, and the command waits for it (see on_state).
        self.declare_parameter("handover", False)
        kind = self.get_parameter("controller").value
        self.dt = 1.0 / float(self.get_parameter("control_rate").value)
        self.manager = None
        self.navigator = None
        self.pub = self.create_publisher(JointCommand, topics.COMMAND.name, topics.qos(topics.COMMAND))
        self.pub_events = self.create_publisher(TaskEvent, topics.EVENTS.name, topics.qos(topics.EVENTS))
        if kind == "clip_tracking":
            clip_name = self.get_parameter("clip").value
            try:
                clip = load_clip(resolve_clip(clip_name))
            except ClipError as exc:
                raise ValueError(f"clip {clip_name!r}: {exc}") from None
            self.controller = ClipTracking(clip, self.dt)
        elif kind == "policy":
            from ..checkpoints.library import resolve_policy     # imports torch: only when a policy runs
            self.controller = LearnedImitation(resolve_policy(self.get_parameter("policy").value), self.dt)
        elif kind == "skills":
            self._start_skills()
        elif kind == "styles":
            self._start_styles()
        elif kind == "navigate":
            self._start_navigate()
        else:
            raise ValueError(f"unknown controller {kind!r}; available: clip_tracking, policy, skills, styles, "
                             "navigate")
        self.create_subscription(BobState, topics.STATE.name, self.on_state, topics.qos(topics.STATE))
        self.latencies: list[float] = []
        self.cpu_times: list[float] = []
        self.latency_steps: list[int] = []     # the step each latency is for
        self.parse_times: list[float] = []     # BobState -> SkillState
        self.act_times: list[float] = []       # the skill manager and the skill's controller
        self._early = EarlyInputs(self.dt)    # selections and goals sent on a state not answered yet
        self._task = TaskSync()               # a state waits for the goal messages it names
        self._feet = None
        self.stop = StopRequest().install()     # signals end the spin between callbacks
        self.get_logger().info(f"controller {self.controller.name}")

    # -- skills ------------------------------------------------------------------------
    def _start_skills(self) -> None:
        from ..skills.skill_controllers import load_skills
        from ..skills.policy_sets import load_policy_set

        pset = load_policy_set(self.get_parameter("policy_set").value)
        self._start_manager(pset, *load_skills(pset, self.dt, log=self.get_logger().info,
                                               prior=self.get_parameter("prior").value))

    def _start_styles(self) -> None:
        from ..skills.styles import StylesConfig, load_styles

        p = lambda name: self.get_parameter(name).value  # noqa: E731
        cfg = StylesConfig(policy=p("policy"), skill_set=p("skill_set"), initial=p("initial_skill"),
                           recover_after_fall=float(p("recover_after_fall")))
        pset, controllers, resolved = load_styles(cfg, self.dt, log=self.get_logger().info)
        self._start_manager(pset, controllers, resolved, [])

    def _start_manager(self, pset, controllers: dict, resolved: dict, problems: list) -> None:
        from bob_description.spec import load_spec
        from bob_sim.core.world import WorldConfig

        from ..skills.manager import SkillManager

        world = WorldConfig.load(self.get_parameter("world_config").value or None)
        self.manager = SkillManager(pset, controllers, resolved, self.dt, load_spec().link_names,
                                    initial=self.get_parameter("initial_skill").value or None,
                                    world_strike=world.strike)
        for why in problems:
            self.manager.reject(f"policy set {pset.name!r}: {why}")
        # Logged now; published with the first state, when the recorder is surely listening.
        for e in self.manager.pending:
            self.get_logger().warning(f"rejected: {e.detail}")
        self.controller = self.manager
        self.pub_reference = self.create_publisher(ReferenceMotion, topics.REFERENCE.name,
                                                   topics.qos(topics.REFERENCE))
        self.create_subscription(SkillSelect, topics.SKILL_SELECT.name, self.on_select,
                                 topics.qos(topics.SKILL_SELECT))
        self.create_subscription(TaskGoal, topics.TASK_GOAL.name, self.on_goal, topics.qos(topics.TASK_GOAL))
        self.create_subscription(TaskEvent, topics.EVENTS.name, self.on_event, topics.qos(topics.EVENTS))

    def _flush_events(self) -> None:
        for e in self.manager.pending:
            # Stamped with the state being answered (0 before the first).
            self.pub_events.publish(event_msg(e, self._early.answered or 0.0, SOURCE))
        self.manager.pending = []

    def on_select(self, msg: SkillSelect) -> None:
        if not self._early.hold(stamp_to_sec(msg.header.stamp), msg):
            self._select(msg)

    def _select(self, msg: SkillSelect) -> None:
        why = self.manager.select(msg.name, msg.index, list(msg.one_hot))
        if why:
            self.get_logger().warning(f"rejected: {why}")
        else:
            self.get_logger().info(f"skill {self.manager.wanted!r} selected")
        self._flush_events()

    def on_goal(self, msg: TaskGoal) -> None:
        self._task.seen.add(msg.id)
        if self.manager.placed_by_simulator(msg.type, msg.limb, msg.header.frame_id or "world"):
            self._task.placing.add(msg.id)          # shown where the simulator placed it: its GOAL_SET too
        if not self._early.hold(stamp_to_sec(msg.header.stamp), msg):
            self._goal(msg)
        self._answer_held()

    def _goal(self, msg: TaskGoal) -> None:
        p = msg.position
        why = self.manager.set_goal(msg.type, (p.x, p.y, p.z), msg.radius, msg.limb, msg.min_speed, msg.timeout,
                                    msg.id, active_from=stamp_to_sec(msg.header.stamp),
                                    frame=msg.header.frame_id or "world")
        if why:
            self.get_logger().warning(f"not pursued: {why}")
        self._flush_events()

    def on_event(self, msg: TaskEvent) -> None:
        if msg.source != SOURCE:
            if msg.type == TaskEvent.GOAL_SET and msg.detail == "strike":
                self.manager.place(msg.goal_id, (msg.position.x, msg.position.y, msg.position.z))
                self._task.placed.add(msg.goal_id)
            self.manager.on_event(msg.type, msg.goal_id, msg.source)
            self._answer_held()

    def _answer_held(self) -> None:
        if self._task.held is not None:
            held, self._task.held = self._task.held, None
            self.on_state(held)

    def _publish_reference(self, r) -> None:
        p = r.placement
        # The clip's time at this message's stamp: a kept placement started earlier.
        msg = ReferenceMotion(episode=r.episode, step=r.step, skill=r.skill, controller=r.controller,
                              stand_in=r.stand_in, hold_root=r.hold_root, respawn=r.respawn, clip=r.clip,
                              clip_time=p.clip_time_at(r.time), yaw=p.yaw, offset=vector(p.offset))
        msg.header.stamp = stamp(r.time)
        msg.header.frame_id = "world"
        self.pub_reference.publish(msg)

    # -- navigate --------------------------------------------------------------------------
    def _start_navigate(self) -> None:
        from ..skills.navigate import FallRecovery, GoalInView, NavigateController, check_navigate_policy, resolve_navigate

        p = lambda name: self.get_parameter(name).value  # noqa: E731
        policy = check_navigate_policy(resolve_navigate(p("policy")))
        self.controller = self.navigator = NavigateController(policy)
        self._goals = GoalInView()
        self._recovery = FallRecovery(float(p("recover_after_fall")))
        self._start_name = policy.start_clip(p("initial_skill"))
        self._start_clip = load_clip(resolve_clip(self._start_name))
        self.pub_reference = self.create_publisher(ReferenceMotion, topics.REFERENCE.name,
                                                   topics.qos(topics.REFERENCE))
        self.create_subscription(TaskEvent, topics.EVENTS.name, self.on_navigate_event, topics.qos(topics.EVENTS))

    def on_navigate_event(self, msg: TaskEvent) -> None:
        """The simulator set a goal: where it placed it (a navigate goal), and that it is known."""
        if msg.type == TaskEvent.GOAL_SET and msg.source != SOURCE:
            if msg.detail == "navigate":
                self._goals.place(msg.goal_id, (msg.position.x, msg.position.y))
            self._task.seen.add(msg.goal_id)
            self._answer_held()

    def _navigate(self, msg: BobState) -> Optional[np.ndarray]:
        """The PD targets for a state of the navigate app; None: not answered now (the goal
        it names is on its way, or Bob is being put back on his feet)."""
        why = self._task.wait_for(msg.goal_id, None)
        if why == "late":
            self.get_logger().warning(f"step {msg.step}: {TaskSync.LATE}")
        elif why:
            self._task.held = msg
            return None
        self._task.held = None
        o = observation(msg)
        if self._recovery.due(msg.episode, msg.step, o.time, msg.fallen):
            self._respawn(msg, o)
            return None         # the simulator sends the state Bob is put in: that one is answered
        goal = self._goals.goal(msg.episode, msg.goal_id, o.root_pos)
        return self.navigator.act(o, goal)

    def _respawn(self, msg: BobState, o) -> None:
        from ..skills.navigate import respawn_placement

        p = respawn_placement(self._start_clip, o.root_pos, o.root_quat, o.time)
        ref = ReferenceMotion(episode=msg.episode, step=msg.step, skill="navigate", controller=self.navigator.name,
                              stand_in=False, hold_root=False, respawn=True, clip=self._start_name,
                              clip_time=p.clip_time, yaw=p.yaw, offset=vector(p.offset))
        ref.header = msg.header
        self.pub_reference.publish(ref)
        self.get_logger().info(f"t={o.time:.2f} s: Bob fell; back on his feet on {self._start_name}")

    # -- every state -----------------------------------------------------------------------
    def on_state(self, msg: BobState) -> None:
        start, cpu = time.perf_counter(), time.thread_time()
        after_reference = False
        try:
            if self.manager is not None:
                goal = self.manager.goal
                why = self._task.wait_for(msg.goal_id, goal.id if goal is not None else None)
                if why == "late":
                    self.get_logger().warning(f"step {msg.step}: {TaskSync.LATE}")
                elif why:
                    self._task.held = msg
                    return
                # A state waiting here is answered by this one (lock-step re-sends it; in real
                # time a newer one came): answered later, it would look like a step back, a new
                # episode (the soak's flood of goals restarted the walk mid-episode this way).
                self._task.held = None
                s = self.skill_state(msg)
                for m in self._early.take_goal(msg.goal_id) + self._early.due(s.time):
                    self._select(m) if isinstance(m, SkillSelect) else self._goal(m)
                self.parse_times.append(time.perf_counter() - start)
                started = time.perf_counter()
                result = self.manager.step(s)
                self.act_times.append(time.perf_counter() - started)
                # The reference first: the simulator carries the root on it from the next step.
                if result.reference is not None:
                    self._publish_reference(result.reference)
                for e in result.events:
                    self.pub_events.publish(event_msg(e, s.time, SOURCE))
                for line in result.log:
                    self.get_logger().info(line)
                if result.respawn or (result.handover and self.get_parameter("handover").value):
                    # The state Bob is handed over (or put back on his feet) in comes next (same
                    # step): answer that one, so lock-step advances only on a command for where
                    # Bob really is.
                    return
                targets = result.targets
                after_reference = result.reference is not None
            elif self.navigator is not None:
                targets = self._navigate(msg)
                if targets is None:
                    return
            else:
                targets = self.controller.act(observation(msg))
        except ValueError as exc:       # e.g. NaN in the state: say so, send nothing
            self.get_logger().error(f"step {msg.step}: {exc}")
            return
        cmd = JointCommand(step=msg.step, positions=np.asarray(targets, dtype=float).tolist(),
                           after_reference=after_reference)
        cmd.header.stamp = msg.header.stamp
        self.pub.publish(cmd)
        self.latencies.append(time.perf_counter() - start)
        self.latency_steps.append(msg.step)
        # The node's own work, without the time it waited for a core (other processes).
        self.cpu_times.append(time.thread_time() - cpu)

    def skill_state(self, msg: BobState):
        from ..skills.manager import FEET, SkillState
        contact = msg.body_ground_contact
        if self._feet is None or len(msg.body_names) != self._feet[0]:
            names = list(msg.body_names)
            self._feet = (len(names), [names.index(f) for f in FEET])
        o = observation(msg)
        feet = np.array([bool(contact[i]) for i in self._feet[1]]) if len(contact) == self._feet[0] else np.zeros(2, bool)
        return SkillState(episode=msg.episode, step=msg.step, time=o.time, root_pos=o.root_pos,
                          root_quat=o.root_quat, root_lin_vel=o.root_lin_vel, root_ang_vel=o.root_ang_vel,
                          joint_pos=o.joint_pos, joint_vel=o.joint_vel, body_pos=o.body_pos, foot_contact=feet,
                          goal_id=msg.goal_id)

    def statistics(self) -> dict:
        return {"controller": self.controller.name, "commands": len(self.latencies),
                "latency_ms": summary(np.array(self.latencies) * 1e3),
                "cpu_ms": summary(np.array(self.cpu_times) * 1e3),
                # What p99 is made of: the slowest steps, with their own CPU time (a
                # step far above its CPU time waited for a core).
                "slowest": [{"step": self.latency_steps[i], "ms": round(self.latencies[i] * 1e3, 2),
                             "cpu_ms": round(self.cpu_times[i] * 1e3, 2)}
                            for i in np.argsort(self.latencies)[::-1][:12]],
                "parse_ms": summary(np.array(self.parse_times) * 1e3),
                "act_ms": summary(np.array(self.act_times) * 1e3)}


def _xyz(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


def observation(msg: BobState) -> Observation:
    """A controller's view of a BobState message."""
    q = msg.root_pose.orientation
    return Observation(time=msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, step=msg.step,
                       root_pos=_xyz(msg.root_pose.position), root_quat=np.array([q.w, q.x, q.y, q.z]),
                       joint_pos=np.asarray(msg.joint_positions), joint_vel=np.asarray(msg.joint_velocities),
                       root_lin_vel=_xyz(msg.root_twist.linear), root_ang_vel=_xyz(msg.root_twist.angular),
                       body_pos=body_rows(msg.body_positions, 3))


def _freeze(node) -> None:
    # Everything loaded so far lives to the end: out of the collector's way, so a full
    # collection (torch brings a few hundred thousand objects) does not stall a step.
    gc.collect()
    gc.freeze()


def _report(node: PolicyNode) -> None:
    if not node.latencies:
        return
    stats = node.statistics()
    lat = stats["latency_ms"]
    # print, not the logger: after Ctrl-C the ROS context (and /rosout) is gone.
    print(f"[bob_policy] {stats['commands']} commands, latency p50 {lat['p50']:.2f} ms "
          f"p99 {lat['p99']:.2f} ms", file=sys.stderr)
    out = node.get_parameter("stats_file").value
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(stats, indent=2) + "\n")


def main(args=None) -> int:
    return run_node(PolicyNode, "bob_policy", args, on_exit=_report, after_start=_freeze,
                    until=lambda n: n.stop.requested)


if __name__ == "__main__":
    sys.exit(main())
