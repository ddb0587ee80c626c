"""Import DeepMimic motion files (humanoid3d_*.txt) as Bob clips.

DeepMimic's humanoid has Bob's 15-joint layout, so joint rotations carry over one
to one. What changes:
- frame: DeepMimic is Y up, X forward, Z right; Bob is Z up, X forward, Y left.
  C maps DeepMimic vectors to Bob's; rotations become C R C^T.
- proportions: DeepMimic's humanoid has a 0.881 m leg, Bob a longer one; the root
  path is scaled by the leg-length ratio so steps keep their length relative to
  the legs (no foot sliding from a mismatched stride).
- floor: after scaling, the whole clip is shifted vertically so Bob's lowest point
  over the clip touches the floor (no penetration; stance feet may still hover up
  to a few cm where DeepMimic's foot differs from Bob's: measured per clip).
- loops: a looping clip is closed (its residual spread over the clip, see
  Clip.close_loop) and joint angles are clamped into Bob's ranges.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from bob_description.geometry import standing_height
from bob_description.model import load_bob

from .clip import Clip, ClipError, file_sha256, forward_kinematics
from .joints import actuated_links, clamp_to_limits, decompose

# DeepMimic (Y up, Z right) -> Bob (Z up, Y left): a +90 deg turn about X.
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
# Leg length (hip to sole) of DeepMimic's humanoid3d: 0.4215 + 0.4099 + 0.05 m.
DEEPMIMIC_LEG = 0.881
# Joint order in a DeepMimic humanoid3d frame, and each joint's float count.
DEEPMIMIC_JOINTS = [("chest", 4), ("neck", 4), ("right_hip", 4), ("right_knee", 1), ("right_ankle", 4),
                    ("right_shoulder", 4), ("right_elbow", 1), ("left_hip", 4), ("left_knee", 1),
                    ("left_ankle", 4), ("left_shoulder", 4), ("left_elbow", 1)]
FRAME_SIZE = 1 + 3 + 4 + sum(n for _, n in DEEPMIMIC_JOINTS)   # 44


def _quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()


def read_deepmimic(path: Path) -> tuple[np.ndarray, bool]:
    """Frames (T, 44) and the loop flag; a clear error for anything malformed."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ClipError(f"motion file not found: {path}") from None
    except json.JSONDecodeError as exc:
        raise ClipError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    frames = data.get("Frames") if isinstance(data, dict) else None
    if not frames:
        raise ClipError(f"{path}: no 'Frames' in a DeepMimic motion file")
    for i, frame in enumerate(frames):
        if not isinstance(frame, list) or len(frame) != FRAME_SIZE:
            raise ClipError(f"{path}: frame {i} has {len(frame) if isinstance(frame, list) else 'no'} "
                            f"values, a humanoid3d frame has {FRAME_SIZE}")
    arr = np.asarray(frames, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ClipError(f"{path}: frame {bad} has non-finite values")
    if np.any(arr[:-1, 0] <= 0):
        raise ClipError(f"{path}: frame durations must be positive")
    return arr, data.get("Loop", "none") == "wrap"


def _resample(times: np.ndarray, frames: dict[str, np.ndarray], fps: float, root_rot: Rotation):
    """Resample pose tracks to a uniform rate (linear for angles/positions, slerp for the root)."""
    n = int(round(times[-1] * fps)) + 1
    t_new = np.minimum(np.arange(n) / fps, times[-1])
    out = {k: np.stack([np.interp(t_new, times, v[:, j]) for j in range(v.shape[1])], axis=1)
           for k, v in frames.items()}
    out["root_rot"] = Slerp(times, root_rot)(t_new)
    return out


def import_deepmimic(path: Path, fps: float = 30.0, name: Optional[str] = None) -> Clip:
    path = Path(path)
    raw, loop = read_deepmimic(path)
    model, layout, spec = load_bob()
    times = np.concatenate([[0.0], np.cumsum(raw[:-1, 0])])

    root_pos = raw[:, 1:4] @ C.T
    root_rot = Rotation.from_matrix(C @ _quat_wxyz_to_matrix(raw[:, 4:8]) @ C.T)
    by_joint, col = {}, 8
    for joint, n in DEEPMIMIC_JOINTS:
        by_joint[joint] = raw[:, col:col + n]
        col += n
    tracks = []
    for link in actuated_links(spec):
        values = by_joint[link.joint_name]
        if len(link.hinges) == 1:
            # DeepMimic's revolute joints turn about its Z, which is Bob's -Y.
            dm_axis = C @ np.array([0.0, 0.0, 1.0])
            tracks.append(values * float(dm_axis @ np.asarray(link.hinges[0].axis)))
        else:
            rot = C @ _quat_wxyz_to_matrix(values) @ C.T
            tracks.append(decompose(link, rot))
    joint_pos = np.concatenate(tracks, axis=1)

    scale = standing_height(spec) / DEEPMIMIC_LEG
    res = _resample(times, {"root_pos": root_pos * scale, "joint_pos": joint_pos}, fps, root_rot)
    quat = res["root_rot"].as_quat()[:, [3, 0, 1, 2]]
    clip = Clip(name=name or path.stem.replace("humanoid3d_", ""), fps=fps, loop=loop,
                joint_names=list(spec.joint_names), root_pos=res["root_pos"], root_quat=quat,
                joint_pos=res["joint_pos"])
    loop_residual = clip.close_loop()
    clip.joint_pos, violations = clamp_to_limits(spec, clip.joint_pos)
    # Floor: shift so the lowest point over the whole clip is exactly on the floor.
    _, _, low = forward_kinematics(model, layout, clip)
    clip.root_pos[:, 2] -= low["all"].min()
    clip.finalize(model, layout)
    clip.provenance = {"source": path.name, "sha256": file_sha256(path), "importer": "deepmimic",
                       "mapping": "humanoid3d (identity joint map)",
                       "options": {"fps": fps, "root_scale": round(scale, 6)}}
    clip.quality = {"joint_limit_excess_rad": violations, "loop_residual_removed": loop_residual}
    return clip
