"""Transition starts: episodes that begin the way a skill switch hands Bob over.

The skill manager switches on the new skill's reference frame nearest to Bob's
pose and places that reference on him (bob_policy.skills.manager). A policy trained only
from its own reference states (reference state initialisation) has never seen
what it is handed then: a walker's forward momentum at the start of a punch, a
punch's guard at the start of a walk. A share of the episode starts here is such
a handover instead: Bob in a state of another clip's reference, the own reference
started on the frame the manager would pick (same matcher), placed on Bob (same
heading, same spot), so the policy learns to take over from the skills it
follows in the app.

A source is either a clip (its reference states) or, closer to the app, a
trained policy: the states Bob is actually in when that policy runs, which sit
lower and move faster than its clip (the punch policy's pelvis is 8 cm below the
punch clip's at the same frames). Recording a policy needs the trainer's side
(bob_policy.training.handover); this module takes the recorded states as data.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip

from ..core.config import from_mapping
from .matching import FrameMatcher
from .reference import ReferenceTrack
from .rotations import heading, quat_conj, quat_mul, quat_rotate, rotate_yaw, yaw_quat


@dataclass
class TransitionSource:
    clip: Optional[str] = None            # hand over from this clip's reference states ...
    policy: Optional[str] = None          # ... or from this policy's own (a shipped name or a checkpoint folder)
    frames: Optional[tuple] = None        # [first, end) of its reference frames to hand over from; default: all
    seconds: float = 4.0                  # a policy source: how long each recording episode runs
    # A policy source: its recording episodes start as its own switches do (from its own
    # transition sources) rather than on its reference. Default: for a one-shot clip,
    # which always begins with a switch; give true for a looping skill the app leaves
    # soon after switching to it (the kick: one cycle, then back to the walk).
    switched_in: Optional[bool] = None
    weight: float = 1.0                   # its share of the handover starts, relative to the other sources'

    def __post_init__(self):
        if (self.clip is None) == (self.policy is None):
            raise ValueError(f"env.transitions.sources: give a clip or a policy, not {self}")
        if self.seconds <= 0:
            raise ValueError(f"env.transitions.sources: seconds must be positive, got {self.seconds}")
        if not self.weight > 0:
            raise ValueError(f"env.transitions.sources: weight must be positive, got {self.weight}")


@dataclass
class HandoverStates:
    """States Bob may be handed over in: root (world frame; angular velocity in the
    world frame too), joints, and body positions for the frame matcher."""
    root_pos: np.ndarray        # (N, 3)
    root_quat: np.ndarray       # (N, 4)
    joint_pos: np.ndarray       # (N, J)
    root_lin_vel: np.ndarray    # (N, 3)
    root_ang_vel: np.ndarray    # (N, 3)
    joint_vel: np.ndarray       # (N, J)
    body_pos: np.ndarray        # (N, B, 3)

    def __len__(self) -> int:
        return len(self.root_pos)

    @classmethod
    def from_track(cls, track: ReferenceTrack, frames) -> "HandoverStates":
        f = np.asarray(frames, dtype=int)
        return cls(track.root_pos[f], track.root_quat[f], track.joint_pos[f], track.root_lin_vel[f],
                   track.root_ang_vel[f], track.joint_vel[f], track.body_pos[f])


# Records a policy source's states; bob_policy.training.handover.record_handover_states is the one in use.
PolicyRecorder = Callable[[TransitionSource], HandoverStates]


@dataclass
class TransitionConfig:
    sources: list = field(default_factory=list)   # TransitionSource: the skills this one takes over from
    fraction: float = 0.3                 # of episode starts
    frames: Optional[tuple] = None        # own frames a switch may start on; default: all (a loop), first half
    velocity_weight: float = 0.1          # as the policy set's switch.velocity_weight
    velocity_noise: float = 0.0           # m/s, uniform per horizontal axis, added to Bob's root velocity:
                                          # the policy handing over is not on its reference either

    @classmethod
    def from_dict(cls, d: dict) -> "TransitionConfig":
        d = dict(d)
        sources = [from_mapping(TransitionSource, s, "env.transitions.sources") for s in d.pop("sources", [])]
        if not sources:
            raise ValueError("env.transitions: no sources")
        cfg = from_mapping(cls, d, "env.transitions", sources=sources)
        if not 0.0 <= cfg.fraction <= 1.0:
            raise ValueError(f"env.transitions.fraction: {cfg.fraction}; expected 0..1")
        return cfg


def frame_window(frames: Optional[tuple], track: ReferenceTrack, default_half: bool) -> range:
    """The frames [first, end) of a track, checked; by default all a switch may use
    (a one-shot clip: not its last frame, and as the new skill only its first half)."""
    if frames is not None:
        first, end = int(frames[0]), min(int(frames[1]), track.num_frames - 1 if not track.loop else track.num_frames)
        if not 0 <= first < end:
            raise ValueError(f"transition frames {list(frames)} do not fit {track.name} ({track.num_frames} frames)")
        return range(first, end)
    if track.loop:
        return range(track.num_frames)
    return range(max(track.num_frames // 2, 1) if default_half else track.num_frames - 1)


class TransitionStarts:
    def __init__(self, cfg: TransitionConfig, own: ReferenceTrack, model, layout, control_dt: float,
                 rng: np.random.Generator, record_policy: Optional[PolicyRecorder] = None):
        self.cfg, self.own, self.layout, self.rng = cfg, own, layout, rng
        self.matcher = FrameMatcher(own, frame_window(cfg.frames, own, True), cfg.velocity_weight)
        self.sources: list[HandoverStates] = []
        for s in cfg.sources:
            if s.policy is not None:
                if record_policy is None:
                    raise ValueError(f"env.transitions: source policy {s.policy!r} has to be recorded first; "
                                     "the trainer (./bob train) does that")
                states = record_policy(s)
                if len(states) == 0:
                    raise ValueError(f"env.transitions: policy {s.policy!r} gave no states on frames {s.frames}")
            else:
                track = ReferenceTrack.build(load_clip(resolve_clip(s.clip), layout), model, layout, control_dt)
                states = HandoverStates.from_track(track, frame_window(s.frames, track, False))
            self.sources.append(states)

    def sample(self, n: int) -> tuple[np.ndarray, dict]:
        """(own frames, state) for n handovers; state: root_pos, root_quat, joint_pos,
        root_lin_vel (world), root_ang_vel (body frame, as MuJoCo's qvel), joint_vel."""
        own = self.own
        weights = np.array([s.weight for s in self.cfg.sources], dtype=float)
        which = self.rng.choice(len(self.sources), size=n, p=weights / weights.sum())
        frames = np.zeros(n, dtype=np.int64)
        keys = ("root_pos", "root_quat", "joint_pos", "root_lin_vel", "root_ang_vel", "joint_vel")
        state = {k: [] for k in keys}
        for j in range(n):
            src = self.sources[which[j]]
            k = int(self.rng.integers(0, len(src)))
            f, _ = self.matcher.nearest(src.body_pos[k], src.root_pos[k], src.root_quat[k], src.root_lin_vel[k])
            f = int(f)
            # Placed as Placement.aligning places a reference on Bob, the other way round:
            # Bob's pose turned to the reference's heading, on its spot on the floor.
            turn = np.asarray(heading(own.root_quat[f]) - heading(src.root_quat[k]))
            quat = quat_mul(yaw_quat(turn), src.root_quat[k])
            frames[j] = f
            state["root_pos"].append([own.root_pos[f, 0], own.root_pos[f, 1], src.root_pos[k, 2]])
            state["root_quat"].append(quat)
            state["joint_pos"].append(src.joint_pos[k])
            noise = np.zeros(3)
            noise[:2] = self.rng.uniform(-self.cfg.velocity_noise, self.cfg.velocity_noise, size=2)
            state["root_lin_vel"].append(rotate_yaw(turn, src.root_lin_vel[k]) + noise)
            state["root_ang_vel"].append(quat_rotate(quat_conj(quat), rotate_yaw(turn, src.root_ang_vel[k])))
            state["joint_vel"].append(src.joint_vel[k])
        return frames, {k: np.array(v, dtype=float) for k, v in state.items()}
