"""Write Bob's URDF (ROS, RViz, robot_state_publisher) from the body specification.

URDF allows one joint per link, so each three-hinge joint becomes a chain of three
revolute joints through two massless links named `<joint>_<axis>_link`; the
composition R1 @ R2 @ R3 matches MuJoCo's joint order within one body. URDF has
no capsule that RViz draws, so a capsule is drawn as a cylinder and two spheres.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from .geometry import fmt, link_inertials
from .spec import BobSpec, Shape

# Joint velocity limit written to URDF (rad/s); informational for ROS tools.
VELOCITY_LIMIT = 20.0


def _rpy_from_z_to(direction: np.ndarray) -> tuple[float, float, float]:
    """Roll-pitch-yaw (URDF's fixed-axis XYZ) that turns +Z onto `direction`."""
    d = direction / np.linalg.norm(direction)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0])
    # R = Rz(yaw) @ Ry(pitch) maps z to d; URDF rpy is R = Rz(y) Ry(p) Rx(r).
    return (0.0, pitch, yaw)


def _shape_elements(shape: Shape):
    """(origin xyz, origin rpy, geometry tag, attributes) tuples drawing one shape."""
    if shape.type == "sphere":
        return [(shape.pos, (0, 0, 0), "sphere", {"radius": fmt(shape.radius)})]
    if shape.type == "box":
        return [(shape.pos, (0, 0, 0), "box", {"size": fmt(2 * np.asarray(shape.half))})]
    a, b = np.asarray(shape.frm), np.asarray(shape.to)
    mid, length = (a + b) / 2, float(np.linalg.norm(b - a))
    return [
        (mid, _rpy_from_z_to(b - a), "cylinder", {"radius": fmt(shape.radius), "length": fmt(length)}),
        (a, (0, 0, 0), "sphere", {"radius": fmt(shape.radius)}),
        (b, (0, 0, 0), "sphere", {"radius": fmt(shape.radius)}),
    ]


def build_urdf(spec: BobSpec) -> str:
    inertials = link_inertials(spec)
    robot = ET.Element("robot", name=spec.name)
    for name, rgba in spec.materials.items():
        ET.SubElement(ET.SubElement(robot, "material", name=name), "color", rgba=fmt(rgba))

    for link in spec.links:
        el = ET.SubElement(robot, "link", name=link.name)
        inertial = inertials[link.name]
        t = inertial.tensor
        ine = ET.SubElement(el, "inertial")
        ET.SubElement(ine, "origin", xyz=fmt(inertial.com), rpy="0 0 0")
        ET.SubElement(ine, "mass", value=fmt(inertial.mass))
        ET.SubElement(ine, "inertia", ixx=fmt(t[0, 0], 8), ixy=fmt(t[0, 1], 8), ixz=fmt(t[0, 2], 8),
                      iyy=fmt(t[1, 1], 8), iyz=fmt(t[1, 2], 8), izz=fmt(t[2, 2], 8))
        for kind in ("visual", "collision"):
            for shape in link.shapes:
                for xyz, rpy, tag, attrs in _shape_elements(shape):
                    part = ET.SubElement(el, kind)
                    ET.SubElement(part, "origin", xyz=fmt(xyz), rpy=fmt(rpy))
                    ET.SubElement(ET.SubElement(part, "geometry"), tag, **attrs)
                    if kind == "visual":
                        ET.SubElement(part, "material", name=link.material)

        if link.parent is None:
            continue
        if link.fixed:
            joint = ET.SubElement(robot, "joint", name=link.joint_name, type="fixed")
            ET.SubElement(joint, "origin", xyz=fmt(link.joint_pos), rpy="0 0 0")
            ET.SubElement(joint, "parent", link=link.parent)
            ET.SubElement(joint, "child", link=link.name)
            continue
        parent = link.parent
        for i, hinge in enumerate(link.hinges):
            last = i == len(link.hinges) - 1
            child = link.name if last else f"{hinge.name}_link"
            if not last:
                ET.SubElement(robot, "link", name=child)
            joint = ET.SubElement(robot, "joint", name=hinge.name, type="revolute")
            ET.SubElement(joint, "origin", xyz=fmt(link.joint_pos if i == 0 else (0, 0, 0)), rpy="0 0 0")
            ET.SubElement(joint, "parent", link=parent)
            ET.SubElement(joint, "child", link=child)
            ET.SubElement(joint, "axis", xyz=fmt(hinge.axis))
            ET.SubElement(joint, "limit", lower=fmt(hinge.range[0], 10), upper=fmt(hinge.range[1], 10),
                          effort=fmt(link.pd.torque), velocity=fmt(VELOCITY_LIMIT))
            ET.SubElement(joint, "dynamics", damping=fmt(spec.damping))
            parent = child
    ET.indent(robot, space="  ")
    header = ('<?xml version="1.0"?>\n<!-- Generated from bob_description/config/bob.yaml by '
              '`./bob description generate`; do not edit by hand. The floating base world -> pelvis '
              'is published on /tf by the simulator. -->\n')
    return header + ET.tostring(robot, encoding="unicode") + "\n"
