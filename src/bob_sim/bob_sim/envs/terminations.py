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
        # The same, as arrays over the geoms: one pass over all of them per step (with
        # every body but the feet, 15 geoms one at a time were a third of the env's own time).
        self._body = np.array([g[0] for g in self.geoms], dtype=int)
        self._centre = np.array([g[1] for g in self.geoms]).reshape(-1, 3)
        self._axis = np.array([g[2] for g in self.geoms]).reshape(-1, 3)
        self._radius = np.array([g[3] for g in self.geoms])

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
        n, g = body_pos.shape[0], len(self._body)
        q = body_quat[:, self._body]
        c = body_pos[:, self._body, 2] + quat_rotate(q, np.broadcast_to(self._centre, (n, g, 3)))[..., 2]
        ax = quat_rotate(q, np.broadcast_to(self._axis, (n, g, 3)))[..., 2]
        return (c - np.abs(ax) - self._radius).min(axis=1) < self.height
