"""BVH (Biovision Hierarchy) motion-capture reader: strict, vectorised, ROS-free.

    >>> motion = read_bvh("walk.bvh")
    >>> motion.num_frames, motion.fps, motion.joint_names[:2]
    (344, 120.00048000192001, ('Hips', 'LHipJoint'))
    >>> pose = motion.forward_kinematics()        # (frames, joints, 3) / (frames, joints, 3, 3)
    >>> pose.positions[:, motion.joint_index("Head"), 1]

What this module does: it reads the file faithfully (raw channel values
unchanged, joints in file order, End Site offsets kept on their parent joint)
and gives bulk numpy helpers for local rotations, local translations, forward
kinematics and the rest pose. What it does NOT do: units, up-axis, T-pose frame
detection, glitch cleaning, retargeting. Those belong to later stages, which
get everything they need from `BvhMotion`.

Conventions
-----------
* Angles in the file are degrees. Each joint's rotation channels are composed
  in the order they are listed (intrinsic rotations, column vectors):
  ``CHANNELS 3 Zrotation Xrotation Yrotation`` gives ``R = Rz @ Rx @ Ry``,
  the same as ``scipy.spatial.transform.Rotation.from_euler("ZXY", ...)``.
  Any order and any subset of the three rotation channels is allowed.
* Local transform of a joint: ``x_parent = R_local @ x_local + t_local``, where
  ``t_local`` is the joint's OFFSET, except that each position channel present
  (``Xposition`` ...) *replaces* the matching offset component. That is how
  the data here is written (MASS root: OFFSET -32.6 102.1 -114.7, first
  frame's position channels -30.5 104.5 -237.4, so they are absolute), and it
  applies to any joint, not only the root (6-channel child joints exist).
* Global: ``R_j = R_parent @ R_local_j`` and ``p_j = p_parent + R_parent @ t_j``.
* Several ROOT hierarchies in one file are accepted (parent -1 for each).
* Keywords and channel names are matched case-insensitively. Channel names are
  stored in canonical spelling (``Xposition`` ... ``Zrotation``). Joint names
  may contain spaces (3ds Max Biped: ``JOINT Bip01 L Thigh``). Braces may sit
  on the keyword's line. CRLF, LF and mixed line endings are all read.

Errors
------
Every problem in the file raises `BvhError` (a `ValueError`). Its message
reads ``"<file>, line <n>: <what>"`` and names the joint where relevant.
Nothing half-read is ever returned. I/O errors (missing file) stay `OSError`.

Why not a library (measured 2026-12, Python 3.11, numpy 2.4, 2-core machine)
--------------------------------------------------------------------------
``bvhio`` 1.5.4 (PyPI) was tried in a scratch venv on the 17 shared files.
It reads all of them, but it was turned down because:

* it is slow: ``readAsBvh`` takes 523 ms on the 2,752-frame
  ``cmu_hop_turnaround_01_01.bvh`` (``readAsHierarchy``: 3.8 s), against a
  0.3 s budget. It builds one glm Pose object per joint per frame and keeps
  no raw channel matrix;
* it hangs on a truncated file: ``parseLine`` loops on ``readline()`` returning
  ``''`` forever (killed by ``timeout 10``);
* it accepts broken data without a word: an unknown channel ``Wrotation``,
  an extra value on a frame line, ``nan`` in a frame. A frame line with too
  few values gives a bare ``IndexError``;
* the line numbers it reports are wrong (an error on line 31 is reported as
  line 3, because nested parsers do not pass the line counter back);
* a joint without an End Site gets the made-up offset (0, 1, 0), which you
  cannot tell apart from a real one.

This reader parses the hierarchy (a few hundred lines) in plain Python, then
reads the whole MOTION block in one ``numpy.loadtxt`` call (C parser) and
checks its shape and finiteness as arrays. Only when that fast path fails does
a line-by-line pass run, to name the line, the joint and the channel.
Measured on the hop file, same machine and session: parse 38 ms best / 47 ms
median of 20 (bvhio ``readAsBvh``: 490 / 654 ms), forward kinematics of all
2,752 frames 36 / 47 ms; all 17 files parse in 113 / 129 ms together.

API
---
``read_bvh(path)``, ``parse_bvh(text, source)`` -> `BvhMotion`:
``joints`` (`BvhJoint`: name, parent, offset, channels, channel_start,
end_site, line), ``channels`` (F, C) float64, ``frame_time``, ``fps``,
``num_frames``, ``duration``, ``joint_names``, ``parents``, ``offsets``,
``end_site_joints`` / ``end_site_offsets``, ``column_labels``;
``joint_index``, ``joint``, ``children``, ``column``, ``joint_channels``,
``with_channels``; ``local_rotations`` (F, J, 3, 3), ``local_translations``
(F, J, 3), ``forward_kinematics`` -> `BvhPose` (positions (F, J, 3),
rotations (F, J, 3, 3)), ``global_positions``, ``end_site_positions``,
``rest_pose_positions``, ``rest_end_site_positions``, ``median_translations``,
``bone_lengths`` (from the channels where a joint has position channels).
``euler_to_matrix``
for any axis order. The kinematics helpers take ``frames=`` (index, slice or
index array) to work on part of a long take.
"""
from __future__ import annotations

import io
import os
import re
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Sequence, Union

import numpy as np

__all__ = [
    "POSITION_CHANNELS",
    "ROTATION_CHANNELS",
    "CHANNEL_NAMES",
    "BvhError",
    "BvhJoint",
    "BvhMotion",
    "BvhPose",
    "euler_to_matrix",
    "parse_bvh",
    "read_bvh",
]

POSITION_CHANNELS: tuple[str, ...] = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS: tuple[str, ...] = ("Xrotation", "Yrotation", "Zrotation")
CHANNEL_NAMES: tuple[str, ...] = POSITION_CHANNELS + ROTATION_CHANNELS
_CANONICAL_CHANNEL = {name.lower(): name for name in CHANNEL_NAMES}

# A decimal number as BVH writers produce it ("-0.0000", ".0166667", "1e-032").
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.ASCII)
_UINT_RE = re.compile(r"\d+\Z", re.ASCII)
_NONFINITE_WORDS = {"nan", "+nan", "-nan", "inf", "+inf", "-inf",
                    "infinity", "+infinity", "-infinity"}
_KEYWORDS = {"HIERARCHY", "ROOT", "JOINT", "END", "OFFSET", "CHANNELS", "MOTION"}
_FRAMES_RE = re.compile(r"frames\s*:\s*(.*)\Z", re.IGNORECASE)
_FRAME_TIME_RE = re.compile(r"frame\s*time\s*:\s*(.*)\Z", re.IGNORECASE)

FrameSelection = Union[None, int, slice, Sequence[int], np.ndarray]


# --------------------------------------------------------------------------- errors
class BvhError(ValueError):
    """A malformed BVH file. ``str(err)`` is ``"<source>, line <n>: <reason>"``.

    Attributes: ``reason`` (the bare message), ``source`` (file name or
    ``"<string>"``), ``line`` (1-based line number or None) and ``joint``
    (joint name or None).
    """

    def __init__(self, reason: str, source: str | None = None,
                 line: int | None = None, joint: str | None = None) -> None:
        self.reason = reason
        self.source = source
        self.line = line
        self.joint = joint
        where = source or "<bvh>"
        if line is not None:
            where = f"{where}, line {line}"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self):
        return (type(self), (self.reason, self.source, self.line, self.joint))


# --------------------------------------------------------------------------- data model
def _readonly(a: np.ndarray) -> np.ndarray:
    a = a.view()
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class BvhJoint:
    """One joint as declared in the file (End Sites are not joints)."""

    name: str
    parent: int
    """Index of the parent joint in `BvhMotion.joints`; -1 for a root."""
    offset: np.ndarray
    """OFFSET, shape (3,), in file units."""
    channels: tuple[str, ...]
    """Channel names in file order, canonical spelling, e.g. ``("Zrotation", "Xrotation")``."""
    channel_start: int
    """Column of this joint's first channel in `BvhMotion.channels`."""
    end_site: np.ndarray | None = None
    """OFFSET of the joint's End Site, shape (3,), or None if it has none."""
    line: int = 0
    """Line of the ROOT/JOINT keyword in the source (0 if built by hand)."""

    def __post_init__(self) -> None:
        offset = np.array(self.offset, dtype=np.float64).reshape(3)
        object.__setattr__(self, "offset", _readonly(offset))
        if self.end_site is not None:
            object.__setattr__(self, "end_site",
                               _readonly(np.array(self.end_site, dtype=np.float64).reshape(3)))
        object.__setattr__(self, "channels", tuple(self.channels))
        bad = [c for c in self.channels if c not in CHANNEL_NAMES]
        if bad:
            raise ValueError(f"joint {self.name!r}: unknown channel(s) {bad}")
        if len(set(self.channels)) != len(self.channels):
            raise ValueError(f"joint {self.name!r}: repeated channel in {self.channels}")

    @property
    def is_root(self) -> bool:
        return self.parent < 0

    @property
    def num_channels(self) -> int:
        return len(self.channels)

    @property
    def columns(self) -> slice:
        """Slice of `BvhMotion.channels` columns that belong to this joint."""
        return slice(self.channel_start, self.channel_start + len(self.channels))

    @property
    def rotation_order(self) -> str:
        """Axes of the rotation channels in file order, e.g. ``"ZYX"`` ('' if none)."""
        return "".join(c[0] for c in self.channels if c.endswith("rotation"))

    @property
    def position_axes(self) -> str:
        """Axes of the position channels in file order, e.g. ``"XYZ"`` ('' if none)."""
        return "".join(c[0] for c in self.channels if c.endswith("position"))

    @property
    def has_position_channels(self) -> bool:
        return any(c.endswith("position") for c in self.channels)


@dataclass(frozen=True, eq=False)
class BvhPose:
    """Global pose per frame: ``positions`` (F, J, 3), ``rotations`` (F, J, 3, 3)."""

    positions: np.ndarray
    rotations: np.ndarray


@dataclass(frozen=True, eq=False)
class BvhMotion:
    """A parsed BVH file: skeleton in file order plus the raw channel matrix.

    ``channels[f, c]`` is the c-th value on the f-th frame line, unchanged
    (float64, read-only). Build a cleaned copy with `with_channels`.
    """

    joints: tuple[BvhJoint, ...]
    frame_time: float
    channels: np.ndarray
    source: str = "<string>"

    def __post_init__(self) -> None:
        joints = tuple(self.joints)
        object.__setattr__(self, "joints", joints)
        if not joints:
            raise ValueError("a BvhMotion needs at least one joint")
        start = 0
        for i, j in enumerate(joints):
            if not (-1 <= j.parent < i):
                raise ValueError(f"joint {j.name!r}: parent {j.parent} must come before "
                                 f"it (index {i})")
            if j.channel_start != start:
                raise ValueError(f"joint {j.name!r}: channel_start {j.channel_start}, "
                                 f"expected {start}")
            start += j.num_channels
        ft = float(self.frame_time)
        if not (np.isfinite(ft) and ft > 0):
            raise ValueError(f"frame_time must be positive and finite, got {self.frame_time!r}")
        object.__setattr__(self, "frame_time", ft)
        ch = np.asarray(self.channels, dtype=np.float64)
        if ch.ndim != 2 or ch.shape[0] < 1 or ch.shape[1] != start:
            raise ValueError(f"channels must have shape (frames>=1, {start}), got {ch.shape}")
        object.__setattr__(self, "channels", _readonly(ch))

    def __repr__(self) -> str:
        return (f"BvhMotion(source={self.source!r}, joints={self.num_joints}, "
                f"frames={self.num_frames}, frame_time={self.frame_time!r})")

    # ---------------------------------------------------------------- basic facts
    @property
    def num_frames(self) -> int:
        return self.channels.shape[0]

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    @property
    def num_channels(self) -> int:
        return self.channels.shape[1]

    @property
    def fps(self) -> float:
        """``1 / frame_time``, unrounded (CMU's .0083333 gives 120.0005)."""
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """``num_frames * frame_time`` in seconds."""
        return self.num_frames * self.frame_time

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @cached_property
    def _name_to_index(self) -> dict[str, int]:
        return {j.name: i for i, j in enumerate(self.joints)}

    @cached_property
    def parents(self) -> np.ndarray:
        """(J,) int array of parent indices, -1 for roots."""
        return _readonly(np.array([j.parent for j in self.joints], dtype=np.intp))

    @cached_property
    def offsets(self) -> np.ndarray:
        """(J, 3) OFFSETs."""
        return _readonly(np.stack([j.offset for j in self.joints]))

    @cached_property
    def end_site_joints(self) -> np.ndarray:
        """Indices of the joints that carry an End Site, in file order."""
        return _readonly(np.array([i for i, j in enumerate(self.joints) if j.end_site is not None],
                                  dtype=np.intp))

    @cached_property
    def end_site_offsets(self) -> np.ndarray:
        """(E, 3) End Site offsets, aligned with `end_site_joints`."""
        out = np.array([self.joints[i].end_site for i in self.end_site_joints], dtype=np.float64)
        return _readonly(out.reshape(-1, 3))

    @cached_property
    def column_labels(self) -> tuple[tuple[str, str], ...]:
        """``(joint name, channel name)`` for every column of `channels`."""
        return tuple((j.name, c) for j in self.joints for c in j.channels)

    def joint_index(self, joint: str | int) -> int:
        """Index of a joint given its name (or an index, checked)."""
        if isinstance(joint, (int, np.integer)):
            if not -self.num_joints <= joint < self.num_joints:
                raise IndexError(f"joint index {joint} out of range ({self.num_joints} joints)")
            return int(joint) % self.num_joints
        try:
            return self._name_to_index[joint]
        except KeyError:
            raise KeyError(f"no joint named {joint!r} in {self.source}") from None

    def joint(self, joint: str | int) -> BvhJoint:
        return self.joints[self.joint_index(joint)]

    def children(self, joint: str | int) -> tuple[int, ...]:
        i = self.joint_index(joint)
        return tuple(k for k, j in enumerate(self.joints) if j.parent == i)

    def column(self, joint: str | int, channel: str) -> int:
        """Column of ``channel`` (e.g. "Zrotation") of ``joint`` in `channels`."""
        j = self.joint(joint)
        name = _CANONICAL_CHANNEL.get(channel.lower(), channel)
        if name not in j.channels:
            raise KeyError(f"joint {j.name!r} has no channel {channel!r} (has {list(j.channels)})")
        return j.channel_start + j.channels.index(name)

    def joint_channels(self, joint: str | int) -> np.ndarray:
        """(F, n) read-only view of one joint's channel columns, in file order."""
        return self.channels[:, self.joint(joint).columns]

    def with_channels(self, channels: np.ndarray) -> "BvhMotion":
        """Same skeleton and frame time, new channel matrix (e.g. cleaned or trimmed)."""
        return BvhMotion(self.joints, self.frame_time, channels, self.source)

    # ---------------------------------------------------------------- rest pose
    def rest_pose_positions(self) -> np.ndarray:
        """(J, 3) joint positions from OFFSETs alone (no channels, root at its OFFSET)."""
        out = np.empty((self.num_joints, 3))
        for i, j in enumerate(self.joints):
            out[i] = j.offset if j.parent < 0 else out[j.parent] + j.offset
        return out

    def rest_end_site_positions(self) -> np.ndarray:
        """(E, 3) End Site positions in the rest pose, aligned with `end_site_joints`."""
        return self.rest_pose_positions()[self.end_site_joints] + self.end_site_offsets

    def median_translations(self) -> np.ndarray:
        """(J, 3) each joint's translation from its parent as the motion has it: its
        OFFSET, with every position channel it has replaced by that channel's
        median over the take (a 6-channel joint's bone is what its channels say,
        whatever its OFFSET). A root's is its median position."""
        out = self.offsets.copy()
        js, axes, cols = self._position_map
        if cols.size:
            out[js, axes] = np.median(self.channels[:, cols], axis=0)
        return out

    def bone_lengths(self) -> np.ndarray:
        """(J,) distance of each joint from its parent over the take (0 for a root)."""
        length = np.linalg.norm(self.median_translations(), axis=1)
        length[self.parents < 0] = 0.0
        return length

    # ---------------------------------------------------------------- bulk kinematics
    def _select(self, frames: FrameSelection) -> np.ndarray:
        if frames is None:
            return self.channels
        if isinstance(frames, (int, np.integer)):
            frames = [int(frames)]
        if isinstance(frames, slice):
            return self.channels[frames]
        return self.channels[np.asarray(frames, dtype=np.intp).reshape(-1)]

    @cached_property
    def _rotation_groups(self) -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
        """(order, joint indices (n,), channel columns (n, len(order))) per distinct order."""
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        for i, j in enumerate(self.joints):
            order = j.rotation_order
            if not order:
                continue
            cols = [j.channel_start + k for k, c in enumerate(j.channels)
                    if c.endswith("rotation")]
            idx, colist = groups.setdefault(order, ([], []))
            idx.append(i)
            colist.append(cols)
        return tuple((o, np.array(i, dtype=np.intp), np.array(c, dtype=np.intp))
                     for o, (i, c) in groups.items())

    @cached_property
    def _position_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(joint index, axis 0..2, channel column) for every position channel."""
        js, axes, cols = [], [], []
        for i, j in enumerate(self.joints):
            for k, c in enumerate(j.channels):
                if c.endswith("position"):
                    js.append(i)
                    axes.append("XYZ".index(c[0]))
                    cols.append(j.channel_start + k)
        return (np.array(js, dtype=np.intp), np.array(axes, dtype=np.intp),
                np.array(cols, dtype=np.intp))

    def _local_rotations_jm(self, ch: np.ndarray) -> np.ndarray:
        """Joint-major (J, F, 3, 3): each joint's block is contiguous, which FK wants."""
        out = np.empty((self.num_joints, ch.shape[0], 3, 3))
        out[:] = np.eye(3)
        for order, idx, cols in self._rotation_groups:
            out[idx] = euler_to_matrix(ch[:, cols].transpose(1, 0, 2), order)
        return out

    def _local_translations_jm(self, ch: np.ndarray) -> np.ndarray:
        out = np.empty((self.num_joints, ch.shape[0], 3))
        out[:] = self.offsets[:, None, :]
        js, axes, cols = self._position_map
        if cols.size:
            out[js, :, axes] = ch[:, cols].T
        return out

    def local_rotations(self, frames: FrameSelection = None) -> np.ndarray:
        """(F, J, 3, 3) local rotation of every joint, from its own channel order.

        Joints without rotation channels get the identity. ``frames`` (index,
        slice or index array) picks frames; the frame axis is always kept.
        """
        jm = self._local_rotations_jm(self._select(frames))
        return np.ascontiguousarray(jm.transpose(1, 0, 2, 3))

    def local_translations(self, frames: FrameSelection = None) -> np.ndarray:
        """(F, J, 3) local translation: OFFSET, each position channel replacing its component."""
        jm = self._local_translations_jm(self._select(frames))
        return np.ascontiguousarray(jm.transpose(1, 0, 2))

    def forward_kinematics(self, frames: FrameSelection = None) -> BvhPose:
        """Global joint positions (F, J, 3) and rotations (F, J, 3, 3) in file units."""
        ch = self._select(frames)
        R_local = self._local_rotations_jm(ch)
        t_local = self._local_translations_jm(ch)
        R = np.empty_like(R_local)
        p = np.empty_like(t_local)
        # One numpy call per joint over all frames; parents precede children in file order.
        for j, joint in enumerate(self.joints):
            q = joint.parent
            if q < 0:
                R[j] = R_local[j]
                p[j] = t_local[j]
                continue
            np.matmul(R[q], R_local[j], out=R[j])
            np.matmul(R[q], t_local[j][..., None], out=p[j][..., None])
            p[j] += p[q]
        return BvhPose(positions=np.ascontiguousarray(p.transpose(1, 0, 2)),
                       rotations=np.ascontiguousarray(R.transpose(1, 0, 2, 3)))

    def global_positions(self, frames: FrameSelection = None) -> np.ndarray:
        """(F, J, 3) global joint positions (shortcut for ``forward_kinematics().positions``)."""
        return self.forward_kinematics(frames).positions

    def end_site_positions(self, pose: BvhPose | None = None,
                           frames: FrameSelection = None) -> np.ndarray:
        """(F, E, 3) global End Site positions, aligned with `end_site_joints`.

        Pass the `BvhPose` from `forward_kinematics` to avoid computing it twice
        (``frames`` is then ignored).
        """
        if pose is None:
            pose = self.forward_kinematics(frames)
        ej = self.end_site_joints
        return (pose.positions[:, ej]
                + (pose.rotations[:, ej] @ self.end_site_offsets[None, :, :, None])[..., 0])


# --------------------------------------------------------------------------- rotations
def euler_to_matrix(angles_deg: np.ndarray | Sequence[float], order: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from angles (..., len(order)) in degrees.

    ``order`` is a string over "XYZ" (e.g. "ZXY"); the rotations compose in
    that order as intrinsic rotations, ``R = R_order[0] @ R_order[1] @ ...``,
    which is the BVH convention and scipy's upper-case ``from_euler``.
    An empty order gives identities of shape ``angles.shape[:-1] + (3, 3)``.
    """
    a = np.asarray(angles_deg, dtype=np.float64)
    order = order.upper()
    if a.ndim == 0 or a.shape[-1] != len(order):
        raise ValueError(f"angles last axis {a.shape[-1:] or ()} does not match order {order!r}")
    if any(ax not in "XYZ" for ax in order):
        raise ValueError(f"order must be made of X, Y, Z; got {order!r}")
    # cos/sin from the half-angle tangent: numpy's float64 tan is vectorised
    # where cos/sin are not (6x faster here); agrees with cos/sin to 2.2e-16.
    h = np.tan(a * (np.pi / 360.0))
    d = 1.0 + h * h
    c = (1.0 - h * h) / d
    s = (2.0 * h) / d
    shape = a.shape[:-1]
    # Columns of R, each stored component-major as (3, ...) so that every numpy
    # operation runs over long contiguous arrays. Right-multiplying by an
    # elementary rotation only mixes two columns: much cheaper than 3x3 matmuls.
    eye = np.eye(3).reshape((3, 3) + (1,) * len(shape))
    cols = [eye[k] for k in range(3)]
    for k, ax in enumerate(order):
        ck = np.ascontiguousarray(c[..., k])
        sk = np.ascontiguousarray(s[..., k])
        i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[ax]
        ci, cj = cols[i], cols[j]
        cols[i] = ci * ck + cj * sk
        cols[j] = cj * ck - ci * sk
    R = np.empty(shape + (3, 3))
    for k in range(3):
        R[..., :, k] = np.moveaxis(np.broadcast_to(cols[k], (3,) + shape), 0, -1)
    return R


# --------------------------------------------------------------------------- parsing
def read_bvh(path: str | os.PathLike[str]) -> BvhMotion:
    """Read a BVH file. Raises `BvhError` for a malformed file, `OSError` if unreadable."""
    source = os.fspath(path)
    with open(source, "rb") as fh:
        raw = fh.read()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return parse_bvh(text, source=source)


def parse_bvh(text: str, source: str = "<string>") -> BvhMotion:
    """Parse BVH text. Raises `BvhError` naming ``source``, the line and the joint."""
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text.startswith("\ufeff"):
        text = text[1:]
    if not text.strip():
        raise BvhError("empty file: expected HIERARCHY", source, 1)
    cursor = _LineCursor(text)
    builders = _HierarchyParser(cursor, source).parse()
    joints = _build_joints(builders)
    num_channels = sum(j.num_channels for j in joints)
    if num_channels == 0:
        raise BvhError("the hierarchy declares no channels at all", source, builders[0].line)
    num_frames, frame_time, frames_line = _parse_motion_header(cursor, source)
    data = _read_frames(text[cursor.pos:], cursor.lineno + 1, num_frames, joints,
                        source, frames_line)
    return BvhMotion(joints=joints, frame_time=frame_time, channels=data, source=source)


class _LineCursor:
    """Hands out (line number, line) pairs without splitting the whole text."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0
        self.lineno = 0

    def next(self) -> tuple[int, str] | None:
        if self.pos >= len(self.text):
            return None
        end = self.text.find("\n", self.pos)
        if end < 0:
            end = len(self.text)
        line = self.text[self.pos:end]
        self.pos = end + 1
        self.lineno += 1
        return self.lineno, line

    def next_nonblank(self) -> tuple[int, str] | None:
        while (item := self.next()) is not None:
            if item[1].strip():
                return item
        return None


@dataclass
class _JointBuilder:
    name: str
    parent: int
    line: int
    offset: np.ndarray | None = None
    channels: tuple[str, ...] | None = None
    end_site: np.ndarray | None = None
    end_site_line: int = 0
    has_child: bool = False


@dataclass
class _Block:
    kind: str            # "joint" or "end"
    joint: int           # builder index (for "end": the owning joint)
    line: int            # line of its opening keyword
    offset: np.ndarray | None = None


@dataclass
class _HierarchyParser:
    cursor: _LineCursor
    source: str
    joints: list[_JointBuilder] = field(default_factory=list)
    stack: list[_Block] = field(default_factory=list)
    pending: _Block | None = None      # ROOT/JOINT/End Site seen, waiting for "{"
    seen_hierarchy: bool = False
    names: dict[str, int] = field(default_factory=dict)
    lineno: int = 0

    def err(self, reason: str, joint: int | None = None) -> BvhError:
        name = self.joints[joint].name if joint is not None else None
        if name is not None:
            reason = f"joint {name!r}: {reason}"
        return BvhError(reason, self.source, self.lineno, name)

    def parse(self) -> list[_JointBuilder]:
        while (item := self.cursor.next()) is not None:
            self.lineno, line = item
            if self._line(line.split()):
                return self.joints
        # End of file inside the hierarchy.
        if self.pending is not None:
            what = "End Site" if self.pending.kind == "end" else "joint"
            raise self.err(f"unexpected end of file: expected '{{' to open the {what} "
                           f"declared at line {self.pending.line}", self.pending.joint)
        if self.stack:
            b = self.stack[-1]
            what = "its End Site" if b.kind == "end" else "its block"
            raise self.err(f"unexpected end of file: {what} (opened at line {b.line}) is "
                           f"never closed: missing '}}' (unbalanced braces)", b.joint)
        if not self.seen_hierarchy:
            raise self.err("missing HIERARCHY")
        if not self.joints:
            raise self.err("missing ROOT: the hierarchy declares no joints")
        raise self.err("missing MOTION section after the hierarchy")

    def _line(self, tokens: list[str]) -> bool:
        """Process one line's tokens; True once MOTION has been read."""
        i, n = 0, len(tokens)
        while i < n:
            tok = tokens[i]
            key = tok.upper()
            top = self.stack[-1] if self.stack else None
            owner = top.joint if top is not None else None
            if self.pending is not None:
                if tok != "{":
                    p = self.pending
                    what = "End Site" if p.kind == "end" else "joint"
                    raise self.err(f"expected '{{' to open the {what} declared at line {p.line}, "
                                   f"found {tok!r}", p.joint)
                self.stack.append(self.pending)
                self.pending = None
                i += 1
                continue
            if not self.seen_hierarchy:
                if key != "HIERARCHY":
                    raise self.err(f"missing HIERARCHY: the file must start with it, "
                                   f"found {tok!r}")
                self.seen_hierarchy = True
                i += 1
                continue
            if tok == "{":
                raise self.err("unexpected '{' (unbalanced braces)", owner)
            if tok == "}":
                if top is None:
                    raise self.err("unexpected '}' with no open block (unbalanced braces)")
                self._close(self.stack.pop())
                i += 1
                continue
            if key == "MOTION":
                if top is not None:
                    raise self.err(f"MOTION reached but the block opened at line {top.line} is "
                                   f"never closed: missing '}}' (unbalanced braces)", owner)
                if not self.joints:
                    raise self.err("missing ROOT: MOTION reached before any ROOT joint")
                if i != n - 1:
                    raise self.err(f"unexpected {tokens[i + 1]!r} after MOTION")
                return True
            if key in ("ROOT", "JOINT"):
                i = self._joint(key, tokens, i, top)
                continue
            if key == "END":
                if top is None or top.kind != "joint":
                    raise self.err("End Site outside a joint block", owner)
                b = self.joints[top.joint]
                if b.channels is None:
                    raise self.err("End Site before the joint's CHANNELS", top.joint)
                if b.end_site is not None:
                    raise self.err(f"second End Site (first at line {b.end_site_line})", top.joint)
                i += 1
                if i < n and tokens[i].upper() == "SITE":
                    i += 1
                self.pending = _Block("end", top.joint, self.lineno)
                b.end_site_line = self.lineno
                b.has_child = True
                continue
            if key == "OFFSET":
                if top is None:
                    raise self.err("OFFSET outside any joint block")
                values, i = self._numbers(tokens, i + 1, owner)
                if len(values) != 3:
                    raise self.err(f"OFFSET needs 3 values, found {len(values)}", owner)
                holder = top if top.kind == "end" else self.joints[top.joint]
                if holder.offset is not None:
                    raise self.err("second OFFSET in the same block", owner)
                if top.kind == "joint" and self.joints[top.joint].has_child:
                    raise self.err("OFFSET after child joints", owner)
                holder.offset = np.array(values)
                continue
            if key == "CHANNELS":
                i = self._channels(tokens, i, top)
                continue
            if key == "HIERARCHY":
                raise self.err("second HIERARCHY keyword", owner)
            where = f"in the block of joint {self.joints[owner].name!r}" if owner is not None \
                else "outside any joint block"
            raise BvhError(f"unexpected {tok!r} {where}", self.source, self.lineno,
                           self.joints[owner].name if owner is not None else None)
        return False

    def _joint(self, key: str, tokens: list[str], i: int, top: _Block | None) -> int:
        owner = top.joint if top is not None else None
        if key == "ROOT" and top is not None:
            raise self.err(f"ROOT inside the block opened at line {top.line}: missing '}}' "
                           f"(unbalanced braces)", owner)
        if key == "JOINT":
            if top is None:
                raise self.err("JOINT outside any ROOT block" if self.joints
                               else "missing ROOT: the first joint must be declared with ROOT")
            if top.kind == "end":
                raise self.err("JOINT inside an End Site", owner)
        j = i + 1
        while j < len(tokens) and tokens[j] not in ("{", "}"):
            j += 1
        name = " ".join(tokens[i + 1:j])
        if not name:
            raise self.err(f"{key} without a joint name", owner)
        if name in self.names:
            first = self.joints[self.names[name]].line
            raise BvhError(f"duplicate joint name {name!r} (first declared at line {first})",
                           self.source, self.lineno, name)
        parent = -1
        if top is not None:
            pb = self.joints[top.joint]
            if pb.offset is None or pb.channels is None:
                raise self.err("child JOINT before the parent's OFFSET and CHANNELS", top.joint)
            pb.has_child = True
            parent = top.joint
        self.names[name] = len(self.joints)
        self.joints.append(_JointBuilder(name, parent, self.lineno))
        self.pending = _Block("joint", len(self.joints) - 1, self.lineno)
        return j

    def _numbers(self, tokens: list[str], i: int, owner: int | None) -> tuple[list[float], int]:
        """OFFSET values: three tokens that must be numbers, plus any further
        number-like ones (so "OFFSET 1 2 3 4" is reported as 4 values, while
        "OFFSET 1 2 3 CHANNELS ..." on one line still works)."""
        values = []
        while i < len(tokens) and tokens[i] not in ("{", "}") and (
                len(values) < 3 or _FLOAT_RE.match(tokens[i])
                or tokens[i].lower() in _NONFINITE_WORDS):
            if len(values) < 3 and tokens[i].upper() in _KEYWORDS:
                break
            values.append(self._float(tokens[i], owner))
            i += 1
        return values, i

    def _float(self, tok: str, owner: int | None) -> float:
        if tok.lower() in _NONFINITE_WORDS:
            raise self.err(f"non-finite value {tok!r}", owner)
        if not _FLOAT_RE.match(tok):
            raise self.err(f"not a number: {tok!r}", owner)
        v = float(tok)
        if not np.isfinite(v):
            raise self.err(f"non-finite value {tok!r}", owner)
        return v

    def _channels(self, tokens: list[str], i: int, top: _Block | None) -> int:
        if top is None:
            raise self.err("CHANNELS outside any joint block")
        if top.kind == "end":
            raise self.err("CHANNELS inside an End Site", top.joint)
        b = self.joints[top.joint]
        if b.channels is not None:
            raise self.err("second CHANNELS line", top.joint)
        if b.has_child:
            raise self.err("CHANNELS after child joints", top.joint)
        if i + 1 >= len(tokens) or not _UINT_RE.match(tokens[i + 1]):
            found = tokens[i + 1] if i + 1 < len(tokens) else "nothing"
            raise self.err(f"CHANNELS must be followed by a channel count, found {found!r}",
                           top.joint)
        count = int(tokens[i + 1])
        j = i + 2
        while j < len(tokens) and tokens[j] not in ("{", "}"):
            j += 1
        names = tokens[i + 2:j]
        canon = []
        for nm in names:
            c = _CANONICAL_CHANNEL.get(nm.lower())
            if c is None:
                raise self.err(f"unknown channel name {nm!r} (expected one of "
                               f"{', '.join(CHANNEL_NAMES)})", top.joint)
            if c in canon:
                raise self.err(f"channel {c} listed twice", top.joint)
            canon.append(c)
        if count != len(names):
            raise self.err(f"CHANNELS declares {count} channels but lists {len(names)}",
                           top.joint)
        b.channels = tuple(canon)
        return j

    def _close(self, block: _Block) -> None:
        b = self.joints[block.joint]
        if block.kind == "end":
            if block.offset is None:
                raise self.err(f"End Site (opened at line {block.line}) has no OFFSET",
                               block.joint)
            b.end_site = block.offset
            return
        if b.offset is None:
            raise self.err("joint has no OFFSET", block.joint)
        if b.channels is None:
            raise self.err("joint has no CHANNELS line", block.joint)


def _build_joints(builders: list[_JointBuilder]) -> tuple[BvhJoint, ...]:
    joints, start = [], 0
    for b in builders:
        assert b.offset is not None and b.channels is not None  # checked by the parser
        joints.append(BvhJoint(name=b.name, parent=b.parent, offset=b.offset, channels=b.channels,
                               channel_start=start, end_site=b.end_site, line=b.line))
        start += len(b.channels)
    return tuple(joints)


def _parse_motion_header(cursor: _LineCursor, source: str) -> tuple[int, float, int]:
    item = cursor.next_nonblank()
    if item is None:
        raise BvhError("unexpected end of file: expected 'Frames: <count>' after MOTION",
                       source, cursor.lineno)
    lineno, line = item
    m = _FRAMES_RE.match(line.strip())
    if m is None:
        raise BvhError(f"expected 'Frames: <count>' after MOTION, found {line.strip()!r}",
                       source, lineno)
    value = m.group(1).strip()
    if not _UINT_RE.match(value):
        raise BvhError(f"frame count must be a non-negative integer, found {value!r}",
                       source, lineno)
    num_frames = int(value)
    if num_frames == 0:
        raise BvhError("zero frames: 'Frames: 0' leaves no motion to read", source, lineno)
    frames_line = lineno
    item = cursor.next_nonblank()
    if item is None:
        raise BvhError("unexpected end of file: expected 'Frame Time: <seconds>' after Frames",
                       source, cursor.lineno)
    lineno, line = item
    m = _FRAME_TIME_RE.match(line.strip())
    if m is None:
        raise BvhError(f"expected 'Frame Time: <seconds>' after Frames, found {line.strip()!r}",
                       source, lineno)
    value = m.group(1).strip()
    if value.lower() in _NONFINITE_WORDS or not _FLOAT_RE.match(value):
        raise BvhError(f"frame time must be a number, found {value!r}", source, lineno)
    frame_time = float(value)
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise BvhError(f"frame time must be positive, found {value!r}", source, lineno)
    return num_frames, frame_time, frames_line


def _read_frames(block: str, first_line: int, num_frames: int, joints: Sequence[BvhJoint],
                 source: str, frames_line: int) -> np.ndarray:
    """Fast path: one C-level loadtxt, then shape/finiteness checks as arrays."""
    ncols = sum(j.num_channels for j in joints)
    data, problem = None, "unexpected shape or non-finite values"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # "input contained no data"
        try:
            data = np.loadtxt(io.StringIO(block), dtype=np.float64, comments=None, ndmin=2)
        except ValueError as exc:
            problem = str(exc)
    if (data is not None and data.shape == (num_frames, ncols)
            and np.isfinite(data).all()):
        return data
    _diagnose_frames(block, first_line, num_frames, ncols, joints, source, frames_line)
    # Only reached if the line-by-line pass finds nothing (e.g. odd whitespace).
    raise BvhError(f"could not read the frame data: {problem}", source, first_line)


def _diagnose_frames(block: str, first_line: int, num_frames: int, ncols: int,
                     joints: Sequence[BvhJoint], source: str, frames_line: int) -> None:
    """Slow path, only for bad input: find the first fault in file order and raise."""
    labels = [(j.name, c) for j in joints for c in j.channels]
    lines = [(first_line + k, toks) for k, ln in enumerate(block.split("\n"))
             if (toks := ln.split())]
    found = len(lines)

    def check(idx: int) -> None:
        lineno, toks = lines[idx]
        if len(toks) != ncols:
            kind = "too few" if len(toks) < ncols else "too many"
            raise BvhError(f"frame {idx} has {kind} values: expected {ncols}, found {len(toks)}",
                           source, lineno)
        for col, tok in enumerate(toks):
            bad = None
            if tok.lower() in _NONFINITE_WORDS:
                bad = "non-finite value"
            elif not _FLOAT_RE.match(tok):
                bad = "not a number"
            elif not np.isfinite(float(tok)):
                bad = "non-finite value"
            if bad:
                jn, cn = labels[col]
                raise BvhError(f"frame {idx}, value {col + 1} of {ncols} (joint {jn!r} {cn}): "
                               f"{bad} {tok!r}", source, lineno, jn)

    for idx in range(min(found, num_frames) - 1):
        check(idx)
    if found < num_frames:
        last = lines[-1][0] if lines else first_line - 1
        partial = ""
        if lines and len(lines[-1][1]) != ncols:
            partial = f"; the last one has {len(lines[-1][1])} of {ncols} values"
        raise BvhError(f"truncated file: 'Frames: {num_frames}' (line {frames_line}) but only "
                       f"{found} frame lines found{partial}", source, last)
    check(num_frames - 1)
    if found > num_frames:
        raise BvhError(f"more frame lines than 'Frames: {num_frames}' (line {frames_line}) "
                       f"declares: {found} found, the first extra one is here",
                       source, lines[num_frames][0])
