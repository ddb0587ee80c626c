"""Clean a capture before retargeting: the added T-pose frame, single-frame
glitches, half-turn flips of a segment about its own axis, and (reported only)
Euler flips.

Everything works on rotations, not on Euler channels: a flip of the Euler
angles near gimbal lock (say Z 170 -> -170 with X 90) is the same rotation, so
it is harmless once channels become matrices, and a glitch is a rotation that
jumps away and comes back, whatever the angles say.

Glitch rule, per joint and frame t, for runs of 1 or 2 frames (RUN_RULES): the run
deviates from the slerp between the frames around it by more than
`min_deg` AND by more than `ratio` times the rotation between those frames.
Fast real motion moves the neighbours apart too (a spin kick turns the hips
20 deg a frame at 60 fps, yet each frame stays within a degree or two of its
neighbours' midpoint); a glitch does not. Glitches found are replaced by that
slerp. The shared CMU takes have them in the fingers and toes (16_35 row 86,
143_23 row 449, 88_06 row 13, counting the T-pose as row 0).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from .bvh import BvhMotion

# Runs of one frame (what the shared CMU takes hold) and of two; longer runs
# look like real motion at 30 fps (a landing), so they are left alone. A run of
# two must stand out more: (min_deg, ratio) per run length.
RUN_RULES = {1: (1.0, 1.0), 2: (1.5, 2.0)}
MAX_RUN = max(RUN_RULES)


@dataclass
class CleaningReport:
    tpose_dropped: bool = False
    tpose_distance_deg: float = 0.0
    glitches: list[dict] = field(default_factory=list)    # {joint, row, frames, deg}
    euler_flips: int = 0                                   # channel jumps > 90 deg that were no rotation jump
    position_glitches: list[dict] = field(default_factory=list)
    twist_flips: list[dict] = field(default_factory=list)  # {joint, rows, frames}

    def to_dict(self) -> dict:
        return {"tpose_dropped": self.tpose_dropped, "tpose_distance_deg": round(self.tpose_distance_deg, 1),
                "glitches_repaired": len(self.glitches), "glitches": self.glitches[:50],
                "position_glitches_repaired": len(self.position_glitches),
                "twist_flips_repaired": sum(f["frames"] for f in self.twist_flips), "twist_flips": self.twist_flips,
                "euler_flips_in_source": self.euler_flips}


def mean_rotation(R: np.ndarray) -> np.ndarray:
    """Chordal mean of rotations (T, 3, 3): turns with them from either side
    (mean(A R B) = A mean(R) B), so it means the same in any rig."""
    U, _, Vt = np.linalg.svd(R.sum(axis=0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) between unit quaternions (x, y, z, w), elementwise over leading axes."""
    return 2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0.0, 1.0))


def _local_quats(motion: BvhMotion, joints: np.ndarray) -> np.ndarray:
    L = motion.local_rotations()[:, joints]
    return Rotation.from_matrix(L.reshape(-1, 3, 3)).as_quat().reshape(L.shape[0], len(joints), 4)


def _rotating_joints(motion: BvhMotion) -> np.ndarray:
    return np.array([i for i, j in enumerate(motion.joints) if j.rotation_order], dtype=np.intp)


def pose_distance_deg(motion: BvhMotion, a: int, b: int, joints=None) -> float:
    joints = _rotating_joints(motion) if joints is None else np.asarray(joints)
    q = _local_quats(motion.with_channels(motion.channels[[a, b]]), joints)
    return float(np.degrees(_angle(q[0], q[1]).mean()))


def detect_tpose(motion: BvhMotion, joints=None) -> tuple[bool, float]:
    """Is frame 0 an added T-pose? It is when it stands far from frame 1 (mean
    joint rotation > 15 deg) while frames 1..10 stay close to each other."""
    if motion.num_frames < 4:
        return False, 0.0
    d01 = pose_distance_deg(motion, 0, 1, joints)
    steps = [pose_distance_deg(motion, i, i + 1, joints) for i in range(1, min(10, motion.num_frames - 1))]
    typical = float(np.median(steps)) if steps else 0.0
    return bool(d01 > 15.0 and d01 > 8 * max(typical, 0.2)), d01


def _euler_channels(motion: BvhMotion, j: int, quat_xyzw: np.ndarray) -> np.ndarray:
    """A joint's rotation channels (file order, degrees) for given rotations."""
    order = motion.joints[j].rotation_order
    return Rotation.from_quat(quat_xyzw).as_euler(order.upper(), degrees=True)


def find_glitches(q: np.ndarray, fps: float, min_deg: float = 10.0, ratio: float = 1.0):
    """(frame start, run length, joint column, deviation deg) of glitch runs in (F, J, 4) quats."""
    found = []
    n = q.shape[0]
    flagged = np.zeros(q.shape[:2], dtype=bool)
    for run in range(1, MAX_RUN + 1):
        if n < run + 2:
            break
        before, after = q[:n - run - 1], q[run + 1:]
        nb = _angle(before, after)                                  # (n-run-1, J)
        worst = np.zeros_like(nb)
        for k in range(run):                                        # frames inside the run
            frac = (k + 1) / (run + 1)
            sign = np.where(np.sum(before * after, -1, keepdims=True) < 0, -1.0, 1.0)
            # Normalised lerp is close enough to slerp for the small spans involved.
            mid = (1 - frac) * before + frac * sign * after
            mid /= np.linalg.norm(mid, axis=-1, keepdims=True)
            worst = np.maximum(worst, _angle(mid, q[1 + k:n - run + k]))
        deg_scale, run_ratio = RUN_RULES[run]
        hit = (worst > np.radians(min_deg * deg_scale)) & (worst > ratio * run_ratio * nb)
        for t0, j in zip(*np.nonzero(hit)):
            start = int(t0) + 1
            if flagged[start:start + run, j].any():
                continue
            flagged[start:start + run, j] = True
            found.append((start, run, int(j), float(np.degrees(worst[t0, j]))))
    return found


def repair_twist_flips(motion: BvhMotion, ch: np.ndarray, axes: dict[int, np.ndarray],
                       report: CleaningReport, offset: int) -> None:
    """Undo half-turn flips of a segment about its own long axis.

    A solver can turn a foot 180 deg about its ankle->toe line (CMU 88_01's left
    foot from row 77 on: sole up, toes still where they were); the joint positions
    hardly change, but the rotation says a flipped foot, which no ankle can make.
    Where turning the segment back by a half turn about that axis (`axes`: in the
    joint's own frame) brings its local rotation at least 60 deg closer to the
    take's mean local rotation (and within 90 of it), the turn is applied, and
    its children are given the inverse turn so that they keep their world
    rotations. The mean, not the zero rotation, is the reference: a rig's zero
    pose need not be a rest pose, and the unflipped frames are the majority.
    """
    if not axes:
        return
    L = motion.with_channels(ch).local_rotations()
    for j, axis in axes.items():
        T = Rotation.from_rotvec(np.pi * axis / np.linalg.norm(axis)).as_matrix()
        ref = mean_rotation(L[:, j]).T
        ang = Rotation.from_matrix(ref @ L[:, j]).magnitude()
        flipped = Rotation.from_matrix(ref @ L[:, j] @ T).magnitude()
        bad = (flipped < ang - np.radians(60)) & (flipped < np.radians(90))
        if not bad.any():
            continue
        rows = np.nonzero(bad)[0]
        joint = motion.joints[j]
        cols = [joint.channel_start + k for k, c in enumerate(joint.channels) if c.endswith("rotation")]
        if len(cols) != 3:
            continue
        ch[rows[:, None], cols] = Rotation.from_matrix(L[rows, j] @ T).as_euler(joint.rotation_order.upper(), degrees=True)
        for c in motion.children(j):
            child = motion.joints[c]
            ccols = [child.channel_start + k for k, n in enumerate(child.channels) if n.endswith("rotation")]
            if len(ccols) == 3:
                ch[rows[:, None], ccols] = Rotation.from_matrix(T.T @ L[rows, c]).as_euler(
                    child.rotation_order.upper(), degrees=True)
        report.twist_flips.append({"joint": joint.name, "first_row": int(rows[0] + offset),
                                   "last_row": int(rows[-1] + offset), "frames": int(len(rows))})


def clean(motion: BvhMotion, tpose="auto", joints=None, min_deg: float = 10.0,
          twist_axes: dict[int, np.ndarray] | None = None, glitches: bool = True) -> tuple[BvhMotion, CleaningReport]:
    """Drop an added T-pose frame, undo twist flips (`twist_axes`: joint -> long
    axis in its own frame) and repair glitches; returns a new motion and what was done."""
    report = CleaningReport()
    rot_joints = _rotating_joints(motion)
    is_tpose, report.tpose_distance_deg = detect_tpose(motion, joints)
    if tpose is True or (tpose == "auto" and is_tpose):
        if motion.num_frames < 3:
            return motion, report
        motion = motion.with_channels(motion.channels[1:])
        report.tpose_dropped = True
    offset = 1 if report.tpose_dropped else 0          # rows are reported as in the file
    ch = motion.channels.copy()
    repair_twist_flips(motion, ch, twist_axes or {}, report, offset)
    if report.twist_flips:
        motion = motion.with_channels(ch)
    # A few passes: a run of alternating spikes (16_35 rows 84-87 in a finger)
    # is repaired from neighbours that were glitches themselves on the first pass.
    for _ in range(3 if glitches else 0):
        q = _local_quats(motion.with_channels(ch), rot_joints)
        found = find_glitches(q, motion.fps, min_deg=min_deg)
        if not found:
            break
        for start, run, col, deg in found:
            j = int(rot_joints[col])
            joint = motion.joints[j]
            times = [start - 1, start + run]
            slerp = Slerp(times, Rotation.from_quat(q[times, col]))
            fixed = slerp(np.arange(start, start + run)).as_quat()
            cols = [joint.channel_start + k for k, c in enumerate(joint.channels) if c.endswith("rotation")]
            ch[start:start + run, cols] = _euler_channels(motion, j, fixed)
            report.glitches.append({"joint": joint.name, "row": start + offset, "frames": run, "deg": round(deg, 1)})
    q = _local_quats(motion, rot_joints)
    # Root (and any) position channels: a jump away and back of > 5 cm-equivalent
    # would need more than fps-scaled acceleration; repaired the same way.
    for j, joint in enumerate(motion.joints):
        cols = [joint.channel_start + k for k, c in enumerate(joint.channels) if c.endswith("position")]
        if len(cols) != 3 or motion.num_frames < 3:
            continue
        p = ch[:, cols]
        mid = 0.5 * (p[:-2] + p[2:])
        dev = np.linalg.norm(p[1:-1] - mid, axis=1)
        span = np.linalg.norm(p[2:] - p[:-2], axis=1)
        scale = np.median(np.linalg.norm(np.diff(p, axis=0), axis=1)) + 1e-9
        for t in np.nonzero((dev > 20 * scale) & (dev > span))[0]:
            ch[t + 1, cols] = mid[t]
            report.position_glitches.append({"joint": joint.name, "row": int(t + 1 + offset)})
    # Euler flips: a channel jumping > 90 deg while the rotation barely moves.
    raw = motion.channels
    for col, j in enumerate(rot_joints):
        joint = motion.joints[j]
        cols = [joint.channel_start + k for k, c in enumerate(joint.channels) if c.endswith("rotation")]
        jumps = np.abs(np.diff(raw[:, cols], axis=0)).max(axis=1) > 90.0
        if jumps.any():
            small = _angle(q[:-1, col], q[1:, col]) < np.radians(30.0)
            report.euler_flips += int(np.sum(jumps & small))
    return motion.with_channels(ch), report
