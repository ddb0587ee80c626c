"""Early termination: DeepMimic's fall rule, the pelvis, torso or head touching the floor.

The lowest point of those bodies' geoms (capsules and spheres, from their sensed
pose) is compared with the floor, in bulk; no contact search is needed.
"""
from __future__ import annotations

import mujoco
import numpy as np

from .rotations import quat_rotate

FALL_BODIES = ("pelvis", "torso", "head")


class FallDetector:
    def __init__(self, model: mujoco.MjModel, layout, height: float, bodies=FALL_BODIES):
        self.height = height
        self.geoms = self._geometry(model, layout, bodies)

    @staticmethod
    def _geometry(model: mujoco.MjModel, layout, bodies):
        """(body index, geom local centre, local axis * half length, radius) of the fall bodies' geoms."""
        out = []
        for name in bodies:
            bid = model.body(name).id
            b = layout.body_names.index(name)
            for g in range(model.ngeom):
                if model.geom_bodyid[g] != bid:
                    continue
                rot = np.empty(9)
                mujoco.mju_quat2Mat(rot, model.geom_quat[g])
                half = model.geom_size[g, 1] if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
                out.append((b, model.geom_pos[g].copy(), rot.reshape(3, 3)[:, 2] * half, model.geom_size[g, 0]))
        return out

    def fallen(self, body_pos: np.ndarray, body_quat: np.ndarray) -> np.ndarray:
        """(N,) whether a fall body is within `height` of the floor; (N, B, 3/4) sensed bodies."""
        n = body_pos.shape[0]
        low = np.full(n, np.inf)
        for b, centre, axis, radius in self.geoms:
            c = body_pos[:, b] + quat_rotate(body_quat[:, b], np.broadcast_to(centre, (n, 3)))
            ax = quat_rotate(body_quat[:, b], np.broadcast_to(axis, (n, 3)))
            low = np.minimum(low, c[:, 2] - np.abs(ax[:, 2]) - radius)
        return low < self.height
