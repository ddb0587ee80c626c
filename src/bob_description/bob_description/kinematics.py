"""Forward kinematics over a URDF: what robot_state_publisher computes.

The simulation node uses it to publish /tf for every URDF link (including the
massless links between hinges) from joint positions, so RViz shows Bob on
machines where robot_state_publisher is not installed. Reads the URDF text
itself (the /robot_description contract), not the body specification, with
urdf_parser_py, the reader ROS's own tools use.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from urdf_parser_py.urdf import URDF


def parse_urdf(urdf_xml: str) -> URDF:
    """The URDF as urdf_parser_py reads it (what ROS tools use), with a clear error.
    The parser reports what it skips (e.g. unknown tags) on stderr, and keeps going."""
    try:
        return URDF.from_xml_string(urdf_xml.encode() if isinstance(urdf_xml, str) else urdf_xml)
    except Exception as exc:   # lxml's XMLSyntaxError, or the parser's own on a missing attribute
        raise ValueError(f"not a readable URDF: {exc}") from exc


def _rot_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def _rot_rpy(rpy) -> np.ndarray:
    r, p, y = rpy
    rx = _rot_axis_angle(np.array([1.0, 0, 0]), r)
    ry = _rot_axis_angle(np.array([0, 1.0, 0]), p)
    rz = _rot_axis_angle(np.array([0, 0, 1.0]), y)
    return rz @ ry @ rx


def _motion(joint: "UrdfJoint", q: float) -> np.ndarray:
    """The joint's own 4x4 motion at position q (identity for fixed joints)."""
    motion = np.eye(4)
    if joint.type in ("revolute", "continuous"):
        motion[:3, :3] = _rot_axis_angle(joint.axis, q)
    elif joint.type == "prismatic":
        motion[:3, 3] = joint.axis * q
    return motion


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray     # (4, 4)
    axis: np.ndarray       # (3,)
    lower: float
    upper: float


class UrdfKinematics:
    """Link poses from a URDF string, a root pose and joint positions."""

    def __init__(self, urdf_xml: str):
        robot = parse_urdf(urdf_xml)
        self.links = [link.name for link in robot.links]
        self.joints: list[UrdfJoint] = []
        for el in robot.joints:
            origin = np.eye(4)
            if el.origin is not None:
                origin[:3, 3] = el.origin.xyz if el.origin.xyz is not None else (0.0, 0.0, 0.0)
                origin[:3, :3] = _rot_rpy(el.origin.rpy if el.origin.rpy is not None else (0.0, 0.0, 0.0))
            axis = np.array(el.axis if el.axis is not None else (1.0, 0.0, 0.0), dtype=float)
            lim = el.limit
            self.joints.append(UrdfJoint(
                name=el.name, type=el.type, parent=el.parent, child=el.child, origin=origin,
                axis=axis / np.linalg.norm(axis),
                lower=float(lim.lower) if lim is not None and lim.lower is not None else float("nan"),
                upper=float(lim.upper) if lim is not None and lim.upper is not None else float("nan")))
        children = {j.child for j in self.joints}
        roots = [name for name in self.links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"URDF must have exactly one root link, found {roots}")
        self.root = roots[0]
        # Joints in an order where every parent pose is known before its children.
        by_parent: dict[str, list[UrdfJoint]] = {}
        for j in self.joints:
            by_parent.setdefault(j.parent, []).append(j)
        self._ordered: list[UrdfJoint] = []
        stack = [self.root]
        while stack:
            name = stack.pop()
            for j in by_parent.get(name, []):
                self._ordered.append(j)
                stack.append(j.child)
        self.movable = [j.name for j in self.joints if j.type in ("revolute", "continuous", "prismatic")]

    @property
    def ordered_joints(self) -> list[UrdfJoint]:
        """Every joint, each parent link's before its children's."""
        return list(self._ordered)

    def link_poses(self, root_pose: np.ndarray, positions: dict[str, float]) -> dict[str, np.ndarray]:
        """4x4 world poses of every link; `root_pose` is the root link's 4x4 pose."""
        poses = {self.root: root_pose}
        for j in self._ordered:
            poses[j.child] = poses[j.parent] @ j.origin @ _motion(j, positions.get(j.name, 0.0))
        return poses

    def joint_transforms(self, positions: dict[str, float]) -> list[tuple[str, str, np.ndarray]]:
        """(parent, child, 4x4 parent->child) for every joint: the /tf edges."""
        out = []
        for j in self._ordered:
            out.append((j.parent, j.child, j.origin @ _motion(j, positions.get(j.name, 0.0))))
        return out
