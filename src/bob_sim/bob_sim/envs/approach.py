"""DeepMimic's reward for moving toward a point at a target speed (r_vel of its
target-location and strike scenes, `SceneTargetAMP`, `SceneStrikeAMP`): one
function for the tasks that walk Bob somewhere."""
from __future__ import annotations

import numpy as np


def approach_reward(velocity: np.ndarray, direction: np.ndarray, speed: float) -> np.ndarray:
    """(N,) exp(-(4 / v*^2) max(v* - v . dir, 0)^2), v* = `speed`, for velocities (N, k)
    and unit directions to the point (N, k): 1 at v* toward the point or faster, less
    below it, about 0 moving away."""
    toward = (velocity * direction).sum(1)
    return np.exp(-(4.0 / speed ** 2) * np.maximum(speed - toward, 0.0) ** 2)
