"""The strike app's prior policy: a walk-and-strike prior (AMP or APP, issue 19) that
walks Bob over to a strike goal anywhere and strikes it. ROS-free.

It was trained on the task `walk_strike` (bob_sim.envs.tasks.walk_strike; configs
strike_amp.yaml and strike_app.yaml): no reference to follow, Bob's own state
(`ObservationBuilder(reference=False)`), then the target's 5 numbers
(`strike_goal_observation`: its direction in the pelvis heading frame, its horizontal
distance, its height above the pelvis, the hit flag), absolute PD targets. The
checks of its folder are the priors' (bob_policy.skills.priors.check_prior, for the
task walk_strike), plus its task's settings, which say the limb it strikes with and
how far its targets lay (`check_strike_prior`).

In a policy set with a `prior:` section (bob_policy.skills.policy_sets.PriorConfig) it
is a skill of the skill manager (bob_policy.skills.manager) that follows no reference
(`track` None): the manager switches to it for a strike goal it takes, at the running
skill's safe moment but with no frame to match, and back to the initial skill with its
usual pose matching once the goal has ended; its /bob/reference names no clip (the
simulator draws no ghost while it runs). The manager decides what it is shown: the
target of its goal where the simulator placed it (GOAL_SET), from the step the
simulator watches it, and the hit flag (see SkillManager._prior_input).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import numpy as np

from .priors import PriorController, PriorError, PriorKind, PriorPolicy, check_prior, resolve_prior


class StrikePriorError(PriorError):
    """A walk-and-strike prior the strike app cannot run: the message says why."""


# The shipped walk-and-strike priors the strike app takes by default, the better first
# (2026-12-18, both at 3.1 M samples, half trained: strike_amp hits 0.375 of 200 close
# targets, strike_app 0.085; ./bob bench priors, docs/priors.md).
SHIPPED = ("strike_amp", "strike_app")
TRAIN_CONFIGS = "src/bob_policy/config/train/strike_app.yaml (or strike_amp.yaml)"
GOAL_OBS = 5        # WalkStrikePart.obs_size: direction (2), distance (1), height (1), hit flag (1)
WALK_STRIKE = PriorKind("walk_strike", GOAL_OBS, "walk-and-strike prior", SHIPPED, TRAIN_CONFIGS, StrikePriorError,
                        "prior:=PATH (./bob launch strike policy_set:=strike_anywhere prior:=PATH)")


@dataclass(frozen=True)
class StrikePrior:
    """A checked walk-and-strike prior folder and its training task's settings."""
    policy: PriorPolicy

    @property
    def task(self):
        """bob_sim.envs.tasks.walk_strike.WalkStrikeConfig, as training read it."""
        return self.policy.task

    @property
    def limb(self) -> str:
        return self.task.limb

    @property
    def distance(self) -> float:
        """m: how far from Bob's pelvis its training targets lay, at most."""
        return float(self.task.distance[1])


def resolve_strike_prior(policy: str = "") -> Path:
    """A walk-and-strike prior folder: `policy` (a shipped policy's name or a checkpoint
    folder), or for "" the shipped default (SHIPPED, the first there is)."""
    return resolve_prior(policy, WALK_STRIKE)


def check_strike_prior(folder: Path) -> StrikePrior:
    """The priors' checks for the task walk_strike, and its task's settings as training
    read them; a StrikePriorError says what is wrong."""
    return StrikePrior(check_prior(folder, WALK_STRIKE))


class StrikePriorSkill(PriorController):
    """A checked walk-and-strike prior as a skill controller of the manager (its
    SkillController, with no reference): a state and a StrikeInput in, PD targets out."""

    track = None                # follows no clip
    planted = None
    takes_strike = True

    def __init__(self, prior: StrikePrior):
        super().__init__(prior.policy, "prior")
        self.prior = prior
        self.limb = prior.limb

    def index(self, frame: int) -> int:
        return int(frame)

    def observe(self, s, strike) -> np.ndarray:
        """The training env's observation: Bob's own state, then the walk_strike task's
        strike_goal_observation of the target (world) and hit flag."""
        from bob_sim.envs.tasks.walk_strike import strike_goal_observation

        target = np.asarray(strike.target, dtype=float)[None, :3]
        goal = strike_goal_observation(target, np.array([bool(strike.hit)]), np.asarray(s.root_pos, float)[None],
                                       np.asarray(s.root_quat, float)[None], cap=self.cap)
        return np.concatenate([self.own(s), goal], axis=1)[0]

    def act(self, s, frame: int, placement, strike) -> np.ndarray:
        if strike is None:
            raise ValueError("the walk-and-strike prior needs a strike input (target and hit flag)")
        return self.targets(self.network.act(self.observe(s, strike)[None])[0])


def load_strike_prior(cfg, override: str = ""):
    """The prior of a policy set's `prior:` section (PriorConfig), or of `override` (a
    shipped name or a checkpoint folder: the app's prior:=), checked and loaded:
    (controller, bob_policy.skills.policy_sets.Resolved). Nothing to fall back on: a
    StrikePriorError says why it cannot run."""
    from .policy_sets import Resolved

    folder = resolve_strike_prior(override or cfg.policy)
    skill = StrikePriorSkill(check_strike_prior(folder))
    return skill, Resolved(cfg.name, "policy", str(folder), "", stand_in=False)
