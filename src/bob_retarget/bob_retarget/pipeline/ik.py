"""Whole-clip inverse kinematics on Bob's MuJoCo model: damped Gauss-Newton over
all frames at once, with joint limits and a floor.

Unknowns per frame: root position (3), root rotation (3, a world rotation vector
applied on the left), Bob's 28 hinge angles. Residuals, each weighted per frame:
- orientation of bodies against target rotations (log map, rad),
- positions of points on bodies against targets (m; per-axis weights, so a
  stance pin can hold x, y and z while a floor-only term holds z),
- the floor: every geom's lowest point pushed up where it is below z = 0,
- a prior pulling hinge angles toward a reference pose (the rotation transfer),
  which settles what the tasks leave free (hip twist with a straight knee).

Why not `mink` (the differential-IK library on MuJoCo): it solves one
configuration at a time through a QP, with per-task Python objects; a clip is
hundreds of independent small problems of the same shape, which numpy solves as
one batch: kinematics is MuJoCo's own (`mj_kinematics` per frame), Jacobians come
in closed form from the joint axes and anchors MuJoCo reports (a hinge k moves a
point p on a body below it by a_k x (p - o_k)), and the normal equations of all
frames are solved in one `numpy.linalg.solve`. Limits are kept by an active set
(hinges at a bound whose step would leave it are frozen and the step re-solved).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from bob_description.model import BobLayout, load_bob
from bob_description.spec import BobSpec


@dataclass
class Pose:
    root_pos: np.ndarray      # (T, 3)
    root_quat: np.ndarray     # (T, 4) w, x, y, z
    joint_pos: np.ndarray     # (T, J) canonical order

    def copy(self) -> "Pose":
        return Pose(self.root_pos.copy(), self.root_quat.copy(), self.joint_pos.copy())

    @property
    def num_frames(self) -> int:
        return len(self.joint_pos)


@dataclass
class OrientTask:
    body: str
    target: np.ndarray        # (T, 3, 3) world rotation
    weight: np.ndarray        # (T,) or scalar


@dataclass
class PointTask:
    body: str
    local: np.ndarray         # (3,) point in the body frame
    target: np.ndarray        # (T, 3) world
    weight: np.ndarray        # (T,), (T, 3) or scalar


@dataclass
class Problem:
    orient: list[OrientTask] = field(default_factory=list)
    points: list[PointTask] = field(default_factory=list)
    prior: Optional[np.ndarray] = None     # (T, J)
    prior_weight: float = 0.05
    floor_weight: float = 10.0
    damping: float = 1e-3


@dataclass
class Kinematics:
    xpos: np.ndarray          # (T, B, 3) canonical bodies
    xmat: np.ndarray          # (T, B, 3, 3)
    anchor: np.ndarray        # (T, J, 3) hinge anchors, world
    axis: np.ndarray          # (T, J, 3) hinge axes, world
    low: np.ndarray           # (T, G, 3) lowest point of each of Bob's geoms


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def quat_to_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    return Rotation.from_quat(np.asarray(q_wxyz)[..., [1, 2, 3, 0]]).as_matrix()


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(r).as_quat()[..., [3, 0, 1, 2]]


def rotation_log(r: np.ndarray) -> np.ndarray:
    """World rotation vectors of (..., 3, 3) rotations."""
    shape = r.shape[:-2]
    return Rotation.from_matrix(r.reshape(-1, 3, 3)).as_rotvec().reshape(shape + (3,))


class BobIK:
    def __init__(self, model: Optional[mujoco.MjModel] = None, layout: Optional[BobLayout] = None,
                 spec: Optional[BobSpec] = None):
        if model is None or layout is None or spec is None:
            model, layout, spec = load_bob()
        self.model, self.layout, self.spec = model, layout, spec
        self.data = mujoco.MjData(model)
        self.body_index = {n: i for i, n in enumerate(layout.body_names)}
        self.joint_ids = np.array([model.joint(n).id for n in layout.joint_names])
        self.geom_ids = layout.bob_geom_ids
        bid_to_canon = {int(b): i for i, b in enumerate(layout.body_ids)}
        self.geom_body = np.array([bid_to_canon[int(model.geom_bodyid[g])] for g in self.geom_ids])
        # mask[b, k]: hinge k moves body b (its joint sits on b or an ancestor).
        nb, nj = len(layout.body_ids), layout.num_joints
        self.mask = np.zeros((nb, nj))
        for i, b in enumerate(layout.body_ids):
            chain = set()
            cur = int(b)
            while cur > 0:
                chain.add(cur)
                cur = int(model.body_parentid[cur])
            for k, jid in enumerate(self.joint_ids):
                if int(model.jnt_bodyid[jid]) in chain:
                    self.mask[i, k] = 1.0
        self.lo, self.hi = layout.joint_range[:, 0].copy(), layout.joint_range[:, 1].copy()
        self._gtype = model.geom_type[self.geom_ids]
        self._gsize = model.geom_size[self.geom_ids]

    # -- kinematics --------------------------------------------------------------------
    def kinematics(self, pose: Pose) -> Kinematics:
        m, d, L = self.model, self.data, self.layout
        T = pose.num_frames
        qpos = np.tile(d.qpos, (T, 1))
        qpos[:, L.root_qpos:L.root_qpos + 3] = pose.root_pos
        qpos[:, L.root_qpos + 3:L.root_qpos + 7] = pose.root_quat
        qpos[:, L.qpos_idx] = pose.joint_pos
        nb, nj, ng = len(L.body_ids), L.num_joints, len(self.geom_ids)
        xpos, xmat = np.empty((T, nb, 3)), np.empty((T, nb, 9))
        anchor, axis = np.empty((T, nj, 3)), np.empty((T, nj, 3))
        gpos, gmat = np.empty((T, ng, 3)), np.empty((T, ng, 9))
        bids, jids, gids = L.body_ids, self.joint_ids, self.geom_ids
        for t in range(T):
            d.qpos[:] = qpos[t]
            mujoco.mj_kinematics(m, d)
            xpos[t], xmat[t] = d.xpos[bids], d.xmat[bids]
            anchor[t], axis[t] = d.xanchor[jids], d.xaxis[jids]
            gpos[t], gmat[t] = d.geom_xpos[gids], d.geom_xmat[gids]
        return Kinematics(xpos, xmat.reshape(T, nb, 3, 3), anchor, axis,
                          self._lowest(gpos, gmat.reshape(T, ng, 3, 3)))

    def _lowest(self, c: np.ndarray, R: np.ndarray) -> np.ndarray:
        """World lowest point of each geom (sphere, capsule, box)."""
        low = c.copy()
        size = self._gsize
        sphere = self._gtype == mujoco.mjtGeom.mjGEOM_SPHERE
        capsule = self._gtype == mujoco.mjtGeom.mjGEOM_CAPSULE
        box = self._gtype == mujoco.mjtGeom.mjGEOM_BOX
        low[:, sphere, 2] -= size[sphere, 0]
        ax = R[:, capsule][..., 2]                                     # capsule axis, world
        sgn = np.where(ax[..., 2:3] > 0, -1.0, 1.0)
        low[:, capsule] += sgn * size[capsule, 1][None, :, None] * ax
        low[:, capsule, 2] -= size[capsule, 0]
        cols = R[:, box]                                               # (T, nbox, 3, 3): columns = axes
        sgn = np.where(cols[:, :, 2, :] > 0, -1.0, 1.0)                # per local axis
        low[:, box] += np.einsum("tnik,tnk->tni", cols, sgn * size[box][None])
        return low

    def points(self, kin: Kinematics, body: str, local: np.ndarray) -> np.ndarray:
        b = self.body_index[body]
        return kin.xpos[:, b] + kin.xmat[:, b] @ np.asarray(local, dtype=float)

    # -- Jacobians ---------------------------------------------------------------------
    def _point_jac(self, kin: Kinematics, root: np.ndarray, p: np.ndarray, bodies: np.ndarray) -> np.ndarray:
        """(T, n, 3, 6+J) Jacobians of world points p (T, n, 3) on canonical bodies (n,)."""
        T, n = p.shape[:2]
        J = np.zeros((T, n, 3, 6 + self.layout.num_joints))
        J[..., :3] = np.eye(3)
        J[..., 3:6] = -_skew(p - root[:, None])
        lever = p[:, :, None, :] - kin.anchor[:, None]                  # (T, n, J, 3)
        cols = np.cross(kin.axis[:, None], lever) * self.mask[bodies][None, :, :, None]
        J[..., 6:] = cols.transpose(0, 1, 3, 2)
        return J

    def _rot_jac(self, kin: Kinematics, bodies: np.ndarray) -> np.ndarray:
        T, n = kin.axis.shape[0], len(bodies)
        J = np.zeros((T, n, 3, 6 + self.layout.num_joints))
        J[..., 3:6] = np.eye(3)
        J[..., 6:] = (kin.axis[:, None] * self.mask[bodies][None, :, :, None]).transpose(0, 1, 3, 2)
        return J

    @staticmethod
    def _weights(w, T: int, dims: int = 3) -> np.ndarray:
        w = np.asarray(w, dtype=float)
        if w.ndim == 0:
            return np.full((T, dims), float(w))
        if w.ndim == 1:
            return np.repeat(w[:, None], dims, axis=1)
        return w

    def residuals(self, problem: Problem, pose: Pose, kin: Kinematics):
        """Stacked residuals r (T, m), Jacobians J (T, m, 6+J) and sqrt-weights (T, m)."""
        T = pose.num_frames
        rs, Js, ws = [], [], []
        if problem.orient:
            bodies = np.array([self.body_index[t.body] for t in problem.orient])
            target = np.stack([t.target for t in problem.orient], axis=1)          # (T, n, 3, 3)
            cur = kin.xmat[:, bodies]
            r = rotation_log(target @ np.swapaxes(cur, -1, -2))
            rs.append(r.reshape(T, -1))
            Js.append(self._rot_jac(kin, bodies).reshape(T, -1, 6 + self.layout.num_joints))
            ws.append(np.concatenate([self._weights(t.weight, T) for t in problem.orient], axis=1))
        if problem.points:
            bodies = np.array([self.body_index[t.body] for t in problem.points])
            p = np.stack([kin.xpos[:, b] + kin.xmat[:, b] @ t.local for b, t in zip(bodies, problem.points)], 1)
            target = np.stack([t.target for t in problem.points], axis=1)
            rs.append((target - p).reshape(T, -1))
            Js.append(self._point_jac(kin, pose.root_pos, p, bodies).reshape(T, -1, 6 + self.layout.num_joints))
            ws.append(np.concatenate([self._weights(t.weight, T) for t in problem.points], axis=1))
        if problem.floor_weight > 0:
            low = kin.low
            J = self._point_jac(kin, pose.root_pos, low, self.geom_body)[:, :, 2]  # z rows only
            below = low[..., 2] < 0
            rs.append(np.where(below, -low[..., 2], 0.0))
            Js.append(J)
            ws.append(np.where(below, problem.floor_weight, 0.0))
        return np.concatenate(rs, axis=1), np.concatenate(Js, axis=1), np.concatenate(ws, axis=1)

    # -- solve ---------------------------------------------------------------------------
    def solve(self, problem: Problem, init: Pose, iterations: int = 8, keep_best: bool = False) -> Pose:
        """Gauss-Newton from `init`. With `keep_best`, each frame ends at its
        lowest-cost iterate rather than its last: a stiff one-sided floor makes
        the iterates swing across it (pushed up, then pulled down with no floor
        term), and the last of them can be the worse."""
        pose = init.copy()
        pose.joint_pos = np.clip(pose.joint_pos, self.lo, self.hi)
        T, nj = pose.num_frames, self.layout.num_joints
        n = 6 + nj
        prior = problem.prior if problem.prior is not None else pose.joint_pos.copy()
        eye = np.eye(n)
        best, best_cost = (pose.copy(), np.full(T, np.inf)) if keep_best else (None, None)
        for it in range(iterations + (1 if keep_best else 0)):
            kin = self.kinematics(pose)
            r, J, w = self.residuals(problem, pose, kin)
            if keep_best:
                cost = np.sum((w * r) ** 2, axis=1) + problem.prior_weight ** 2 * np.sum((prior - pose.joint_pos) ** 2, axis=1)
                better = cost < best_cost
                best_cost[better] = cost[better]
                best.root_pos[better], best.root_quat[better] = pose.root_pos[better], pose.root_quat[better]
                best.joint_pos[better] = pose.joint_pos[better]
                if it == iterations:
                    return best
            Jw = J * (w * w)[..., None]
            H = np.swapaxes(Jw, 1, 2) @ J + problem.damping * eye
            g = np.einsum("tmn,tm->tn", Jw, r)
            pw = problem.prior_weight ** 2
            H[:, 6:, 6:] += pw * np.eye(nj)
            g[:, 6:] += pw * (prior - pose.joint_pos)
            step = np.linalg.solve(H, g[..., None])[..., 0]
            # Active set: freeze hinges at a bound that the step would push past it.
            q_new = pose.joint_pos + step[:, 6:]
            frozen = ((pose.joint_pos <= self.lo + 1e-9) & (q_new < self.lo)) | \
                     ((pose.joint_pos >= self.hi - 1e-9) & (q_new > self.hi))
            if frozen.any():
                rows = np.nonzero(frozen.any(axis=1))[0]
                Hf, gf = H[rows].copy(), g[rows].copy()
                fz = np.concatenate([np.zeros((len(rows), 6), bool), frozen[rows]], axis=1)
                Hf[fz] = 0.0
                Hf.transpose(0, 2, 1)[fz] = 0.0
                Hf[:, np.arange(n), np.arange(n)] += fz
                gf[fz] = 0.0
                step[rows] = np.linalg.solve(Hf, gf[..., None])[..., 0]
            self._apply(pose, step)
        return pose

    def _apply(self, pose: Pose, step: np.ndarray) -> None:
        pose.root_pos += step[:, :3]
        rot = Rotation.from_rotvec(step[:, 3:6]) * Rotation.from_quat(pose.root_quat[:, [1, 2, 3, 0]])
        pose.root_quat = rot.as_quat()[:, [3, 0, 1, 2]]
        pose.joint_pos = np.clip(pose.joint_pos + step[:, 6:], self.lo, self.hi)
