"""The policy node and the simulator node in one process, ROS-free: what the two do
over topics each control step (skill manager -> PD targets -> simulator -> events
back), for tests and for `./bob eval-switches`. The nodes themselves are
bob_policy.nodes.policy_node and bob_sim.nodes.sim_node; this loop follows the same contract
(the simulator's root_mode `skill`: carried while a stand-in runs, free otherwise)."""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.simulator import BobSimulator
from bob_sim.core.tasks import Event, EventType, GoalType, place_strike

from .manager import SkillManager, SkillState
from .policy_sets import PolicySet
from .skill_controllers import load_skills

FEET = ("right_foot", "left_foot")


class SkillLoop:
    def __init__(self, pset: PolicySet, control_dt: float = 1.0 / 30.0, log: Callable[[str], None] = lambda _: None,
                 prior: str = ""):
        self.dt = control_dt
        self.controllers, self.resolved, self.problems = load_skills(pset, control_dt, log=log, prior=prior)
        self.clips: dict = {}
        first = self.resolved[pset.initial]
        self.sim = BobSimulator(root_mode="reference" if first.kind == "clip_tracking" else "free",
                                reference=self.clip(first.clip))
        self.sim.reset("clip")
        self.manager = SkillManager(pset, self.controllers, self.resolved, control_dt, self.sim.layout.body_names,
                                    world_strike=self.sim.config.strike)
        self.feet = [self.sim.layout.body_names.index(f) for f in FEET]
        self.events: list = []          # (time, bob_sim.core.tasks.Event)
        self.references: list = []      # ReferenceChange, in order
        self.log: list[str] = []
        self.handovers: list[float] = []
        self.last_state: Optional[SkillState] = None

    def clip(self, name: str):
        return self.clips.setdefault(name, load_clip(resolve_clip(name)))

    def state(self) -> SkillState:
        s = self.sim.state()
        return SkillState(s.episode, s.step, s.time, s.root_pos, s.root_quat, s.root_lin_vel, s.root_ang_vel,
                          s.joint_pos, s.joint_vel, s.body_pos, s.body_contact[self.feet], s.goal_id)

    def goal(self, limb: str, position, goal_id: str = "g1", min_speed: float = 0.0, timeout: float = 0.0,
             frame: str = "world"):
        """A strike goal, as /task_goal brings it to both nodes; the reason if refused.
        The simulator places it (a `bob` one from Bob's pelvis now) and says where (GOAL_SET)."""
        why = self.manager.set_goal(GoalType.STRIKE, position, 0.2, limb, min_speed, timeout, goal_id, frame=frame)
        if self.manager.goal is not None and self.manager.goal.id == goal_id:
            s = self.sim.state()
            placed = place_strike(self.manager.goal, s.root_pos, s.root_quat)
            self.sim.set_goal(placed)
            self.events.append((self.sim.time, Event(EventType.GOAL_SET, "strike", goal_id, tuple(placed.position))))
            self.manager.place(goal_id, placed.position)
        return why

    def run(self, seconds: float, until: Optional[Callable[[], bool]] = None) -> bool:
        """Step for `seconds`, or until `until()` is true (then returns True)."""
        for _ in range(int(round(seconds / self.dt))):
            self.last_state = self.state()
            r = self._take(self.manager.step(self.last_state))
            if r.handover or r.respawn:
                # As the policy node does: the command is for the state Bob was handed over in,
                # and what the manager does on it (a switch still wanted) counts as on any other.
                self.handovers.append(self.sim.time)
                r = self._take(self.manager.step(self.state()), first=False)
            for e in self.sim.step(r.targets):
                self.events.append((self.sim.time, e))
                self.manager.on_event(e.type, e.goal_id, "bob_sim")
            if until is not None and until():
                return True
        return False

    def _take(self, r, first: bool = True):
        """A manager step's events, log and reference, as the simulator node takes them."""
        self.events += [(self.sim.time, e) for e in r.events]
        self.log += r.log
        if r.reference is not None:
            self.references.append(r.reference)
            if not r.reference.clip:        # a skill that follows no clip (the prior): root free, no ghost
                self.sim.set_root_mode("free")
                self.sim.set_reference(None)
                return r
            held = self.sim.root_mode == "reference"
            self.sim.set_reference(self.clip(r.reference.clip), r.reference.placement)
            self.sim.set_root_mode("reference" if r.reference.hold_root else "free")
            if r.respawn and first:
                self.events.append((self.sim.time, self.sim.respawn(r.reference.skill)))
            elif held and not r.reference.hold_root and first:
                self.sim.place_on_reference()
        return r

    def skills(self) -> list[str]:
        return [e.detail for _, e in self.events if e.type == EventType.SKILL_CHANGED]
