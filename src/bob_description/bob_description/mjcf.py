"""Write Bob's MJCF (MuJoCo) model from the body specification.

The model holds Bob alone (bodies, hinges, shapes, position actuators, a
standing keyframe); the simulator adds the floor, lights and task markers.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from .geometry import fmt, link_inertials, standing_height
from .spec import BobSpec

# Contact filtering: Bob's geoms (contype 1, conaffinity 0) collide with the floor
# (contype 0, conaffinity 1) but not with each other, as in DeepMimic. Self-collision
# roughly doubles contact work and the reference motions never need it.
BOB_CONTYPE, BOB_CONAFFINITY = 1, 0


def build_mjcf(spec: BobSpec) -> str:
    inertials = link_inertials(spec)
    root = ET.Element("mujoco", model=spec.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "joint", type="hinge", armature=fmt(spec.armature),
                  damping=fmt(spec.damping), limited="true")
    ET.SubElement(default, "geom", contype=str(BOB_CONTYPE), conaffinity=str(BOB_CONAFFINITY),
                  condim="3", friction=fmt(spec.friction), group="1")
    ET.SubElement(default, "position", ctrllimited="true", forcelimited="true")
    asset = ET.SubElement(root, "asset")
    for name, rgba in spec.materials.items():
        ET.SubElement(asset, "material", name=name, rgba=fmt(rgba))

    world = ET.SubElement(root, "worldbody")
    bodies = {}
    for link in spec.links:
        parent = world if link.parent is None else bodies[link.parent]
        pos = (0.0, 0.0, standing_height(spec)) if link.parent is None else link.joint_pos
        body = ET.SubElement(parent, "body", name=link.name, pos=fmt(pos))
        bodies[link.name] = body
        if link.parent is None:
            ET.SubElement(body, "freejoint", name="root")
        inertial = inertials[link.name]
        t = inertial.tensor
        ET.SubElement(body, "inertial", pos=fmt(inertial.com), mass=fmt(inertial.mass),
                      fullinertia=fmt([t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2]], 8))
        for hinge in link.hinges:
            ET.SubElement(body, "joint", name=hinge.name, axis=fmt(hinge.axis), range=fmt(hinge.range, 10))
        for i, shape in enumerate(link.shapes):
            attrs = {"name": f"{link.name}_{i}", "material": link.material}
            if shape.type == "capsule":
                attrs.update(type="capsule", fromto=fmt([*shape.frm, *shape.to]), size=fmt(shape.radius))
            elif shape.type == "sphere":
                attrs.update(type="sphere", pos=fmt(shape.pos), size=fmt(shape.radius))
            else:
                attrs.update(type="box", pos=fmt(shape.pos), size=fmt(shape.half))
            # Mass comes from the explicit inertial; geoms carry none of their own.
            ET.SubElement(body, "geom", mass="0", **attrs)
        ET.SubElement(body, "site", name=link.name, size="0.01", group="5")

    actuator = ET.SubElement(root, "actuator")
    for link in spec.links:
        for hinge in link.hinges:
            # Position servo with implicit damping (kv): stable at the large time steps
            # that training needs, where an explicit PD would need DeepMimic's 1.2 kHz.
            ET.SubElement(actuator, "position", name=hinge.name, joint=hinge.name,
                          kp=fmt(link.pd.kp), kv=fmt(link.pd.kd), ctrlrange=fmt(hinge.range, 10),
                          forcerange=fmt([-link.pd.torque, link.pd.torque]))
    keyframe = ET.SubElement(root, "keyframe")
    n = len(spec.hinges)
    ET.SubElement(keyframe, "key", name="stand",
                  qpos=fmt([0, 0, standing_height(spec), 1, 0, 0, 0] + [0] * n), ctrl=fmt([0] * n))
    ET.indent(root, space="  ")
    header = ("<!-- Generated from bob_description/config/bob.yaml by `./bob description generate`;"
              " do not edit by hand. -->\n")
    return header + ET.tostring(root, encoding="unicode") + "\n"
