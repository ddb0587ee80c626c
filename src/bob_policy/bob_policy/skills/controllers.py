"""Controllers: map Bob's state to PD targets. ROS-free.

- `ClipTracking` feeds the reference clip's joint angles one control step ahead
  as PD targets (the servo lags by about a step, so leading by one step halves
  the tracking error); with the root held it shows a clip on Bob's body.
- `LearnedImitation` runs a trained imitation policy: the same observation as in
  training (bob_sim.envs.observations), its deterministic action, and the PD
  targets the training environment would have sent.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from bob_retarget.clip import Clip
from bob_retarget.sampler import ClipSampler


@dataclass(frozen=True)
class Observation:
    """What a controller sees each control step (canonical joint order, world frame)."""
    time: float
    step: int
    root_pos: np.ndarray
    root_quat: np.ndarray       # w, x, y, z
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    root_lin_vel: np.ndarray = None
    root_ang_vel: np.ndarray = None
    body_pos: np.ndarray = None  # (B, 3), canonical body order


class Controller(Protocol):
    name: str

    def reset(self) -> None: ...

    def act(self, obs: Observation) -> np.ndarray: ...


class ClipTracking:
    def __init__(self, clip: Clip, control_dt: float, lead_steps: float = 1.0):
        self.name = f"clip_tracking:{clip.name}"
        self.sampler = ClipSampler(clip)
        self.lead = lead_steps * control_dt

    def reset(self) -> None:
        pass

    def act(self, obs: Observation) -> np.ndarray:
        return self.sampler.sample(obs.time + self.lead).joint_pos


class LearnedImitation:
    """A trained imitation policy (checkpoint folder) as a controller."""

    def __init__(self, folder, control_dt: float):
        from bob_description.model import load_bob
        from bob_retarget.clip import load_clip
        from bob_retarget.library import resolve_clip
        from bob_sim.envs.observations import ObservationBuilder
        from bob_sim.envs.reference import ReferenceTrack

        from ..checkpoints.checkpoint import read_meta
        from ..checkpoints.policy import LoadedPolicy

        meta = read_meta(folder)
        model, layout, _ = load_bob()
        clip = load_clip(resolve_clip(meta["config"]["env"]["clip"]), layout)
        self.ref = ReferenceTrack.build(clip, model, layout, control_dt)
        self.obs = ObservationBuilder(layout, None, self.ref)
        self.policy = LoadedPolicy(folder, self.obs.size, list(layout.joint_names), threads=1)
        self.control_dt = control_dt
        self.lo, self.hi = layout.joint_range.T
        self.name = f"policy:{meta.get('name', clip.name)}"

    def reset(self) -> None:
        pass

    def frame(self, t: float) -> int:
        return int(round(t / self.control_dt))

    def act(self, o: Observation) -> np.ndarray:
        frame = np.array([self.frame(o.time)])
        obs = self.obs.from_state(o.root_pos[None], o.root_quat[None], o.root_lin_vel[None], o.root_ang_vel[None],
                                  o.joint_pos[None], o.joint_vel[None], o.body_pos[None], frame)
        action = self.policy.act(obs)[0]
        i_next, _ = self.ref.index(frame + 1)
        return np.clip(self.ref.joint_pos[i_next[0]] + self.policy.action_scale * action, self.lo, self.hi)
