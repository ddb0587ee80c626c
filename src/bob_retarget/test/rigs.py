"""Re-express a BVH take in another rig, for the metamorphic tests: the same
motion (every joint's world position, and its world rotation up to the rig's
constant rest rotation) written as a different file.

A rig change is a rest rotation Q_j per joint (joint j's new frame is its old
frame turned by Q_j), a world rotation A of the file's axes, a unit scale s,
rotation channel orders, and position channels on every joint. The new file's
local rotations and translations are

    L'_j = Q_p^T L_j Q_j        (root: A L_root Q_root)
    t'_j = s Q_p^T t_j          (root: s A t_root; End Sites: s Q_j^T e_j)

so global rotations become A G_j Q_j and positions s A p_j: the rest rotations
are compensated in the motion, as a rig whose zero pose is not a T-pose has them.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bob_retarget.pipeline.bvh import BvhMotion, parse_bvh

ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def _fmt(values) -> str:
    return " ".join(f"{v:.10g}" for v in values)


def reexpress(motion: BvhMotion, name: str = "rig.bvh", **rig) -> BvhMotion:
    """The take as another rig's file (`rig_text`), parsed as a user's file would be."""
    return parse_bvh(rig_text(motion, **rig), source=name)


def rig_text(motion: BvhMotion, rest: dict[int, np.ndarray] | None = None, world: np.ndarray | None = None,
             scale: float = 1.0, orders: dict[int, str] | None = None, six: bool = False) -> str:
    """BVH text of the take as another rig: `rest` rotations per joint index,
    `world` rotation, unit `scale`, rotation channel `orders`; `six`: 3 position +
    3 rotation channels on every joint, with OFFSETs of zero, so only the channels
    carry the bones."""
    rest, orders = rest or {}, orders or {}
    A = np.eye(3) if world is None else np.asarray(world)
    eye = np.eye(3)
    L = motion.local_rotations()
    T = motion.local_translations()
    lines, cols = ["HIERARCHY"], []

    def write(j: int, depth: int) -> None:
        joint = motion.joints[j]
        Q = rest.get(j, eye)
        Qp = A.T if joint.parent < 0 else rest.get(joint.parent, eye)   # a root's parent frame: the world, turned
        Lj = Qp.T @ L[:, j] @ Q
        tj = scale * np.einsum("ij,tj->ti", Qp.T, T[:, j])
        order = orders.get(j, joint.rotation_order or "ZYX")
        moving = joint.parent < 0 or six or joint.has_position_channels
        ch = (["Xposition", "Yposition", "Zposition"] if moving else []) + [f"{a}rotation" for a in order]
        angles = Rotation.from_matrix(Lj).as_euler(order.upper(), degrees=True)
        cols.append(np.concatenate([tj, angles], axis=1) if moving else angles)
        offset = np.zeros(3) if (six and joint.parent >= 0) else tj[0]
        pad = "  " * depth
        lines.extend([f"{pad}{'ROOT' if joint.parent < 0 else 'JOINT'} {joint.name}", f"{pad}{{",
                      f"{pad}  OFFSET {_fmt(offset)}", f"{pad}  CHANNELS {len(ch)} {' '.join(ch)}"])
        for c in motion.children(j):
            write(c, depth + 1)
        if joint.end_site is not None:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {_fmt(scale * Q.T @ joint.end_site)}",
                          f"{pad}  }}"])
        lines.append(f"{pad}}}")

    for j, joint in enumerate(motion.joints):
        if joint.parent < 0:
            write(j, 0)
    lines += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {motion.frame_time:.10g}"]
    lines += [_fmt(row) for row in np.concatenate(cols, axis=1)]
    return "\n".join(lines) + "\n"


# -- rests ----------------------------------------------------------------------------------
def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    axis, c = np.cross(a, b), float(a @ b)
    s = np.linalg.norm(axis)
    if s < 1e-9:
        return np.eye(3) if c > 0 else Rotation.from_rotvec([0, 0, np.pi]).as_matrix()
    return Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix()


def bones_along_x(motion: BvhMotion, twist_deg: float = 35.0) -> dict[int, np.ndarray]:
    """Rest rotations that put every joint's first real child (or its End Site)
    along its local +X, each turned a further `twist_deg` x index about it: the
    zero pose becomes a straight line."""
    offsets = motion.median_translations()
    out = {}
    for j, joint in enumerate(motion.joints):
        kids = [c for c in motion.children(j) if np.linalg.norm(offsets[c]) > 1e-6]
        bone = offsets[kids[0]] if kids else joint.end_site
        if bone is None or np.linalg.norm(bone) < 1e-6:
            continue
        out[j] = _swing(np.array([1.0, 0, 0]), bone) @ Rotation.from_rotvec([np.radians(twist_deg * j), 0, 0]).as_matrix()
    return out


def random_rests(motion: BvhMotion, seed: int) -> dict[int, np.ndarray]:
    """A uniformly random rest rotation per joint."""
    R = Rotation.random(motion.num_joints, random_state=seed).as_matrix()
    return {j: R[j] for j in range(motion.num_joints)}


def a_pose(motion: BvhMotion, arms: dict[str, str], forward: np.ndarray, up: np.ndarray,
           deg: float = 45.0) -> dict[int, np.ndarray]:
    """Rest rotations that lower both arms `deg` from a T-pose at zero: each arm's
    subtree turned about the rig's forward axis (`arms`: side -> upper arm joint)."""
    rest_pos = motion.rest_pose_positions()
    out = {}
    for side, joint in arms.items():
        j = motion.joint_index(joint)
        bone = rest_pos[motion.children(j)[0]] - rest_pos[j]
        R = next(R for R in (Rotation.from_rotvec(s * np.radians(deg) * forward).as_matrix() for s in (1, -1))
                 if (R.T @ bone) @ up < 0)             # the new zero pose's arm points down
        stack = [j]
        while stack:
            k = stack.pop()
            out[k] = R
            stack.extend(motion.children(k))
    return out


def random_orders(motion: BvhMotion, seed: int) -> dict[int, str]:
    rng = np.random.default_rng(seed)
    return {j: ORDERS[int(rng.integers(len(ORDERS)))] for j in range(motion.num_joints)}


def turn_up(from_axis: str) -> np.ndarray:
    """A world rotation taking a Y-up file to Z-up ("y"), or a Z-up file to Y-up ("z")."""
    quarter = np.radians(90.0) * (1 if from_axis == "y" else -1)
    return Rotation.from_rotvec([quarter, 0, 0]).as_matrix()


# -- nonsense -------------------------------------------------------------------------------
def turned_legs(motion: BvhMotion, deg: float = 90.0, frames: int = 241) -> BvhMotion:
    """A CMU take with both thighs turned `deg` about their own bones (a broken hip
    channel): Bob's hips turn 60 deg at most, so his knees cannot bend where the
    source's do, and the quality gate refuses the clip."""
    motion = motion.with_channels(motion.channels[:frames])
    ch = motion.channels.copy()
    L = motion.local_rotations()
    for joint, child, sign in (("RightUpLeg", "RightLeg", 1), ("LeftUpLeg", "LeftLeg", -1)):
        j, c = motion.joint(joint), motion.joint(child)
        turn = Rotation.from_rotvec(np.radians(sign * deg) * c.offset / np.linalg.norm(c.offset))
        cols = [j.channel_start + k for k, n in enumerate(j.channels) if n.endswith("rotation")]
        ch[:, cols] = (Rotation.from_matrix(L[:, motion.joint_index(joint)]) * turn).as_euler(
            j.rotation_order.upper(), degrees=True)
    return motion.with_channels(ch)
