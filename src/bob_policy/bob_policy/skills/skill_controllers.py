"""The controllers a skill runs, on a placed reference. ROS-free.

Both follow a `ReferenceTrack` (the clip at the control rate, as in training)
whose frame and world placement the skill manager chooses:
- `TrackingSkill`: the reference's next frame as PD targets (clip tracking, the
  stand-in while a skill's policy is not trained);
- `PolicySkill`: a trained imitation policy, strike policies included. Its
  reference track is placed in the world where the skill started (once per
  switch), so the training environment's own observation code
  (bob_sim.envs.observations) sees Bob and the reference as in training: the
  observation is heading-invariant, and a placement is a turn about Z and a
  shift; a policy trained with a strike config also gets
  the 4 numbers of bob_sim.envs.strike.StrikeTask.observe (target in the pelvis
  heading frame, hit flag) from the current goal. The PD targets are the
  training environment's: the reference's next frame plus the scaled action,
  clipped to the joint ranges;
- `StyleSkill`: one skill of a multi-skill policy (one network for several clips,
  bob_sim.envs.multi_clip): the same observation on its own clip's placed track,
  then the skill's one-hot, as the training env appends it; the same PD targets.
"""
from __future__ import annotations

from types import SimpleNamespace
from typing import Callable, Optional

import numpy as np

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.core.placement import Placement
from bob_sim.envs.observations import ObservationBuilder
from bob_sim.envs.reference import ReferenceTrack
from bob_sim.envs.strike import StrikeConfig, StrikeTask, limb_strike_frame, next_strike, place_targets

from ..checkpoints.checkpoint import read_meta
from ..checkpoints.policy import LoadedPolicy
from .manager import FEET, SkillState, StrikeInput
from .policy_sets import PolicySet, PolicySetError, resolve_skill

STRIKE_OBS = 4      # StrikeTask.obs_size: target (3) in the heading frame, hit flag


class ReferenceSkill:
    """A clip at the control rate (as training builds it) and its planted feet per frame."""

    def __init__(self, clip_name: str, model, layout, dt: float):
        clip = load_clip(resolve_clip(clip_name), layout)
        self.track = ReferenceTrack.build(clip, model, layout, dt)
        # The clip's own foot-contact labels (foot low and slow), sampled at the track's frames.
        rows = np.minimum(np.round(np.arange(len(self.track.joint_pos)) * dt * clip.fps).astype(int),
                          clip.num_frames - 1)
        cols = [clip.foot_bodies.index(f) for f in FEET]
        self.planted = np.asarray(clip.foot_contact, dtype=bool)[rows][:, cols]
        self._frame = np.empty(1, dtype=np.int64)

    def index(self, frame: int) -> int:
        self._frame[0] = frame
        return int(self.track.index(self._frame)[0][0])


class TrackingSkill(ReferenceSkill):
    takes_strike = False

    def __init__(self, clip_name: str, model, layout, dt: float):
        super().__init__(clip_name, model, layout, dt)
        self.name = f"clip_tracking:{clip_name}"

    def act(self, s: SkillState, frame: int, placement: Placement, strike: Optional[StrikeInput]) -> np.ndarray:
        # One frame ahead: the servos lag by about a control step (as ClipTracking's lead).
        return self.track.joint_pos[self.index(frame + 1)]


def strike_observation(strike: StrikeInput, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
    """The training task's own observe(): its layout cannot drift from what the policy learned.
    Heading-frame offsets do not change under a placement, so world coordinates do."""
    task = SimpleNamespace(target=np.asarray(strike.target, float)[None], hit=np.array([bool(strike.hit)]))
    return StrikeTask.observe(task, root_pos[None], root_quat[None])[0]


class _PlacedPolicy(ReferenceSkill):
    """A trained policy on a placed reference track: the training env's imitation
    observation and its residual PD targets (the reference's next frame plus the scaled
    action, clipped to the joint ranges)."""

    def _setup(self, layout, policy: LoadedPolicy) -> None:
        self.obs = ObservationBuilder(layout, None, self.track)
        self.policy = policy
        self.scale = policy.action_scale
        self.lo, self.hi = layout.joint_range.T
        self._layout = layout
        self._placed: tuple = (None, self.obs)

    def _builder(self, placement: Placement) -> ObservationBuilder:
        """The observation builder on the track as placed: rebuilt once per placement,
        so a step costs no more than in training (no per-step transforms)."""
        if self._placed[0] is not placement:
            track = self.track if placement.unmoved else placement.track_to_world(self.track)
            self._placed = (placement, ObservationBuilder(self._layout, None, track))
        return self._placed[1]

    def _imitation_observation(self, s: SkillState, frame: int, placement: Placement) -> np.ndarray:
        self._frame[0] = frame
        return self._builder(placement).from_state(
            s.root_pos[None], s.root_quat[None], s.root_lin_vel[None], s.root_ang_vel[None], s.joint_pos[None],
            s.joint_vel[None], s.body_pos[None], self._frame)[0]

    def act(self, s: SkillState, frame: int, placement: Placement, strike: Optional[StrikeInput]) -> np.ndarray:
        action = self.policy.act(self.observe(s, frame, placement, strike)[None])[0]
        return np.clip(self.track.joint_pos[self.index(frame + 1)] + self.scale * action, self.lo, self.hi)


class PolicySkill(_PlacedPolicy):
    def __init__(self, folder, model, layout, dt: float):
        meta = read_meta(folder)
        env = meta["config"]["env"]
        self.meta = meta
        super().__init__(env["clip"], model, layout, dt)
        self.strike_config = env.get("strike") or None
        self.takes_strike = self.strike_config is not None
        size = ObservationBuilder(layout, None, self.track).size + (STRIKE_OBS if self.takes_strike else 0)
        self._setup(layout, LoadedPolicy(folder, size, list(layout.joint_names), threads=1))
        self.name = f"policy:{meta.get('name', folder)}"
        if self.takes_strike:
            self._strike = StrikeConfig.from_dict(self.strike_config)
            self._strike_k = limb_strike_frame(self._strike, self.track, layout)
            self._respawn = int(round(self._strike.respawn_after_s / dt))

    def idle_target(self, held: Optional[tuple], frame: int, root_pos: np.ndarray,
                    root_quat: np.ndarray) -> tuple[np.ndarray, int]:
        """(target, absolute frame of its strike) that a strike policy with no goal is
        shown on absolute reference `frame`: `held` until training would replace it (a
        looping clip: `respawn_after_s` after its strike), then the target training
        would draw for the next strike, in the middle of its distribution. Training only
        ever showed the policy a target, so a kick run with none, as after a
        /skill_select alone, was a state it had not met and fell from (5 of 12 such
        kicks, against 2 of 67 with a goal)."""
        if held is not None and (not self.track.loop or frame <= held[1] + self._respawn):
            return held
        at = int(next_strike(self.track, np.array([frame]), self._strike_k)[0])
        c = self._strike
        target = place_targets(self.track, np.array([at]), np.array([frame]), np.asarray(root_pos, float)[None],
                               np.asarray(root_quat, float)[None], c.bearing, np.array([np.mean(c.distance)]),
                               np.zeros(1), np.array([np.mean(c.height)]))[0]
        return target, at

    def observe(self, s: SkillState, frame: int, placement: Placement,
                strike: Optional[StrikeInput]) -> np.ndarray:
        """The observation the policy acts on."""
        obs = self._imitation_observation(s, frame, placement)
        if not self.takes_strike:
            return obs
        if strike is None:
            raise ValueError("a strike policy needs a strike input (target and hit flag)")
        return np.concatenate([obs, strike_observation(strike, s.root_pos, s.root_quat)])


class StyleSkill(_PlacedPolicy):
    """One skill of a multi-skill policy: its clip's reference (placed by the skill
    manager as the training env places it at a change), the network every skill of the
    set shares, and the skill's one-hot after the imitation observation (policy.json's
    `skill_set.one_hot_offset`), as bob_sim.envs.multi_clip.MultiClipReference.observe
    gives it in training."""

    takes_strike = False

    def __init__(self, clip_name: str, one_hot: np.ndarray, policy: LoadedPolicy, model, layout, dt: float,
                 name: str):
        super().__init__(clip_name, model, layout, dt)
        self._setup(layout, policy)
        self.one_hot = np.asarray(one_hot, dtype=float)
        self.name = name

    def observe(self, s: SkillState, frame: int, placement: Placement,
                strike: Optional[StrikeInput] = None) -> np.ndarray:
        """The observation the network acts on: the imitation observation, then the one-hot."""
        return np.concatenate([self._imitation_observation(s, frame, placement), self.one_hot])


def build_controller(kind: str, source: str, model, layout, dt: float):
    return PolicySkill(source, model, layout, dt) if kind == "policy" else TrackingSkill(source, model, layout, dt)


def load_skills(policy_set: PolicySet, dt: float, log: Callable[[str], None] = print, prior: str = ""):
    """Every skill's controller: its first candidate that loads. Returns (controllers,
    resolved, problems); a skill none of whose candidates loads is left out (problems
    says why), and a PolicySetError is raised when no skill is left. The set's prior
    (`prior:`; `prior`, a shipped name or a checkpoint folder, in place of the set's)
    has nothing to fall back on: a folder that is missing, not a walk-and-strike prior
    or broken raises a StrikePriorError that says why."""
    from bob_description.model import load_bob
    model, layout, _ = load_bob()
    controllers, resolved, problems = {}, {}, []
    for spec in policy_set.skills:
        built = {}

        def load(kind, source, built=built):
            built["c"] = build_controller(kind, source, model, layout, dt)

        try:
            r = resolve_skill(spec, load)
        except PolicySetError as exc:
            problems.append(f"{exc}; skill {spec.name!r} left out")
            continue
        problems.extend(f"{n}; using {r.controller}" + (" (a stand-in)" if r.stand_in else "") for n in r.notes)
        controllers[spec.name], resolved[spec.name] = built["c"], r
        log(f"skill {spec.name}: {r.controller}" + (" (stand-in)" if r.stand_in else ""))
    if not controllers:
        raise PolicySetError(f"policy set {policy_set.name!r}: no skill could be loaded: {'; '.join(problems)}")
    if policy_set.prior is not None:
        from .strike_prior import load_strike_prior
        name = policy_set.prior.name
        controllers[name], resolved[name] = load_strike_prior(policy_set.prior, prior)
        log(f"prior {name}: {controllers[name].name} ({resolved[name].source})")
    elif prior:
        raise PolicySetError(f"policy set {policy_set.name!r} has no prior (`prior:`); prior:={prior!r} is for a set "
                             "with one, e.g. strike_anywhere")
    return controllers, resolved, problems
