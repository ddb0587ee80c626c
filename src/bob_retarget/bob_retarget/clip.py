"""Bob's clip file: a motion in Bob's joint space, ready for imitation.

A clip is an `.npz` archive (loaded with allow_pickle=False, never pickle) holding
arrays plus one JSON metadata string:

    version       format version (CLIP_VERSION)
    meta          JSON: name, fps, loop, joint_names, body_names, foot_bodies,
                  provenance {source, sha256, importer, mapping, options}, quality
    root_pos      (T, 3)    pelvis position, world, m (Z up)
    root_quat     (T, 4)    pelvis orientation, world, (w, x, y, z)
    joint_pos     (T, J)    hinge angles, rad, Bob's canonical joint order
    root_lin_vel  (T, 3)    m/s, world
    root_ang_vel  (T, 3)    rad/s, world
    joint_vel     (T, J)    rad/s
    body_pos      (T, B, 3) body origins, world (forward kinematics on Bob)
    body_quat     (T, B, 4)
    foot_contact  (T, F)    bool: foot within contact height of the floor and slow

Velocities are derived by finite differences (central; wrapped for loops), body
poses by MuJoCo forward kinematics of Bob's own model, so a clip always agrees
with the simulator that plays it.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import mujoco
import numpy as np

from bob_description.model import BobLayout, load_bob, lowest_points

CLIP_VERSION = 1
CLIP_SUFFIX = ".clip.npz"
# A foot is in contact when its lowest point is this close to the floor and its
# origin moves slower than CONTACT_SPEED.
CONTACT_HEIGHT = 0.05
CONTACT_SPEED = 0.6


class ClipError(ValueError):
    """A clip file is missing, corrupt, of another version, or does not fit Bob."""


@dataclass
class Clip:
    name: str
    fps: float
    loop: bool
    joint_names: list[str]
    root_pos: np.ndarray
    root_quat: np.ndarray
    joint_pos: np.ndarray
    body_names: list[str] = field(default_factory=list)
    foot_bodies: list[str] = field(default_factory=list)
    root_lin_vel: Optional[np.ndarray] = None
    root_ang_vel: Optional[np.ndarray] = None
    joint_vel: Optional[np.ndarray] = None
    body_pos: Optional[np.ndarray] = None
    body_quat: Optional[np.ndarray] = None
    foot_contact: Optional[np.ndarray] = None
    provenance: dict = field(default_factory=dict)
    quality: dict = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return int(self.joint_pos.shape[0])

    @property
    def dt(self) -> float:
        return 1.0 / self.fps

    @property
    def duration(self) -> float:
        """Length of one cycle: a looping clip's last frame equals its first."""
        return (self.num_frames - 1) * self.dt

    def validate(self, layout: Optional[BobLayout] = None) -> None:
        t = self.num_frames
        if t < 2:
            raise ClipError(f"clip {self.name!r}: needs at least 2 frames, has {t}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ClipError(f"clip {self.name!r}: fps must be positive, got {self.fps}")
        for key, shape in [("root_pos", (t, 3)), ("root_quat", (t, 4)), ("joint_pos", (t, len(self.joint_names)))]:
            arr = getattr(self, key)
            if arr.shape != shape:
                raise ClipError(f"clip {self.name!r}: {key} has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise ClipError(f"clip {self.name!r}: {key} has non-finite values")
        if layout is not None and tuple(self.joint_names) != layout.joint_names:
            missing = sorted(set(layout.joint_names) - set(self.joint_names))
            raise ClipError(f"clip {self.name!r} does not fit Bob: joints differ "
                            f"(missing {missing[:5]}{'...' if len(missing) > 5 else ''}, "
                            f"{len(self.joint_names)} given, {layout.num_joints} expected)")

    def close_loop(self) -> dict:
        """Make a looping clip's last frame equal its first, spreading the residual.

        Captured cycles never close exactly (DeepMimic's walk is 0.46 rad off at one
        shoulder); a jump at the seam would kick the simulated character every cycle.
        The residual of each joint angle, of the root height and of the root rotation
        is removed by a linear ramp over the clip, so no single frame changes much.
        Returns the largest residuals removed.
        """
        if not self.loop:
            return {}
        w = np.linspace(0.0, 1.0, self.num_frames)[:, None]
        joint_res = self.joint_pos[-1] - self.joint_pos[0]
        self.joint_pos = self.joint_pos - w * joint_res
        z_res = self.root_pos[-1, 2] - self.root_pos[0, 2]
        self.root_pos[:, 2] -= w[:, 0] * z_res
        q = _continuous_quats(self.root_quat)
        # Residual rotation r with q[-1] = r * q[0]; apply r^-w to frame t.
        r = _quat_mul(q[-1], q[0] * np.array([1, -1, -1, -1]))
        rotvec = _quat_log_world(np.array([1.0, 0, 0, 0]), r)
        angle = np.linalg.norm(rotvec)
        for i in range(self.num_frames):
            a = -w[i, 0] * rotvec
            n = np.linalg.norm(a)
            corr = np.concatenate([[np.cos(n / 2)], np.sin(n / 2) * a / n]) if n > 1e-12 else np.array([1.0, 0, 0, 0])
            q[i] = _quat_mul(corr, q[i])
        self.root_quat = q
        return {"joint_rad": float(np.abs(joint_res).max()), "root_height_m": float(abs(z_res)),
                "root_rotation_rad": float(angle)}

    # -- derived quantities ------------------------------------------------------
    def finalize(self, model: Optional[mujoco.MjModel] = None, layout: Optional[BobLayout] = None) -> "Clip":
        """Fill velocities, body poses and foot contacts from the pose tracks."""
        if model is None or layout is None:
            model, layout, _ = load_bob()
        self.validate(layout)
        self.root_quat = _continuous_quats(self.root_quat)
        self.joint_vel = _diff(self.joint_pos, self.dt, self.loop)
        self.root_lin_vel = _diff(self.root_pos, self.dt, self.loop, wrap_offset=True)
        self.root_ang_vel = _quat_ang_vel(self.root_quat, self.dt, self.loop)
        self.body_pos, self.body_quat, low = forward_kinematics(model, layout, self)
        self.body_names = list(layout.body_names)
        self.foot_bodies = [layout.body_names[list(layout.body_ids).index(b)] for b in layout.foot_body_ids]
        foot_cols = [self.body_names.index(n) for n in self.foot_bodies]
        speed = np.linalg.norm(_diff(self.body_pos[:, foot_cols], self.dt, self.loop, wrap_offset=True), axis=-1)
        self.foot_contact = (low["feet"] < CONTACT_HEIGHT) & (speed < CONTACT_SPEED)
        return self

    # -- persistence -----------------------------------------------------------------
    def save(self, path: os.PathLike) -> Path:
        """Write atomically: a failed write never leaves a half clip behind."""
        if self.body_pos is None:
            raise ClipError(f"clip {self.name!r}: call finalize() before save()")
        path = Path(path)
        if not path.name.endswith(CLIP_SUFFIX):
            path = path.with_name(path.name + CLIP_SUFFIX)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {"name": self.name, "fps": self.fps, "loop": self.loop, "joint_names": self.joint_names,
                "body_names": self.body_names, "foot_bodies": self.foot_bodies,
                "provenance": self.provenance, "quality": self.quality}
        arrays = {k: getattr(self, k) for k in ARRAYS}
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp.npz")
        os.close(fd)
        try:
            np.savez_compressed(tmp, version=np.array(CLIP_VERSION), meta=np.array(json.dumps(meta)), **arrays)
            os.chmod(tmp, 0o644)     # mkstemp makes 0600; clips are shared files
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return path


ARRAYS = ("root_pos", "root_quat", "joint_pos", "root_lin_vel", "root_ang_vel", "joint_vel",
          "body_pos", "body_quat", "foot_contact")


def load_clip(path: os.PathLike, layout: Optional[BobLayout] = None) -> Clip:
    path = Path(path)
    if not path.exists():
        raise ClipError(f"clip file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as f:
            version = int(f["version"])
            if version != CLIP_VERSION:
                raise ClipError(f"{path}: clip format version {version}, this code reads {CLIP_VERSION}")
            meta = json.loads(str(f["meta"]))
            arrays = {k: f[k] for k in ARRAYS}
    except ClipError:
        raise
    except Exception as exc:  # zipfile/npz/json errors: the file is not a clip
        raise ClipError(f"{path}: not a readable clip file ({type(exc).__name__}: {exc})") from exc
    clip = Clip(name=meta["name"], fps=float(meta["fps"]), loop=bool(meta["loop"]),
                joint_names=list(meta["joint_names"]), body_names=list(meta["body_names"]),
                foot_bodies=list(meta["foot_bodies"]), provenance=meta.get("provenance", {}),
                quality=meta.get("quality", {}), **arrays)
    clip.validate(layout)
    return clip


def file_sha256(path: os.PathLike) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# -- kinematics -----------------------------------------------------------------------
def set_pose(model: mujoco.MjModel, data: mujoco.MjData, layout: BobLayout,
             root_pos: np.ndarray, root_quat: np.ndarray, joint_pos: np.ndarray) -> None:
    data.qpos[layout.root_qpos:layout.root_qpos + 3] = root_pos
    data.qpos[layout.root_qpos + 3:layout.root_qpos + 7] = root_quat
    data.qpos[layout.qpos_idx] = joint_pos


def forward_kinematics(model: mujoco.MjModel, layout: BobLayout, clip: Clip):
    """Body poses per frame, and the lowest points of Bob and of his feet."""
    data = mujoco.MjData(model)
    t, b = clip.num_frames, len(layout.body_ids)
    pos, quat = np.empty((t, b, 3)), np.empty((t, b, 4))
    foot_geoms = [np.flatnonzero(model.geom_bodyid[layout.bob_geom_ids] == fb) for fb in layout.foot_body_ids]
    low_all, low_feet = np.empty(t), np.empty((t, len(foot_geoms)))
    for i in range(t):
        set_pose(model, data, layout, clip.root_pos[i], clip.root_quat[i], clip.joint_pos[i])
        mujoco.mj_kinematics(model, data)
        pos[i], quat[i] = data.xpos[layout.body_ids], data.xquat[layout.body_ids]
        low = lowest_points(model, data, layout.bob_geom_ids)
        low_all[i] = low.min()
        low_feet[i] = [low[g].min() for g in foot_geoms]
    return pos, quat, {"all": low_all, "feet": low_feet}


# -- finite differences ---------------------------------------------------------------
def _diff(x: np.ndarray, dt: float, loop: bool, wrap_offset: bool = False) -> np.ndarray:
    """Central differences; one-sided at the ends, or wrapped for a looping clip.

    For a looping clip the last frame repeats the first (shifted by the cycle's
    displacement when `wrap_offset`), so frame 1 follows frame T-1 across the seam.
    """
    v = np.empty_like(x, dtype=float)
    v[1:-1] = (x[2:] - x[:-2]) / (2 * dt)
    if loop and len(x) > 2:
        shift = (x[-1] - x[0]) if wrap_offset else 0.0
        v[0] = (x[1] - (x[-2] - shift)) / (2 * dt)
        v[-1] = v[0]
    else:
        v[0] = (x[1] - x[0]) / dt
        v[-1] = (x[-1] - x[-2]) / dt
    return v


def _continuous_quats(q: np.ndarray) -> np.ndarray:
    """Flip signs so consecutive quaternions are in the same hemisphere."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    out = q.copy()
    for i in range(1, len(q)):
        if np.dot(out[i - 1], out[i]) < 0:
            out[i] = -out[i]
    return out


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def _quat_log_world(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    """Rotation vector of q_to * q_from^-1 (world frame)."""
    inv = q_from * np.array([1, -1, -1, -1])
    d = _quat_mul(q_to, inv)
    d = np.where(d[..., :1] < 0, -d, d)
    s = np.linalg.norm(d[..., 1:], axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, d[..., :1])
    return np.where(s > 1e-12, d[..., 1:] / np.maximum(s, 1e-12) * angle, 2 * d[..., 1:])


def _quat_ang_vel(q: np.ndarray, dt: float, loop: bool) -> np.ndarray:
    w = np.empty((len(q), 3))
    w[1:-1] = _quat_log_world(q[:-2], q[2:]) / (2 * dt)
    if loop:
        # Across the seam the heading may have advanced by a cycle: use the rotation
        # from frame T-2 to T-1 and from 0 to 1, which are both within the clip.
        w[0] = (_quat_log_world(q[-2], q[-1]) + _quat_log_world(q[0], q[1])) / (2 * dt)
        w[-1] = w[0]
    else:
        w[0] = _quat_log_world(q[0], q[1]) / dt
        w[-1] = _quat_log_world(q[-2], q[-1]) / dt
    return w
