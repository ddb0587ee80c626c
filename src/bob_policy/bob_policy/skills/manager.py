"""Skills at run time: the skill manager. ROS-free.

The *skill manager* turns selections (/skill_select), strike goals
(/task_goal) and the simulator's events into the skill that runs, and each
state into PD targets from that skill's controller.

How a switch happens, and why. The manager switches at a safe moment and
phase-matched, rather than blending PD targets:
  - a skill may say it is not to be left before a frame of its reference
    (`leave_frames`: a one-shot punch finishes and recovers before Bob walks on; a
    spinkick is left near its cycle boundary, not landing from the spin), and only
    while Bob moves as its reference does (`leave_speed_error`: a kick that has
    stumbled hands the walk a state it falls from; it kicks one more cycle instead);
  - it waits until a foot is planted: planted in the running skill's reference
    now (the clip's own contact labels) and down for Bob too (touching the floor,
    or within `foot_tolerance` of the reference foot's height), or at most
    `max_wait` s. Not "both feet down": DeepMimic's walk has no double-support
    frame at all (its labels run R...R.L...L), so a walk would never offer one;
    a planted foot rules out what matters, switching mid-air or mid-kick;
  - it starts the new skill on the frame of its reference nearest to Bob's
    current pose (body positions in the pelvis heading frame, plus the root
    velocity), and places that reference on Bob: same heading, same spot
    (`Placement.aligning`; the original work's multi-skill switch also syncs the
    reference's root and heading to the character). A skill on the same clip
    as the running one (say walk and a walking kick) keeps the reference as it is.
After a fall (the simulator's FALL event), a set with `recover_after_fall` puts Bob
back on his feet once he has lain that long: the initial skill restarts where he lies,
and the simulator places him on its reference (a RESPAWN event). Bob has no policy
for getting up; without this he would lie there for the rest of the run.
A set with a prior (`prior:`, bob_policy.skills.strike_prior) hands it the strike goals
for its limb in its frames (`world`, `bob`), within its distance: a skill with no
reference, which /skill_select does not name; it is switched to at the running skill's
safe moment with no frame to match, and left, once its goal has ended, for the initial
skill as any skill is. A selection while it runs is the user's: the prior is left and
its goal is left to the simulator to end; the specialists are not shown it.
A learned imitation policy was trained from reference state initialisation:
started on a reference frame, in that frame's pose. Matched this way, the new
policy's first observation is close to a state it has been trained on. A blend
of two policies' PD targets is a pose neither policy was trained to act from,
and both policies' observations keep pointing at their own, diverging
references while it lasts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional, Protocol, Sequence

import numpy as np

from bob_sim.core.placement import Placement
from bob_sim.core.strike_points import drift, strike_frame
from bob_sim.core.tasks import Event, EventType, Goal, GoalType
from bob_sim.envs.matching import FrameMatcher, local_bodies
from bob_sim.envs.reference import ReferenceTrack
from bob_sim.envs.rotations import heading, rotate_yaw

from .policy_sets import PolicySet, SkillSpec

FEET = ("right_foot", "left_foot")      # the order of SkillState.foot_contact and of planted-foot labels


class SelectionError(ValueError):
    """A skill selection that is refused: the message says why."""


# -- selections ----------------------------------------------------------------------
def parse_selection(name: str, index: int, one_hot: Sequence[float], skills: Sequence[str]) -> str:
    """The skill a SkillSelect names: exactly one of name, index (>= 0) or one-hot."""
    given = [what for what, used in (("name", bool(name)), ("index", index != -1), ("one_hot", len(one_hot) > 0))
             if used]
    if len(given) != 1:
        raise SelectionError(f"give exactly one of name, index or one_hot (got {given or 'none'})")
    if name:
        if name not in skills:
            raise SelectionError(f"unknown skill {name!r}; skills: {list(skills)}")
        return name
    if index != -1:
        if not 0 <= index < len(skills):
            raise SelectionError(f"skill index {index} out of range 0-{len(skills) - 1}")
        return skills[index]
    v = np.asarray(one_hot, dtype=float)
    if v.size != len(skills):
        raise SelectionError(f"one_hot has {v.size} entries; the policy set has {len(skills)} skills")
    if not np.all(np.isfinite(v)):
        raise SelectionError(f"one_hot {v.round(3).tolist()} is not one-hot: it has NaN or infinite entries")
    if np.count_nonzero(v == 1.0) != 1 or np.count_nonzero(v) != 1:
        raise SelectionError(f"one_hot {v.round(3).tolist()} is not one-hot (one 1.0, the rest 0.0)")
    return skills[int(np.argmax(v))]


# -- what the manager sees and drives -------------------------------------------------
@dataclass(frozen=True)
class SkillState:
    """Bob's state as the manager needs it (world frame, canonical order)."""
    episode: int
    step: int
    time: float
    root_pos: np.ndarray
    root_quat: np.ndarray
    root_lin_vel: np.ndarray
    root_ang_vel: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    body_pos: np.ndarray          # (B, 3)
    foot_contact: np.ndarray      # (2,) bool: FEET touching the floor
    # The goal the simulator watches in this step ("" none; None: not known, and a goal
    # is in view from its stamp on).
    goal_id: Optional[str] = None


@dataclass(frozen=True)
class StrikeInput:
    """The strike part of a strike policy's observation: target (world) and hit flag."""
    target: np.ndarray
    hit: bool


class SkillController(Protocol):
    name: str                     # "policy:<name>" or "clip_tracking:<clip>"
    track: Optional[ReferenceTrack]   # its reference at the control rate (None: a prior, which follows none)
    takes_strike: bool            # its observation has the strike part
    planted: np.ndarray           # (frames, 2) bool: FEET planted in the reference, per track frame

    def index(self, frame: int) -> int: ...

    def act(self, s: SkillState, frame: int, placement: Placement, strike: Optional[StrikeInput]) -> np.ndarray: ...

    # Strike controllers only (takes_strike): the target shown while no goal is open.
    def idle_target(self, held: Optional[tuple], frame: int, root_pos: np.ndarray,
                    root_quat: np.ndarray) -> tuple[np.ndarray, int]: ...


@dataclass(frozen=True)
class ReferenceChange:
    """A skill (re)started: what bob_interfaces/ReferenceMotion carries."""
    episode: int
    step: int
    time: float
    skill: str
    controller: str
    stand_in: bool
    clip: str
    placement: Placement
    hold_root: bool = False       # clip tracking: no balance of its own
    respawn: bool = False         # recovery after a fall: the simulator puts Bob on it now


@dataclass
class StepResult:
    targets: np.ndarray
    reference: Optional[ReferenceChange] = None
    # A trained skill takes over from a carried one: a simulator in root_mode `skill` puts
    # Bob on the new reference and sends the state again; the command is for that state.
    handover: bool = False
    events: list = field(default_factory=list)      # bob_sim.core.tasks.Event
    log: list = field(default_factory=list)         # lines for the node's logger

    @property
    def respawn(self) -> bool:
        """Recovery after a fall: the simulator puts Bob on the new reference wherever it
        runs and sends the state again; the command is for that state, as at a handover."""
        return self.reference is not None and self.reference.respawn


class PoseMatcher(FrameMatcher):
    """The reference frame nearest to a SkillState's pose (bob_sim.envs.matching)."""

    def nearest(self, s: "SkillState") -> tuple[int, float]:
        frame, dist = super().nearest(s.body_pos, s.root_pos, s.root_quat, s.root_lin_vel)
        return int(frame), float(dist)


def match_window(spec: SkillSpec, track: ReferenceTrack, strike_body: Optional[int]) -> range:
    """Frames a switch may start a skill on. A loop: any. A one-shot clip: before its
    strike (a strike skill) or in its first half, so the motion is still to come."""
    if spec.frames is not None:
        return range(spec.frames[0], min(spec.frames[1], track.num_frames - 1))
    if track.loop:
        return range(track.num_frames)
    if strike_body is not None:
        return range(max(strike_frame(track, strike_body), 1))
    return range(max(track.num_frames // 2, 1))


# Resync: a new episode that starts Bob on the initial skill's reference (the simulator's
# reset onto its clip) keeps that reference as it is, within these tolerances.
ON_REFERENCE_ROOT_M = 0.05
ON_REFERENCE_POSE_M = 0.05


class SkillManager:
    """The running skill, switches, strike goals and PD targets (see the module's doc)."""

    def __init__(self, policy_set: PolicySet, controllers: dict, resolved: dict, control_dt: float,
                 body_names: Sequence[str], initial: Optional[str] = None, world_strike=None):
        self.set = policy_set
        self.name = f"skills:{policy_set.name} (" + ", ".join(f"{k}={r.controller}" for k, r in resolved.items()) + ")"
        self.controllers = controllers            # skill -> SkillController (available skills only)
        self.resolved = resolved                  # skill -> Resolved
        self.dt = control_dt
        self.world_strike = world_strike          # bob_sim.core.world.StrikeConfig: checks goals as the simulator does
        self.skills = policy_set.names
        self.pending: list[Event] = []            # events to publish with the next state
        # The prior policy (bob_policy.skills.strike_prior) where the set has one and it loaded.
        prior = policy_set.prior
        self.prior = prior.name if prior is not None and prior.name in controllers else None
        if initial and (initial not in controllers or initial not in self.skills):
            self.reject(f"initial skill {initial!r} is not available; skills: "
                        f"{sorted(k for k in controllers if k in self.skills)}")
            initial = None
        initial = initial or policy_set.initial
        if initial not in controllers:
            initial = next(n for n in self.skills if n in controllers)
            self.reject(f"the policy set's initial skill {policy_set.initial!r} is not available; "
                         f"starting with {initial!r}")
        self.initial = initial
        self.matchers = {}
        for name, c in controllers.items():
            if c.track is None:
                continue            # the prior: switched to with nothing to match
            spec = policy_set.skill(name)
            body = list(body_names).index(spec.strike) if spec.strike in body_names else None
            self.matchers[name] = PoseMatcher(c.track, match_window(spec, c.track, body),
                                              policy_set.switch.velocity_weight)
        self.feet = [list(body_names).index(f) for f in FEET]
        self.approach = self._approach(policy_set, body_names)
        self.current: Optional[str] = None
        self.wanted = initial
        self.wanted_since = 0.0                   # when the wait for a planted foot began
        self.wanted_at = 0.0                      # when the switch to `wanted` was asked for
        self.started_at = 0.0                     # when the running skill started
        self.placement = Placement()
        self.reference: Optional[ReferenceChange] = None      # the last one announced
        self.episode, self.last_step, self.last_time = None, -1, -math.inf
        self.goal: Optional[Goal] = None
        self.goal_from = 0.0
        self.goal_skill: Optional[str] = None
        self.hit = False
        # A strike policy's target while no goal is open (PolicySkill.idle_target): (target, strike frame).
        self.idle: Optional[tuple] = None
        self.fallen_at: Optional[float] = None    # when the simulator last reported a fall
        self.placed: dict[str, np.ndarray] = {}   # goal id -> where the simulator placed it (GOAL_SET), world
        self.last_root: Optional[np.ndarray] = None   # Bob's pelvis in the last state
        self.prior_view: Optional[list] = None    # what the prior was shown last: [goal id, target, hit]

    def _approach(self, policy_set: PolicySet, body_names: Sequence[str]):
        """The set's walking over to strike goals (bob_policy.skills.approach), or None:
        none configured, or one of its walking skills not available (said once)."""
        cfg = policy_set.approach
        if cfg is None:
            return None
        missing = [k for k in (cfg.walk, cfg.left, cfg.right) if k not in self.controllers]
        if missing:
            self.reject(f"policy set {policy_set.name!r}: approach needs skills {missing}, which are not available; "
                        "strike goals go to their skill at once")
            return None
        from .approach import Approach
        bodies = {s.name: list(body_names).index(s.strike) for s in policy_set.skills
                  if s.strike in body_names and s.name in self.controllers}
        return Approach(cfg, self.controllers, self.matchers, bodies, self.dt)

    # -- inputs ------------------------------------------------------------------------
    def reject(self, why: str, goal_id: str = "") -> str:
        self.pending.append(Event(EventType.REJECTED, why, goal_id))
        return why

    def _want(self, skill: str, now: Optional[float] = None) -> None:
        if skill != self.wanted:
            self.wanted = skill
            self.wanted_since = self.wanted_at = self.last_time if now is None else now

    def select(self, name: str = "", index: int = -1, one_hot: Sequence[float] = ()) -> Optional[str]:
        """A /skill_select message; returns the reason when it is refused."""
        try:
            skill = parse_selection(name, index, one_hot, self.skills)
        except SelectionError as exc:
            return self.reject(f"skill selection: {exc}; keeping {self.wanted!r}")
        if skill not in self.controllers:
            return self.reject(f"skill selection: skill {skill!r} is not available "
                                f"({'; '.join(self._why_missing(skill))}); keeping {self.wanted!r}")
        if self.approach is not None:
            self.approach.stop()        # the user's choice: no more walking over to an open goal
        self._want(skill)
        return None

    def _why_missing(self, skill: str) -> list[str]:
        r = self.resolved.get(skill)
        return list(r.notes) if r is not None else ["nothing in its `use` list loaded"]

    def set_goal(self, msg_type: int, position, radius: float, limb: str, min_speed: float, timeout: float,
                 goal_id: str, active_from: float = 0.0, frame: str = "world") -> Optional[str]:
        """A /task_goal message; returns the reason when the manager does not pursue it.
        A goal stamped ahead (`active_from`, simulation time) selects its skill at once,
        so the switch is done by then; its target is in the observation from then on,
        as the simulator watches it from then on. A strike goal's `frame` (world, bob,
        reference: bob_sim.core.tasks.STRIKE_FRAMES) decides whether the prior takes it;
        a `bob` one is shown where the simulator placed it (`place`)."""
        from bob_sim.core.tasks import GoalError
        try:
            goal = Goal.checked(msg_type, position, radius, limb, min_speed, timeout, goal_id, self.world_strike,
                                frame=frame)
        except GoalError as exc:
            # The simulator refuses it too (same rule) and says so with a REJECTED event.
            return f"goal {goal_id!r}: {exc}"
        if goal.type == GoalType.NONE:
            self._end_goal()
            return None
        if goal.type != GoalType.STRIKE:
            return self.reject(f"goal {goal_id!r}: no skill of policy set {self.set.name!r} pursues "
                                f"{GoalType(goal.type).name.lower()} goals; keeping {self.wanted!r}", goal_id)
        if self.takes_prior(goal.type, goal.limb, goal.frame):
            far = self._beyond_prior(goal)
            if far:
                return self.reject(f"goal {goal_id!r}: {far}; keeping {self.wanted!r}", goal_id)
            self.goal, self.goal_skill, self.hit, self.goal_from = goal, self.prior, False, active_from
            self._want(self.prior)
            return None
        skill = next((s.name for s in self.set.skills if s.strike == goal.limb and s.name in self.controllers), None)
        if skill is None:
            limbs = sorted({s.strike for s in self.set.skills if s.strike and s.name in self.controllers})
            return self.reject(f"goal {goal_id!r}: no available skill of policy set {self.set.name!r} strikes "
                                f"with {goal.limb!r} (strike limbs: {limbs}); keeping {self.wanted!r}", goal_id)
        self.goal, self.goal_skill, self.hit, self.goal_from = goal, skill, False, active_from
        if self.approach is not None:
            self.approach.start()       # steered there first where it is out of reach (step)
        else:
            self._want(skill)
        return None

    def takes_prior(self, msg_type: int, limb: str, frame: str) -> bool:
        """Whether a goal of this type, limb and frame goes to the prior (a set with one)."""
        return (self.prior is not None and msg_type == GoalType.STRIKE and limb == self.controllers[self.prior].limb
                and (frame or "world") in self.set.prior.frames)

    def placed_by_simulator(self, msg_type: int, limb: str, frame: str) -> bool:
        """Whether a goal's target is taken from where the simulator placed it (`place`)
        rather than from its message: a `bob` strike goal (placed when it takes effect),
        and every goal the prior takes."""
        return msg_type == GoalType.STRIKE and (frame == "bob" or self.takes_prior(msg_type, limb, frame))

    def place(self, goal_id: str, position) -> None:
        """The simulator set a strike goal (its GOAL_SET event) at `position` (world)."""
        self.placed[goal_id] = np.asarray(position, dtype=float)[:3].copy()

    def _beyond_prior(self, goal: Goal) -> str:
        """Why a goal is too far from Bob for the prior ("" where it is not): farther than
        the set's `max_distance`, by default the farthest its training's targets lay."""
        c = self.controllers[self.prior]
        limit = self.set.prior.max_distance or c.prior.distance
        if goal.frame == "bob":
            d = float(np.hypot(goal.position[0], goal.position[1]))
        elif self.last_root is not None:
            d = float(np.hypot(*(np.asarray(goal.position[:2], float) - self.last_root[:2])))
        else:
            return ""
        if d <= limit + 1e-9:
            return ""
        return (f"{d:.1f} m from Bob, farther than the {limit:g} m the prior {self.prior!r} takes goals within "
                f"(its training's targets lay within {c.prior.distance:g} m)")

    def _target(self) -> Optional[np.ndarray]:
        """The open goal's target in the world: where the simulator placed it, or for a
        `world` or `reference` goal a specialist pursues, where its message put it (the
        same place); None while a goal shown as placed is not placed yet."""
        g = self.goal
        if g.id in self.placed:
            return self.placed[g.id]
        return None if g.frame == "bob" or self.goal_skill == self.prior else np.asarray(g.position, float)

    def _end_goal(self) -> None:
        was = self.goal_skill
        target = self._target() if self.goal is not None else None
        if target is not None and math.isfinite(self.last_time):
            # Shown as hit from now until training would replace it, then the idle targets.
            self.idle = (target, self.frame(self.last_time))
        if self.goal is not None:
            self.placed.pop(self.goal.id, None)
        self.goal, self.goal_skill = None, None
        walking_over = self.approach is not None and self.approach.steering and self.wanted in self.approach.skills
        if self.approach is not None:
            self.approach.stop()
        if self.set.return_after_strike and was is not None and (self.wanted == was or walking_over):
            self._want(self.initial)

    def on_event(self, event_type: int, goal_id: str, source: str = "") -> None:
        """A /bob/events message from the simulator: falls, hits and ends of the strike goal."""
        if event_type == EventType.FALL and source != "bob_policy" and self.fallen_at is None:
            self.fallen_at = self.last_time
        if event_type == EventType.HIT and self.prior_view is not None and self.prior_view[0] == goal_id:
            self.prior_view[2] = True           # the prior's target: hit, until the next one
        if self.goal is None or goal_id != self.goal.id:
            return
        if event_type == EventType.HIT:
            self.hit = True
            self._end_goal()
        elif event_type in (EventType.TIMEOUT, EventType.FAILED) or (
                event_type == EventType.REJECTED and source != "bob_policy"):
            self._end_goal()

    # -- per state -----------------------------------------------------------------------
    def frame(self, t: float) -> int:
        return int(round(self.placement.clip_time_at(t) / self.dt))

    def step(self, s: SkillState) -> StepResult:
        result = StepResult(targets=None)
        new_episode = (s.episode != self.episode or s.step < self.last_step or s.time < self.last_time - 1e-9)
        if new_episode:
            self.fallen_at = None
            self._start_episode(s, result)
        elif self._recovery_due(s):
            self._recover(s, result)
        else:
            self._maybe_return(s)
            self._steer(s)
            if self.wanted != self.current and self._safe(s):
                self._switch(self._next_skill(), s, result)
            elif self._drifted(s):
                self._resync(s, result)
        self.episode, self.last_step, self.last_time = s.episode, s.step, s.time
        self.last_root = np.asarray(s.root_pos, dtype=float)
        c = self.controllers[self.current]
        strike = self._strike_input(s) if c.takes_strike else None
        result.targets = c.act(s, self.frame(s.time), self.placement, strike)
        result.events[:0] = self.pending
        self.pending = []
        return result

    def _steer(self, s: SkillState) -> None:
        """An open strike goal out of reach: the walking skill that takes Bob there, then
        its strike skill (bob_policy.skills.approach); nothing once the strike skill runs."""
        if self.approach is None or self.goal is None or self.goal_skill is None:
            return
        if self.current == self.goal_skill:
            self.approach.struck = self.approach.steering
            return
        if self.approach.struck:
            self.approach.start()       # it struck and missed, the goal still open: walk over again
        target = self._target()
        if target is None:
            return
        skill = self.approach.skill(s, self.current, self.goal_skill, target)
        if skill is not None:
            self._want(skill, s.time)

    def _maybe_return(self, s: SkillState) -> None:
        """A one-shot clip that has played out goes back to the initial skill: at its
        last frame, or from the first of its `leave_frames` where the skill says its
        motion is done (the punch's clip steps away at 1.8 m/s after its guard is back)."""
        track = self.controllers[self.current].track
        if track is None:
            return              # the prior: left for the initial skill once its goal ends (_end_goal)
        leave = self.set.skill(self.current).leave_frames
        done = track.num_frames - 1 if leave is None else min(leave[0], track.num_frames - 1)
        if not track.loop and self.frame(s.time) >= done and self.wanted == self.current \
                and self.current != self.initial:
            self._want(self.initial, s.time)

    def _planted(self, s: SkillState) -> bool:
        """A foot planted in the running reference now, and down for Bob too (a skill with
        no reference, the prior: a foot of Bob's on the floor)."""
        c = self.controllers[self.current]
        if c.track is None:
            return bool(np.any(s.foot_contact))
        i = c.index(self.frame(s.time))
        planted = c.planted[i]
        if not planted.any():
            return False
        ref_z = c.track.body_pos[i, self.feet, 2]
        bob_z = s.body_pos[self.feet, 2]
        down = np.asarray(s.foot_contact, bool) | (np.abs(bob_z - ref_z) <= self.set.switch.foot_tolerance)
        return bool(np.any(planted & down))

    def _next_skill(self) -> str:
        """The skill to switch to now: the wanted one, or on the way to it the initial
        one (`switch.via_initial`: a kick handed straight to the punch, which learned to
        take over from the walk only, gives it a state it has never seen)."""
        walking = self.approach is not None and self.current in self.approach.skills
        # The approach's turns are the walk turning: a strike takes over from them as from it.
        if self.set.switch.via_initial and self.initial not in (self.current, self.wanted) and not walking:
            return self.initial
        return self.wanted

    def _safe(self, s: SkillState) -> bool:
        sw = self.set.switch
        if self.fallen_at is not None and self.set.recover_after_fall > 0:
            return False            # Bob lies fallen: the wanted skill follows his recovery
        if s.time - self.started_at < sw.min_run - 1e-9:
            # The skill has only just taken over (from a handover it is still recovering from).
            self.wanted_since = s.time
            return False
        leave = self.set.skill(self.current).leave_frames
        if leave is not None:
            c = self.controllers[self.current]
            i = int(c.index(self.frame(s.time)))
            # A loop comes back to its window every cycle; a one-shot clip past it never
            # will, so there any later frame does.
            if not (leave[0] <= i < leave[1] or (not c.track.loop and i >= leave[0])):
                # Not a moment to leave it (a punch mid-lunge, a kick landing from its spin):
                # hold it, and let the wait for a planted foot (and max_wait) start there.
                self.wanted_since = s.time
                return False
        if not self._on_reference(s):
            self.wanted_since = s.time
            return False
        return (not sw.planted_foot) or s.time - self.wanted_since >= sw.max_wait - 1e-9 or self._planted(s)

    def _on_reference(self, s: SkillState) -> bool:
        """Bob's root moves as the running reference's does, within the skill's
        `leave_speed_error` (velocities in each one's heading frame, so where the
        reference is placed does not matter), or the switch has waited `max_hold` s."""
        tol = self.set.skill(self.current).leave_speed_error
        if tol is None or s.time - self.wanted_at >= self.set.switch.max_hold - 1e-9:
            return True
        c = self.controllers[self.current]
        i = c.index(self.frame(s.time))
        ref = rotate_yaw(-heading(c.track.root_quat[i]), c.track.root_lin_vel[i])
        bob = rotate_yaw(-heading(np.asarray(s.root_quat, float)), np.asarray(s.root_lin_vel, float))
        return bool(np.linalg.norm(bob - ref) <= tol)

    def _recovery_due(self, s: SkillState) -> bool:
        wait = self.set.recover_after_fall
        return wait > 0 and self.fallen_at is not None and s.time - self.fallen_at >= wait - 1e-9

    def _recover(self, s: SkillState, result: StepResult) -> None:
        """Bob has lain fallen for `recover_after_fall` s: the initial skill (the one Bob
        goes back to) starts again on the first frame a switch may start it on, placed
        where Bob lies and facing his heading, and the simulator puts him on it. A wanted
        skill or an open goal stays wanted and is switched to from there as usual."""
        skill = self.initial
        t = self.controllers[skill].track
        frame = int(self.matchers[skill].frames[0])
        self.placement = Placement.aligning(t.root_pos[frame], t.root_quat[frame], s.root_pos, s.root_quat,
                                            frame * self.dt, s.time)
        result.log.append(f"recovery: Bob fell at t={self.fallen_at:.2f} s; back on his feet at t={s.time:.2f} s "
                          f"on skill {skill!r}, reference frame {frame}")
        self.fallen_at = None
        self.current = skill
        self.wanted_since = self.wanted_at = s.time
        self._announce(s, result, respawn=True)

    def _start_episode(self, s: SkillState, result: StepResult) -> None:
        result.log.append(f"episode {s.episode} from step {s.step} (t={s.time:.2f} s): starting on skill "
                          f"{self.initial!r}" + (f" (was {self.current!r} in episode {self.episode})"
                                                 if self.current is not None else ""))
        track = self.controllers[self.initial].track
        frame = int(round(s.time / self.dt))
        i, _ = track.index(np.array([frame]))
        ref_root = track.root_pos[i[0]] + track.offset(np.array([frame]))[0]
        pose = np.linalg.norm(local_bodies(track.body_pos[i[0]], track.root_pos[i[0]], track.root_quat[i[0]])
                              - local_bodies(s.body_pos, s.root_pos, s.root_quat), axis=1).mean()
        if np.linalg.norm(ref_root - s.root_pos) < ON_REFERENCE_ROOT_M and pose < ON_REFERENCE_POSE_M:
            # The simulator reset Bob onto this reference: keep it exactly where it is.
            self.current = self.initial
            self.placement = Placement(s.time, s.time)
            self._announce(s, result)
        else:
            # Matched on Bob's pose, whatever ran before: the last episode's placement is not
            # kept (as a switch between two skills on one clip keeps it), since the episode's
            # clock started again (a `default` reset at t=20.5 s kept the walk "at frame -615").
            self.current = None
            self._switch(self.initial, s, result)
        self.wanted_since = self.wanted_at = s.time      # a switch still wanted waits from the episode's start

    def _same_reference(self, a: Optional[str], b: str) -> bool:
        if a is None:
            return False
        ta, tb = self.controllers[a].track, self.controllers[b].track
        if ta is None or tb is None:
            return False
        return ta.joint_pos.shape == tb.joint_pos.shape and np.array_equal(ta.joint_pos, tb.joint_pos) \
            and np.array_equal(ta.root_pos, tb.root_pos)

    def _switch(self, skill: str, s: SkillState, result: StepResult) -> None:
        c = self.controllers[skill]
        t = c.track
        waited = s.time - self.wanted_since
        if t is None:
            # The prior follows no reference: nothing to match or place; it acts from Bob's state.
            self.placement = Placement(s.time, s.time)
            result.log.append(f"skill {self.current!r} -> {skill!r} at t={s.time:.2f} s (after {waited:.2f} s): "
                              "follows no reference")
            self.current = skill
            self._announce(s, result)
            return
        if self._same_reference(self.current, skill):
            # Two skills on one clip (an imitation policy and a strike policy trained on it):
            # the reference goes on where it is; there is nothing to match.
            result.log.append(f"skill {self.current!r} -> {skill!r} at t={s.time:.2f} s (after {waited:.2f} s): "
                              f"same reference clip, kept at frame {self.frame(s.time)}")
            self.current = skill
            self._announce(s, result)
            return
        frame, dist = self.matchers[skill].nearest(s)
        self.placement = Placement.aligning(t.root_pos[frame], t.root_quat[frame], s.root_pos, s.root_quat,
                                            frame * self.dt, s.time)
        result.log.append(f"skill {self.current!r} -> {skill!r} at t={s.time:.2f} s (after {waited:.2f} s): "
                          f"reference frame {frame} of {t.num_frames} ({dist * 100:.1f} cm from Bob's pose)")
        self.current = skill
        self._announce(s, result)

    def _drifted(self, s: SkillState) -> bool:
        """Bob's pelvis is more than the skill's `resync_drift` from its reference's
        (horizontally), a foot planted, his root his own (a carried one cannot drift)."""
        tol = self.set.skill(self.current).resync_drift
        if tol is None or self.reference is None or self.reference.hold_root:
            return False
        off = drift(self.controllers[self.current].track, self.placement, s.time, s.root_pos)
        return bool(np.linalg.norm(off) > tol) and self._planted(s)

    def _resync(self, s: SkillState, result: StepResult) -> None:
        """The running reference placed on Bob again (same heading, same spot), its phase
        kept: a /bob/reference message, but no SKILL_CHANGED, since the skill goes on."""
        c, f = self.controllers[self.current], self.frame(s.time)
        i = c.index(f)
        t = c.track
        self.placement = Placement.aligning(t.root_pos[i] + t.offset(np.array([f]))[0], t.root_quat[i],
                                            s.root_pos, s.root_quat, f * self.dt, s.time)
        result.log.append(f"skill {self.current!r}: reference placed on Bob again at t={s.time:.2f} s "
                          f"(frame {f}; he was more than {self.set.skill(self.current).resync_drift} m from it)")
        result.reference = replace(self.reference, episode=s.episode, step=s.step, time=s.time,
                                   placement=self.placement, respawn=False)
        self.reference = result.reference

    def _announce(self, s: SkillState, result: StepResult, respawn: bool = False) -> None:
        """SKILL_CHANGED and the new reference. A clip-tracking controller has no balance
        of its own: the simulator carries its root (hold_root; see sim_node's root_mode
        `skill` for how a trained skill takes over from one)."""
        r = self.resolved[self.current]
        self.started_at = s.time
        # A simulator in root_mode `skill` starts with the root carried.
        held = self.reference is None or self.reference.hold_root
        result.events.append(Event(EventType.SKILL_CHANGED, self.current))
        self.idle = None
        result.reference = ReferenceChange(s.episode, s.step, s.time, self.current, r.controller, r.stand_in,
                                           r.clip, self.placement, hold_root=r.kind == "clip_tracking",
                                           respawn=respawn)
        # (A skill with no clip gives the simulator nothing to put Bob on: his root is just freed.)
        result.handover = held and not result.reference.hold_root and bool(r.clip)
        self.reference = result.reference

    def _prior_input(self, s: SkillState) -> StrikeInput:
        """What the prior is shown: its goal's target where the simulator placed it, from
        the step the simulator watches it (so a goal the simulator refused never reaches
        it), the hit flag 0; once that goal has ended (hit, timed out, failed) and until
        Bob is back on the initial skill, the same target, flagged 1 if the simulator
        reported it hit, until the next goal is shown. Before any goal, a target at Bob's
        pelvis, flagged hit: nothing to strike, as in training after a hit."""
        g = self.goal
        if g is not None and self.goal_skill == self.prior and self._in_view(s) and g.id in self.placed:
            if self.prior_view is None or self.prior_view[0] != g.id:
                self.prior_view = [g.id, self.placed[g.id], False]
        elif self.prior_view is None:
            self.prior_view = ["", np.asarray(s.root_pos, dtype=float).copy(), True]
        _, target, hit = self.prior_view
        return StrikeInput(target, hit)

    def _in_view(self, s: SkillState) -> bool:
        """The goal is in the strike policy's view: from the step the simulator watches it
        (the state says), or where the state does not say, from its stamp."""
        if s.goal_id is not None and self.goal.id:
            return s.goal_id == self.goal.id
        return s.time >= self.goal_from - 1e-9

    def _strike_input(self, s: SkillState) -> StrikeInput:
        """The target and hit flag a strike policy sees: its goal's, or with no goal for
        its limb the target training would show it now (PolicySkill.idle_target), hit
        once its strike moment has passed, as after a hit in training. A goal handed to
        the prior is not a specialist's (one the user selected meanwhile)."""
        if self.current == self.prior:
            return self._prior_input(s)
        limb = self.set.skill(self.current).strike
        if self.goal is not None and self.goal.limb == limb and self.goal_skill != self.prior and self._in_view(s):
            target = self._target()
            if target is not None:
                return StrikeInput(target, self.hit)
        frame = self.frame(s.time)
        self.idle = self.controllers[self.current].idle_target(self.idle, frame, s.root_pos, s.root_quat)
        return StrikeInput(self.idle[0], frame >= self.idle[1])
