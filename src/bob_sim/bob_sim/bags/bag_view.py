"""Draw a recorded run the way RViz would, from the bag alone.

Reads /robot_description (the URDF), /tf and /markers from a bag, not the
simulator's state: every URDF link's visual shapes are placed at the pose its TF
chain gives (RViz's RobotModel display), the reference ghost from the frames
under `reference/` (a second RobotModel with a TF prefix), and the markers
(RViz's MarkerArray display). MuJoCo's offscreen renderer draws the scene, so
the RViz-facing contract is checked on machines without RViz.

    ./bob view BAG [-o OUT_DIR] [--fps 30]
writes OUT_DIR/run.mp4, OUT_DIR/frames.png (a contact sheet) and OUT_DIR/last.png.

    ./bob view BAG --live [--port 8080]
serves the same frames in the live viewer's page instead (bob_viewer.playback), with a
time slider. Either reads sqlite3 and MCAP bags.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from bob_description.kinematics import parse_urdf

from ..nodes import topics
from .bag import read_bag

MARKER_SLOTS = 8                # of each shape drawn
CYLINDER = 3                    # visualization_msgs/Marker CYLINDER: a navigate goal's disc
GHOST_RGBA = (0.95, 0.85, 0.3, 0.3)


@dataclass
class Visual:
    link: str
    kind: str               # sphere | cylinder | box
    size: tuple             # mujoco size
    origin: np.ndarray      # 4x4 in the link frame
    rgba: tuple


def _rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def urdf_visuals(urdf: str) -> list[Visual]:
    """Every link's visual shapes, read with urdf_parser_py (what ROS tools use)."""
    from urdf_parser_py import urdf as U
    robot = parse_urdf(urdf)
    colors = {m.name: tuple(float(v) for v in m.color.rgba) for m in robot.materials
              if m.color is not None}
    out = []
    for link in robot.links:
        for vis in link.visuals:
            o = vis.origin
            mat = np.eye(4)
            if o is not None:
                mat[:3, 3] = o.xyz if o.xyz is not None else (0.0, 0.0, 0.0)
                mat[:3, :3] = _rpy_matrix(*(o.rpy if o.rpy is not None else (0.0, 0.0, 0.0)))
            geom = vis.geometry
            if isinstance(geom, U.Sphere):
                kind, size = "sphere", (float(geom.radius), 0, 0)
            elif isinstance(geom, U.Cylinder):
                kind, size = "cylinder", (float(geom.radius), float(geom.length) / 2, 0)
            elif isinstance(geom, U.Box):
                kind, size = "box", tuple(float(v) / 2 for v in geom.size)
            else:
                continue    # meshes: Bob has none
            m = vis.material
            rgba = (0.7, 0.7, 0.7, 1)
            if m is not None:
                rgba = tuple(float(v) for v in m.color.rgba) if m.color is not None else colors.get(m.name, rgba)
            out.append(Visual(link.name, kind, size, mat, rgba))
    return out


def _quat(mat3: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, mat3.reshape(-1))
    return q


class SceneBuilder:
    """A MuJoCo scene with one mocap body per drawn visual and marker slot."""

    def __init__(self, visuals: list[Visual], ghost: bool, width: int, height: int):
        spec = mujoco.MjSpec()
        spec.visual.global_.offwidth, spec.visual.global_.offheight = width, height
        tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                               builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                               rgb1=[0.82, 0.84, 0.86], rgb2=[0.72, 0.74, 0.77])
        mat = spec.add_material(name="floor", texrepeat=[1, 1], texuniform=True)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[60, 60, 0.1], material="floor")
        spec.worldbody.add_light(pos=[0, 0, 6], dir=[0.2, 0.3, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                                 diffuse=[0.6, 0.6, 0.6], castshadow=0)
        spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
        spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
        sky = spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                               builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=256, height=256,
                               rgb1=[0.85, 0.9, 0.97], rgb2=[0.55, 0.65, 0.8])
        del sky
        kinds = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
                 "box": mujoco.mjtGeom.mjGEOM_BOX}
        self.slots: list[tuple[str, Visual]] = []
        for prefix in ([""] + ([topics.REFERENCE_PREFIX] if ghost else [])):
            for v in visuals:
                body = spec.worldbody.add_body(mocap=True, pos=[0, 0, -5])
                rgba = v.rgba if not prefix else GHOST_RGBA
                body.add_geom(type=kinds[v.kind], size=list(v.size), rgba=list(rgba), contype=0, conaffinity=0)
                self.slots.append((prefix, v))
        self.marker_slot0 = len(self.slots)
        # Marker slots: spheres (targets, hits), then cylinders (a navigate goal: a disc on the floor).
        for kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            for _ in range(MARKER_SLOTS):
                body = spec.worldbody.add_body(mocap=True, pos=[0, 0, -5])
                body.add_geom(type=kind, size=[0.1, 0.01, 0], rgba=[1, 0, 0, 0.6], contype=0, conaffinity=0)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.marker_geoms = list(range(self.model.ngeom - 2 * MARKER_SLOTS, self.model.ngeom))

    def place(self, link_poses: dict[str, np.ndarray], markers: dict) -> None:
        d = self.data
        for i, (prefix, v) in enumerate(self.slots):
            pose = link_poses.get(prefix + v.link)
            if pose is None:
                d.mocap_pos[i] = (0, 0, -5)      # no TF for this link: RViz would not draw it either
                continue
            m = pose @ v.origin
            d.mocap_pos[i], d.mocap_quat[i] = m[:3, 3], _quat(m[:3, :3])
        # RViz's shapes: a CYLINDER marker (type 3) is a cylinder (x, y: diameters, z: height),
        # anything else drawn as a sphere of diameter scale.x.
        cylinders = [mk for mk in markers.values() if mk.type == CYLINDER][:MARKER_SLOTS]
        spheres = [mk for mk in markers.values() if mk.type != CYLINDER][:MARKER_SLOTS]
        for offset, live in ((0, spheres), (MARKER_SLOTS, cylinders)):
            for j in range(MARKER_SLOTS):
                slot, geom = self.marker_slot0 + offset + j, self.marker_geoms[offset + j]
                if j < len(live):
                    mk = live[j]
                    d.mocap_pos[slot] = (mk.pose.position.x, mk.pose.position.y, mk.pose.position.z)
                    self.model.geom_size[geom, 0] = max(mk.scale.x / 2, 1e-3)
                    if offset:
                        self.model.geom_size[geom, 1] = max(mk.scale.z / 2, 1e-3)
                    self.model.geom_rgba[geom] = (mk.color.r, mk.color.g, mk.color.b, mk.color.a)
                else:
                    d.mocap_pos[slot] = (0, 0, -5)
        mujoco.mj_kinematics(self.model, d)


def _tf_matrix(tr) -> np.ndarray:
    m = np.eye(4)
    t, r = tr.transform.translation, tr.transform.rotation
    m[:3, 3] = (t.x, t.y, t.z)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.array([r.w, r.x, r.y, r.z]))
    m[:3, :3] = rot.reshape(3, 3)
    return m


def _compose(edges: dict[str, tuple[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """World poses of every frame reachable from 'world' through the TF edges."""
    poses = {"world": np.eye(4)}

    def resolve(frame, depth=0):
        if frame in poses:
            return poses[frame]
        if frame not in edges or depth > 64:
            return None
        parent, mat = edges[frame]
        p = resolve(parent, depth + 1)
        if p is None:
            return None
        poses[frame] = p @ mat
        return poses[frame]

    for frame in edges:
        resolve(frame)
    return poses


def _stamp(msg) -> float:
    return msg.sec + msg.nanosec * 1e-9


def drop_absent_ghost(latest: dict, transforms) -> None:
    """Forget the ghost's frames (prefix `reference/`) in `latest` (child frame -> its
    transform) when a /tf message of Bob's links comes without them: the simulator sends
    both in one message a step, and none of the ghost's while the running skill follows
    no clip (a prior policy), so its last pose is not drawn or measured against then."""
    names = [tr.child_frame_id for tr in transforms]
    if "pelvis" in names and not any(n.startswith(topics.REFERENCE_PREFIX) for n in names):
        for key in [k for k in latest if k.startswith(topics.REFERENCE_PREFIX)]:
            del latest[key]


def update_markers(markers: dict, msg) -> None:
    """Apply a MarkerArray to the markers shown, keyed by (ns, id), as RViz does:
    ADD (and MODIFY) puts one, DELETE takes one away, DELETEALL every one."""
    for mk in msg.markers:
        key = (mk.ns, mk.id)
        if mk.action == 0:
            markers[key] = mk
        elif mk.action == 3:
            markers.clear()
        else:
            markers.pop(key, None)


def bag_frames(bag: Path, fps: float = 30.0) -> tuple[str, list[tuple[float, dict, dict]]]:
    """Bob's URDF and the frames to draw, `fps` a simulated second, from the bag's
    /robot_description, /tf and /markers: (sim time, world pose of every TF frame,
    the markers shown then)."""
    description, frames = None, []
    edges: dict[str, tuple[str, np.ndarray]] = {}
    markers: dict = {}
    next_t = None
    for topic, _type, _t, msg in read_bag(bag, [topics.ROBOT_DESCRIPTION.name, topics.TF.name, topics.MARKERS.name]):
        if topic == topics.ROBOT_DESCRIPTION.name:
            description = msg.data
        elif topic == topics.MARKERS.name:
            update_markers(markers, msg)
        else:
            if not msg.transforms:
                continue
            for tr in msg.transforms:
                edges[tr.child_frame_id] = (tr.header.frame_id, _tf_matrix(tr))
            drop_absent_ghost(edges, msg.transforms)
            t = _stamp(msg.transforms[0].header.stamp)
            if next_t is None or t >= next_t - 1e-9:
                frames.append((t, _compose(edges), dict(markers)))
                next_t = (t if next_t is None else next_t) + 1.0 / fps
    if description is None:
        raise ValueError(f"{bag}: no {topics.ROBOT_DESCRIPTION.name} message; cannot draw Bob")
    if not frames:
        raise ValueError(f"{bag}: no {topics.TF.name} messages; nothing to draw")
    return description, frames


def render_bag(bag: Path, out: Path, fps: float = 30.0, width: int = 640, height: int = 480,
               sheet_frames: int = 6) -> dict[str, Path]:
    import imageio.v2 as imageio

    description, frames = bag_frames(bag, fps)

    ghost = any(k.startswith(topics.REFERENCE_PREFIX) for k in frames[-1][1])
    scene = SceneBuilder(urdf_visuals(description), ghost, width, height)
    renderer = mujoco.Renderer(scene.model, height, width)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance, camera.azimuth, camera.elevation = 4.0, 135.0, -15.0
    out.mkdir(parents=True, exist_ok=True)
    images = []
    look, view = None, np.array([camera.distance, camera.elevation])
    for t, poses, mks in frames:
        root = poses.get("pelvis")
        target, wanted = framing(root[:3, 3] if root is not None else np.zeros(3), mks)
        # Follow Bob smoothly, as RViz's orbit camera would if one dragged it along.
        look = target.copy() if look is None else 0.9 * look + 0.1 * target
        view = 0.8 * view + 0.2 * np.asarray(wanted)
        camera.lookat[:] = (look[0], look[1], 0.9)
        camera.distance, camera.elevation = view
        scene.place(poses, mks)
        renderer.update_scene(scene.data, camera)
        images.append(renderer.render().copy())
    renderer.close()
    paths = {"video": out / "run.mp4", "sheet": out / "frames.png", "last": out / "last.png"}
    imageio.mimwrite(paths["video"], images, fps=fps, macro_block_size=1)
    imageio.imwrite(paths["sheet"], contact_sheet(images, sheet_frames))
    imageio.imwrite(paths["last"], images[-1])
    return paths


def framing(bob: np.ndarray, markers: dict, near: float = 4.0, widest: float = 30.0) -> tuple[np.ndarray, tuple]:
    """Where the camera looks, from how far and how steeply: at Bob from `near` m, 15
    degrees down; with a navigate goal (a cylinder marker) shown, at the middle of Bob
    and the goal, far enough back and looking down enough (up to 35 degrees) that both
    are in the picture (up to `widest` m)."""
    goals = [mk for mk in markers.values() if mk.type == CYLINDER]
    if not goals:
        return np.asarray(bob, dtype=float), (near, -15.0)
    g = goals[0].pose.position
    goal = np.array([g.x, g.y, bob[2]])
    gap = float(np.linalg.norm(goal[:2] - bob[:2]))
    return 0.5 * (bob + goal), (min(max(near, 1.3 * gap + 2.5), widest), -15.0 - min(gap, 10.0) * 2.0)


def contact_sheet(images: list[np.ndarray], count: int = 6, columns: int = 3) -> np.ndarray:
    """Evenly spaced frames tiled in rows: the run at a glance."""
    picks = np.linspace(0, len(images) - 1, min(count, len(images))).astype(int)
    tiles = [images[i] for i in picks]
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.concatenate(tiles[r:r + columns], axis=1) for r in range(0, len(tiles), columns)]
    return np.concatenate(rows, axis=0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob view", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bag", type=Path)
    parser.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: beside the bag)")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--live", action="store_true", help="play the bag in the browser (the viewer's page)")
    parser.add_argument("--port", type=int, default=8080, help="--live: the page's HTTP port (the next free if taken)")
    parser.add_argument("--host", default="127.0.0.1", help="--live: the address to serve on (0.0.0.0: every one)")
    args = parser.parse_args(argv)
    if args.live:
        from bob_viewer.playback import serve
        return serve(args.bag, args.host, args.port, args.fps)
    out = args.out or args.bag.parent / "view"
    try:
        paths = render_bag(args.bag, out, args.fps, args.width, args.height)
    except (ValueError, OSError) as exc:
        print(f"bob view: {exc}", file=sys.stderr)
        return 1
    for kind, path in paths.items():
        print(f"{kind:6s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
