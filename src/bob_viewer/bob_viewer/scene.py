"""What the page draws, from what RViz reads; ROS-free, shared by the live node and bag playback.

- `robot_batches(urdf)`: Bob's URDF visuals (the ones `./bob view` draws, bob_sim.bags.bag_view)
  grouped by shape: one batch of unit meshes per shape, scaled per instance, so a frame of
  Bob is a few array updates in the page, not one per link.
- `place(batch, poses, prefix)`: where each instance is, from the world poses of the TF
  frames (`prefix` "reference/" for the ghost, RViz's TF prefix); a link without a frame
  is not drawn, as in RViz.
- `TfTree`: the latest transform of every child frame (any publisher, partial trees too),
  composed into world poses when a frame is drawn.
- `marker_shape(marker, poses)`: a visualization_msgs Marker (sphere, cylinder, cube) as a
  pose, scale and colour in the world frame.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from bob_sim.bags.bag_view import _compose, _stamp, _tf_matrix, urdf_visuals

KINDS = ("sphere", "cylinder", "box")
HIDDEN = np.array([0.0, 0.0, -100.0])      # where a link without a TF frame goes (out of sight)
_EYE = np.eye(4)
_MARKER_KINDS = {1: "box", 2: "sphere", 3: "cylinder"}      # visualization_msgs/Marker CUBE, SPHERE, CYLINDER


def unit_mesh(kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a unit shape: a sphere of radius 1, a cylinder of radius 1 and
    length 1 along Z (URDF's and RViz's axis), a cube of side 1; all centred."""
    if kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=1.0, height=1.0, sections=20)
    elif kind == "box":
        mesh = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    else:
        raise ValueError(f"unknown shape {kind!r}; shapes: {KINDS}")
    return np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32)


@dataclass(frozen=True)
class Batch:
    """The visuals of one shape: instance i is link `links[i]`'s visual."""
    kind: str
    links: tuple[str, ...]
    origins: np.ndarray     # (N, 4, 4): the visual in its link's frame
    scales: np.ndarray      # (N, 3): the unit mesh's scale per axis
    colors: np.ndarray      # (N, 3) uint8


def robot_batches(urdf: str) -> list[Batch]:
    """Bob's URDF visuals, one batch per shape (spheres, cylinders, boxes)."""
    try:
        visuals = urdf_visuals(urdf)
    except (ET.ParseError, AttributeError, TypeError, ValueError) as exc:   # not XML or not a URDF (urdf_parser_py)
        raise ValueError(f"the robot description is not a URDF the viewer can read: {exc}") from exc
    if not visuals:
        raise ValueError("the robot description has no visual of a shape the viewer draws (sphere, cylinder, box)")
    batches = []
    for kind in KINDS:
        mine = [v for v in visuals if v.kind == kind]
        if not mine:
            continue
        # bag_view keeps MuJoCo's sizes: a radius, half lengths.
        if kind == "sphere":
            scales = [(v.size[0],) * 3 for v in mine]
        elif kind == "cylinder":
            scales = [(v.size[0], v.size[0], 2 * v.size[1]) for v in mine]
        else:
            scales = [tuple(2 * s for s in v.size) for v in mine]
        batches.append(Batch(kind, tuple(v.link for v in mine), np.stack([v.origin for v in mine]),
                             np.asarray(scales, np.float32),
                             np.asarray([[round(255 * c) for c in v.rgba[:3]] for v in mine], np.uint8)))
    return batches


def wxyz(rotations: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices -> (N, 4) quaternions (w, x, y, z)."""
    q = Rotation.from_matrix(rotations).as_quat()          # x, y, z, w
    return np.roll(q, 1, axis=-1)


def place(batches: list[Batch], poses: dict[str, np.ndarray], prefix: str = "") -> list[tuple[np.ndarray, np.ndarray]]:
    """Per batch, (positions (N, 3), orientations (N, 4) w, x, y, z) of its instances in
    the world; one vectorized pass over every batch."""
    links = [prefix + link for b in batches for link in b.links]
    known = np.array([link in poses for link in links])
    world = np.stack([poses.get(link, _EYE) for link in links]) @ np.concatenate([b.origins for b in batches])
    positions = np.where(known[:, None], world[:, :3, 3], HIDDEN).astype(np.float32)
    orientations = wxyz(world[:, :3, :3]).astype(np.float32)
    out, start = [], 0
    for b in batches:
        end = start + len(b.links)
        out.append((positions[start:end], orientations[start:end]))
        start = end
    return out


def root_link(urdf: str) -> str:
    """The URDF's root link (the one no joint has as its child): what the camera follows."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise ValueError(f"the robot description is not XML: {exc}") from exc
    children = {j.find("child").get("link") for j in root.findall("joint") if j.find("child") is not None}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    if not roots:
        raise ValueError("the robot description has no root link")
    return roots[0]


class TfTree:
    """The transforms a /tf stream has given: the latest per child frame. Taking a
    message costs a dict update per transform; the matrices are made when drawn."""

    def __init__(self):
        self._latest: dict[str, object] = {}
        self.stamp: float | None = None      # sim time of the latest message

    def update(self, transforms) -> None:
        """Take a TFMessage's transforms (rclpy or rosbags messages alike)."""
        for tr in transforms:
            self._latest[tr.child_frame_id] = tr
        if transforms:
            self.stamp = _stamp(transforms[0].header.stamp)

    def poses(self) -> dict[str, np.ndarray]:
        """World pose (4x4) of every frame connected to `world`."""
        return _compose({child: (tr.header.frame_id, _tf_matrix(tr)) for child, tr in self._latest.items()})

    def __len__(self) -> int:
        return len(self._latest)


@dataclass(frozen=True)
class MarkerShape:
    kind: str                   # sphere | cylinder | box
    position: tuple             # world frame
    wxyz: tuple
    scale: tuple                # the unit mesh's scale per axis (the marker's size)
    rgb: tuple                  # 0-255
    opacity: float

    @property
    def look(self) -> tuple:
        """What the mesh looks like: a change needs a new mesh, a move only a new pose."""
        return self.kind, self.scale, self.rgb, self.opacity


def marker_shape(marker, poses: dict[str, np.ndarray]) -> MarkerShape | None:
    """A Marker in the world frame; None for a type not drawn or a frame not known."""
    kind = _MARKER_KINDS.get(int(marker.type))
    frame = marker.header.frame_id or "world"
    if kind is None or frame not in poses:
        return None
    p, q = marker.pose.position, marker.pose.orientation
    local = np.eye(4)
    local[:3, 3] = (p.x, p.y, p.z)
    norm = np.linalg.norm((q.x, q.y, q.z, q.w))
    if norm > 1e-9:
        local[:3, :3] = Rotation.from_quat((q.x, q.y, q.z, q.w)).as_matrix()
    world = poses[frame] @ local
    scale = (float(marker.scale.x), float(marker.scale.y), float(marker.scale.z))
    if kind == "sphere":        # RViz: scale is the diameter per axis
        scale = tuple(s / 2 for s in scale)
    elif kind == "cylinder":    # x, y: diameters; z: height
        scale = (scale[0] / 2, scale[1] / 2, scale[2])
    c = marker.color
    rgb = tuple(int(round(255 * min(max(v, 0.0), 1.0))) for v in (c.r, c.g, c.b))
    return MarkerShape(kind, tuple(float(v) for v in world[:3, 3]), tuple(float(v) for v in wxyz(world[None, :3, :3])[0]),
                       tuple(round(s, 6) for s in scale), rgb, float(min(max(c.a, 0.0), 1.0)))


@dataclass
class Frame:
    """One moment to draw: the sim time, the world pose of every TF frame, the markers shown."""
    t: float
    poses: dict
    markers: dict               # (ns, id) -> Marker
