"""Walking to a goal on the ground: how a NAVIGATE goal is placed and judged. ROS-free.

One place for the rules, shared by the simulator (bob_sim.core.tasks: its SUCCESS,
TIMEOUT and FALL events), the training task (bob_sim.envs.tasks.navigate: its
"reached") and the evaluation (bob_sim.evaluation.timeline):
- success: Bob's pelvis within `radius` of the goal, measured on the ground
  (horizontally), 0.5 m by default (issue 18);
- time limit: distance / 0.7 m/s + 5 s, the distance from the pelvis to the goal
  when the goal is set, unless the goal gives its own `timeout`;
- reach: a goal must lie on the world's floor (|x| and |y| within its half size)
  and within `max_distance` (50 m by default; a parameter of the simulator) of the
  pelvis; farther goals are refused with the reason;
- frames: `world` (x, y on the floor) and `bob` (x forward and y left of the
  pelvis heading, from the pelvis, on the floor). A goal lies on the ground: z = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..envs.rotations import heading, rotate_yaw

SUCCESS_RADIUS = 0.5        # m
FRAMES = ("world", "bob")


@dataclass(frozen=True)
class NavigateRules:
    radius: float = SUCCESS_RADIUS      # m: the default success radius
    pace: float = 0.7                   # m/s: the time limit's pace ...
    slack: float = 5.0                  # s: ... plus this
    max_distance: float = 50.0          # m from the pelvis: farther goals are out of reach

    def time_limit(self, distance: float) -> float:
        """Simulated seconds a goal `distance` m away has (issue 18: d / 0.7 m/s + 5 s)."""
        return float(distance) / self.pace + self.slack


def ground_distance(a, b) -> np.ndarray:
    """Horizontal distance between points (..., >= 2): x and y only."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.linalg.norm(a[..., :2] - b[..., :2], axis=-1)


def reached(distance, radius) -> np.ndarray:
    """The success rule: the pelvis within `radius` of the goal, on the ground."""
    return np.asarray(distance) <= radius


def goal_in_world(frame: str, position, root_pos, root_quat) -> np.ndarray:
    """A goal's world position on the ground (x, y, 0) from its frame: `world`, or `bob`
    (x forward, y left of the pelvis heading, from the pelvis); a ValueError names a
    frame that is neither."""
    xy = np.asarray(position, dtype=float)[:2]
    if frame in ("", "world"):
        return np.array([xy[0], xy[1], 0.0])
    if frame == "bob":
        turned = rotate_yaw(np.atleast_1d(heading(np.asarray(root_quat, dtype=float))),
                            np.array([[xy[0], xy[1], 0.0]]))[0]
        return np.array([root_pos[0] + turned[0], root_pos[1] + turned[1], 0.0])
    raise ValueError(f"goal frame {frame!r} is not one of {list(FRAMES)}")


def reach_problem(goal, root_pos, floor_half_size: float, max_distance: float) -> str:
    """Why a goal (world) is out of Bob's reach, or "" where it is not: off the floor, or
    farther than `max_distance` from his pelvis."""
    x, y = float(goal[0]), float(goal[1])
    if max(abs(x), abs(y)) > floor_half_size:
        return (f"goal ({x:.2f}, {y:.2f}) is unreachable: beyond the floor's edge "
                f"(|x|, |y| <= {floor_half_size:g} m)")
    d = float(ground_distance(goal, root_pos))
    if d > max_distance:
        return f"goal ({x:.2f}, {y:.2f}) is unreachable: {d:.1f} m from Bob, more than {max_distance:g} m"
    return ""

