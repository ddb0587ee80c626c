"""What the parts of an environment step share: Bob's state and the reference's at
the same frame, built once per step (the reward terms, the tasks and the tracking
error all read it)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class StepState:
    bob: dict                    # root_pos, root_quat, root_lin_vel, root_ang_vel (world), joint_pos,
                                 # joint_vel, body_pos, body_quat, com_vel; "local": bodies in the heading frame
    ref: dict                    # the same keys for the reference (no body_quat)
    joint_weights: np.ndarray    # (J,) DeepMimic's per-joint weights, normalised to sum 1
    end_effectors: np.ndarray    # body indices of the feet and hands
    cache: dict = field(default_factory=dict)   # values several terms share (computed by the first)
