"""The navigate app's core: a prior policy (AMP or APP) that walks Bob to a goal. ROS-free.

A navigate policy follows no clip: it sees Bob's own state and its goal, exactly as
its training env builds them (bob_sim.envs: `ObservationBuilder(reference=False)`,
then `goal_observation` of the navigate task), and acts with absolute PD targets
(`env.action_mode: absolute`: action_scale x action, clipped to the joint ranges).

What is checked when a policy folder loads (`check_navigate_policy`: the priors'
checks, bob_policy.skills.priors.check_prior, for the task `navigate`), each refused
with the reason (a NavigateError):
- policy.json is readable and says it is a navigate policy: its training env has
  `dataset_starts` (no reference), `action_mode: absolute`, one task of kind
  `navigate`, and it was trained with an adversarial prior (`adversarial`: kind amp
  or app, its dataset the env's, its discriminator file named);
- policy.safetensors loads and fits the network and observation (Bob's own state
  plus the goal's 3 numbers) this code builds, for Bob's joints;
- the discriminator file is there and fits the discriminator its config describes
  (the app does not run it, but a folder without it is not the policy that was
  trained and evaluated, and could not be trained on);
- the dataset: its skill set loads, and each of its clips loads and fits Bob (Bob
  starts on one, and a fall's recovery puts him on it). APP's specialists are not
  run or checked: the app never needs them.

Which goal the policy sees (`GoalInView`): the one the simulator watches
(BobState.goal_id) where the simulator placed it (its GOAL_SET event), so a goal
the simulator refused never reaches the policy; with no goal open, one where Bob's
pelvis was when the last goal ended or the episode began: distance 0, training's
goal once reached, where standing pays.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import numpy as np

from .priors import PriorController, PriorError, PriorKind, PriorPolicy, check_prior, resolve_prior


class NavigateError(PriorError):
    """A navigate policy the app cannot run: the message says why."""


# The shipped navigate policies the app takes by default, the better one first (issue
# 18's benchmark decides; until one ships the app says so and asks for policy:=FOLDER).
SHIPPED = ("navigate_app", "navigate_amp")
TRAIN_CONFIGS = "src/bob_policy/config/train/navigate_amp.yaml (or navigate_app.yaml)"
GOAL_OBS = 3        # NavigatePart.obs_size: direction in the heading frame (2), distance (1)
NAVIGATE = PriorKind("navigate", GOAL_OBS, "navigate policy", SHIPPED, TRAIN_CONFIGS, NavigateError,
                     "policy:=PATH (./bob demo --app navigate --policy PATH)")

NavigatePolicy = PriorPolicy        # a checked navigate policy folder


def resolve_navigate(policy: str = "") -> Path:
    """A navigate policy folder: `policy` (a shipped policy's name or a checkpoint folder),
    or for "" the shipped default (SHIPPED, the first there is); a NavigateError says
    what is missing and how to pass a folder."""
    return resolve_prior(policy, NAVIGATE)


def check_navigate_policy(folder: Path, warm_start: bool = False) -> NavigatePolicy:
    """The metadata, discriminator and dataset checks above (the weights are checked by
    NavigateController when it loads them); a NavigateError says what is wrong.
    `warm_start`: also accept the priors' warm start (`kind: prior_distill`, distilled
    from the specialists into the prior's observation and action form, no discriminator
    yet): `./bob eval-navigate` judges it like a prior; the app does not run it."""
    return check_prior(folder, NAVIGATE, warm_start)


class NavigateController(PriorController):
    """A checked navigate policy as a controller: Observation (bob_policy.skills.controllers)
    and a goal (world x, y) in, PD targets out."""

    def __init__(self, policy: NavigatePolicy):
        super().__init__(policy, "navigate")

    def reset(self) -> None:
        pass

    def observe(self, o, goal) -> np.ndarray:
        """The training env's observation: Bob's own state (ObservationBuilder, no reference),
        then the navigate task's goal_observation."""
        from bob_sim.envs.tasks.navigate import goal_observation

        goal = np.asarray(goal, dtype=float)[None, :2]
        return np.concatenate([self.own(o), goal_observation(goal, o.root_pos[None], o.root_quat[None], self.cap)],
                              axis=1)[0]

    def act(self, o, goal) -> np.ndarray:
        return self.targets(self.network.act(self.observe(o, goal)[None])[0])


class GoalInView:
    """The goal the policy is shown on each state (see the module's docstring)."""

    def __init__(self):
        self.placed: dict[str, np.ndarray] = {}      # goal id -> where the simulator placed it (x, y)
        self.idle: Optional[np.ndarray] = None
        self.episode: Optional[int] = None
        self.named = ""                               # the goal the last state named

    def place(self, goal_id: str, position) -> None:
        """The simulator set a navigate goal (GOAL_SET) at `position` (world)."""
        self.placed[goal_id] = np.asarray(position, dtype=float)[:2].copy()

    def goal(self, episode: int, goal_id: str, pelvis) -> np.ndarray:
        """The goal (x, y) for a state of `episode` that names `goal_id`, Bob's pelvis at `pelvis`."""
        if episode != self.episode:
            self.episode, self.idle, self.named = episode, None, ""
        if goal_id in self.placed:
            self.named = goal_id
            return self.placed[goal_id]
        if self.idle is None or self.named:         # none yet this episode, or the last one just ended
            self.idle, self.named = np.asarray(pelvis, dtype=float)[:2].copy(), ""
        return self.idle


class FallRecovery:
    """When Bob, fallen, is put back on his feet: after `after_s` simulated seconds down
    (0: never), once per state (a state sent again after a respawn that did not come is
    answered as it is)."""

    def __init__(self, after_s: float):
        if not (math.isfinite(after_s) and after_s >= 0):
            raise NavigateError(f"recover_after_fall must be a number of seconds >= 0, got {after_s!r}")
        self.after_s = after_s
        self.since: Optional[float] = None
        self.asked: Optional[tuple] = None

    def due(self, episode: int, step: int, t: float, fallen: bool) -> bool:
        if not fallen or self.after_s <= 0:
            self.since = None
            return False
        if self.since is None or t < self.since:
            self.since = t
        if t - self.since < self.after_s - 1e-9 or self.asked == (episode, step):
            return False
        self.asked, self.since = (episode, step), None
        return True


def respawn_placement(clip, root_pos, root_quat, t: float):
    """Where the start clip's first frame goes to put Bob back on his feet: on his pelvis,
    his heading (bob_sim.core.placement.Placement.aligning)."""
    from bob_sim.core.placement import Placement
    return Placement.aligning(clip.root_pos[0], clip.root_quat[0], root_pos, root_quat, 0.0, t)
