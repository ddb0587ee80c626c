"""Bob's MuJoCo model and the index maps between it and Bob's canonical order.

Canonical joint order is the spec's (DeepMimic's: chest, neck, right leg, right
arm, left leg, left arm); MuJoCo numbers joints depth-first through the body tree,
which differs. Everything outside this module speaks canonical order and goes
through `BobLayout` to address qpos/qvel.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import mujoco
import numpy as np

from .paths import share_path
from .spec import BobSpec, load_spec


def default_mjcf_path() -> Path:
    return share_path("bob_description", "mjcf", "bob.xml", source_root=Path(__file__).resolve().parent.parent)


def default_urdf_path() -> Path:
    return default_mjcf_path().parent.parent / "urdf" / "bob.urdf"


@dataclass(frozen=True)
class BobLayout:
    """Where Bob's canonical joints and bodies live in a compiled MuJoCo model."""
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    qpos_idx: np.ndarray       # (J,) qpos address of each canonical hinge
    qvel_idx: np.ndarray       # (J,) dof address
    actuator_idx: np.ndarray   # (J,) actuator driving each canonical hinge
    body_ids: np.ndarray       # (B,) MuJoCo body id of each canonical body
    root_qpos: int             # address of the free joint's 7 qpos (pos, quat wxyz)
    root_qvel: int             # address of its 6 dofs (lin vel world, ang vel local)
    joint_range: np.ndarray    # (J, 2) rad
    foot_body_ids: np.ndarray  # bodies allowed to touch the floor
    bob_geom_ids: np.ndarray   # every geom of Bob's

    @classmethod
    def of(cls, model: mujoco.MjModel, spec: BobSpec) -> "BobLayout":
        joints = spec.joint_names
        jids = [model.joint(name).id for name in joints]
        acts = [model.actuator(name).id for name in joints]
        bodies = spec.link_names
        bids = np.array([model.body(name).id for name in bodies])
        root = model.joint("root").id
        geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] in set(bids.tolist())])
        feet = np.array([model.body(n).id for n in bodies if n.endswith("_foot")])
        return cls(joint_names=tuple(joints), body_names=tuple(bodies),
                   qpos_idx=model.jnt_qposadr[jids].copy(), qvel_idx=model.jnt_dofadr[jids].copy(),
                   actuator_idx=np.array(acts), body_ids=bids,
                   root_qpos=int(model.jnt_qposadr[root]), root_qvel=int(model.jnt_dofadr[root]),
                   joint_range=model.jnt_range[jids].copy(), foot_body_ids=feet, bob_geom_ids=geoms)

    @property
    def num_joints(self) -> int:
        return len(self.joint_names)


@lru_cache(maxsize=4)
def _load(path: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(path)


def load_bob(mjcf: Optional[Path] = None, spec: Optional[BobSpec] = None) -> tuple[mujoco.MjModel, BobLayout, BobSpec]:
    """Bob alone (no floor): for kinematics in retargeting and analysis."""
    spec = spec or load_spec()
    model = _load(str(mjcf or default_mjcf_path()))
    return model, BobLayout.of(model, spec), spec


def lowest_points(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: np.ndarray) -> np.ndarray:
    """World height of the lowest point of each geom (sphere, capsule, box) after kinematics."""
    z = data.geom_xpos[geom_ids, 2]
    size = model.geom_size[geom_ids]
    rot_z = data.geom_xmat[geom_ids].reshape(-1, 3, 3)[:, 2, :]     # world z of each local axis
    kind = model.geom_type[geom_ids]
    out = z.copy()
    sphere = kind == mujoco.mjtGeom.mjGEOM_SPHERE
    capsule = kind == mujoco.mjtGeom.mjGEOM_CAPSULE
    box = kind == mujoco.mjtGeom.mjGEOM_BOX
    out[sphere] -= size[sphere, 0]
    out[capsule] -= np.abs(rot_z[capsule, 2]) * size[capsule, 1] + size[capsule, 0]
    out[box] -= (np.abs(rot_z[box]) * size[box]).sum(axis=1)
    return out
