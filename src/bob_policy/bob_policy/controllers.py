"""Controllers: map Bob's state to PD targets. ROS-free.

`ClipTracking` is the controller used until learned policies exist: it feeds the
reference clip's joint angles one control step ahead as PD targets (the PD
servo lags by about a step, so leading by one step halves the tracking error).
Learned policies implement the same `Controller` interface.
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
    root_quat: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray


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
