"""Walking over to a strike goal out of reach, with the set's walking skills. ROS-free.

A strike policy strikes targets where its clip's limb passes (the punch: about 0.55 m
ahead of where Bob's pelvis will be, a little to the left). A target anywhere else,
metres away or behind Bob, needs him to walk over first. A policy set with an
`approach:` section (bob_policy.skills.policy_sets.ApproachConfig) does that with the
specialists it already has, by steering: the walk, and the walk turning left and
right (about 47 degrees a second).

Each state, while a strike goal is open and its skill not running yet:
- where would the strike land if the strike skill took over now? Its reference
  matched to Bob's pose and placed on him, as a switch will do (the manager's
  matcher and `Placement.aligning`), the limb at the clip's strike frame
  (bob_sim.core.strike_points.next_strike), moved on by Bob's velocity times
  `lead` (he walks on while the switch waits for a planted foot);
- come up to the target (no more than 5 cm short of it, at most `reach` past it or to
  its side), while the walk or a turn runs: the strike skill takes over (from a turn as
  from the walk: `switch.via_initial` does not send Bob through the walk first) (the switch waits for its safe moment; the target is not re-judged
  meanwhile); a strike that missed hands back to the walk, and the steering starts
  again from there;
- else the way to go is from that strike point to the target (toward where his pelvis
  must be for the strike to land on it): more than `band_deg` off Bob's heading, turn
  toward it; within it, walk. Within `near` m of the target he walks on instead (a
  turn cannot make it there), turning away only from a target he would walk into, and
  comes back to one he passes from farther away.
The manager makes each switch as any other (a planted foot, pose-matched, `min_run`),
so a turn is held at least that long. A selection while Bob walks over is the user's:
the steering stops until the next goal (the goal stays open; the simulator ends it).

Measured over many targets at 1-15 m in full physics: `./bob eval-approach`
(bob_policy.evaluation.approach_eval; docs/apps.md, "Walking over to strike").
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from bob_sim.core.placement import Placement
from bob_sim.core.strike_points import next_strike
from bob_sim.envs.rotations import heading

from .policy_sets import ApproachConfig


class Approach:
    """The steering above for one skill manager's strike skills."""

    def __init__(self, cfg: ApproachConfig, controllers: dict, matchers: dict, strike_bodies: dict, dt: float):
        self.cfg = cfg
        self.controllers, self.matchers, self.bodies, self.dt = controllers, matchers, strike_bodies, dt
        self.skills = (cfg.walk, cfg.left, cfg.right)
        self.in_reach = False
        self.steering = False
        self.struck = False          # the strike skill ran for this goal (and the goal is still open)

    def start(self) -> None:
        """A new strike goal, or one a strike missed: steer for it."""
        self.in_reach, self.steering, self.struck = False, True, False

    def stop(self) -> None:
        self.in_reach, self.steering, self.struck = False, False, False

    def predicted_strike(self, skill: str, s) -> np.ndarray:
        """World (x, y) where `skill`'s strike would land if it took over from state `s` now."""
        track = self.controllers[skill].track
        frame, _ = self.matchers[skill].nearest(s)
        placement = Placement.aligning(track.root_pos[frame], track.root_quat[frame], s.root_pos, s.root_quat,
                                       frame * self.dt, s.time)
        found = next_strike(track, placement, self.bodies[skill], s.time)
        point = np.asarray(found[1][:2] if found is not None else s.root_pos[:2], dtype=float)
        return point + np.asarray(s.root_lin_vel, dtype=float)[:2] * self.cfg.lead

    def skill(self, s, current: str, strike_skill: str, target) -> Optional[str]:
        """The skill to want now for a strike goal at `target` (world) by `strike_skill`;
        None once steering has stopped."""
        if not self.steering:
            return None
        if self.in_reach:
            return strike_skill
        error = np.asarray(target, dtype=float)[:2] - self.predicted_strike(strike_skill, s)
        h = float(heading(np.asarray(s.root_quat, dtype=float)[None])[0])
        ahead = math.cos(h) * error[0] + math.sin(h) * error[1]        # in Bob's heading frame
        left = -math.sin(h) * error[0] + math.cos(h) * error[1]
        # Struck once the strike point has come up to the target (not on first entering
        # the reach: that strike falls short by as much).
        if current in self.skills and abs(left) <= self.cfg.reach and -self.cfg.reach <= ahead <= 0.05:
            self.in_reach = True
            return strike_skill
        way = math.atan2(left, ahead)
        rel = np.asarray(target, dtype=float)[:2] - np.asarray(s.root_pos, dtype=float)[:2]
        if float(np.linalg.norm(rel)) >= self.cfg.near:
            if abs(way) <= math.radians(self.cfg.band_deg):
                return self.cfg.walk
            return self.cfg.left if way > 0 else self.cfg.right
        # Close by (`near` m of his pelvis) Bob walks on: the way's angle swings with every
        # step there, a turn (1.5 m across) cannot make it, and only the walk hands over to
        # a strike. He turns away only from a target he would walk into (its centre in a
        # corridor `body_clearance` m to each side of his path, `body_ahead` m ahead);
        # one he passes is come back to from farther away.
        fwd = math.cos(h) * rel[0] + math.sin(h) * rel[1]
        side = -math.sin(h) * rel[0] + math.cos(h) * rel[1]
        if 0.0 < fwd < self.cfg.body_ahead and abs(side) < self.cfg.body_clearance:
            return self.cfg.right if side > 0 else self.cfg.left
        if abs(way) > math.radians(self.cfg.near_band_deg) and not (ahead > 0 and abs(left) <= self.cfg.reach):
            return self.cfg.left if way > 0 else self.cfg.right
        return self.cfg.walk
