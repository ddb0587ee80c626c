"""Mass properties and shape helpers shared by the URDF and MJCF writers.

Inertias are computed by MuJoCo itself from Bob's collision shapes (its capsule and
box formulas are well tested), then scaled to each link's specified mass, so the
URDF and the MJCF carry identical, explicit inertial blocks.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .spec import BobSpec, Link, Shape


@dataclass(frozen=True)
class Inertial:
    com: np.ndarray        # (3,) centre of mass in the link frame
    mass: float
    tensor: np.ndarray     # (3, 3) inertia about the COM, link-frame axes


def _add_geom(body, shape: Shape) -> None:
    if shape.type == "capsule":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*shape.frm, *shape.to],
                      size=[shape.radius, 0, 0])
    elif shape.type == "sphere":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=shape.pos, size=[shape.radius, 0, 0])
    else:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=shape.pos, size=shape.half)


def link_inertials(spec: BobSpec) -> dict[str, Inertial]:
    """Inertial of every link: uniform density over its shapes, scaled to its mass."""
    mj = mujoco.MjSpec()
    for link in spec.links:
        body = mj.worldbody.add_body(name=link.name)
        for shape in link.shapes:
            _add_geom(body, shape)
    model = mj.compile()
    out = {}
    for link in spec.links:
        bid = model.body(link.name).id
        scale = link.mass / model.body_mass[bid]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.body_iquat[bid])
        rot = rot.reshape(3, 3)
        tensor = rot @ np.diag(model.body_inertia[bid] * scale) @ rot.T
        out[link.name] = Inertial(com=model.body_ipos[bid].copy(), mass=link.mass,
                                  tensor=0.5 * (tensor + tensor.T))
    return out


def shape_min_z(shape: Shape) -> float:
    """Lowest point of a shape in its link frame (links are axis-aligned at rest)."""
    if shape.type == "capsule":
        return min(shape.frm[2], shape.to[2]) - shape.radius
    if shape.type == "sphere":
        return shape.pos[2] - shape.radius
    return shape.pos[2] - shape.half[2]


def rest_link_positions(spec: BobSpec) -> dict[str, np.ndarray]:
    """Link origins at zero joint angles with the pelvis at the origin."""
    pos: dict[str, np.ndarray] = {}
    for link in spec.links:
        base = pos[link.parent] if link.parent else np.zeros(3)
        pos[link.name] = base + np.asarray(link.joint_pos)
    return pos


def standing_height(spec: BobSpec) -> float:
    """Pelvis height that puts Bob's lowest point (his soles) on the floor at rest."""
    pos = rest_link_positions(spec)
    return -min(pos[link.name][2] + shape_min_z(s) for link in spec.links for s in link.shapes)


def rest_height(spec: BobSpec) -> float:
    """Bob's standing height: soles to the top of his head, at rest."""
    pos = rest_link_positions(spec)
    top = max(pos[link.name][2] + (s.pos[2] + s.radius if s.type == "sphere" else
                                   max(s.frm[2], s.to[2]) + s.radius if s.type == "capsule" else
                                   s.pos[2] + s.half[2])
              for link in spec.links for s in link.shapes)
    return top + standing_height(spec)


def fmt(values, digits: int = 6) -> str:
    """Numbers as an XML attribute: short, exact enough, no '-0'."""
    out = []
    for v in np.atleast_1d(np.asarray(values, dtype=float)):
        s = f"{v:.{digits}g}"
        out.append("0" if s in ("-0", "0") else s)
    return " ".join(out)
