"""A retargeted clip's quality report: the numbers that say whether a physics
policy can imitate it. All measured on the final clip with Bob's MuJoCo model.

- penetration_cm: deepest point of any of Bob's geoms below the floor.
- stance (per foot): over the frames the retargeter pinned, how high the pinned
  sole corners float, how deep they sink, and how far they slide (per frame, as
  a speed, and over a whole stance).
- joint limits: values outside Bob's ranges in the clip (must be 0), and how far
  the source asked to go past them before clamping (the motion Bob cannot make).
- end effectors: distance of Bob's knees, ankles, elbows and wrists from the
  scaled source (each limb vector scaled by its chain's length ratio and hung
  from Bob's hips or shoulders), and of his pelvis from the scaled root path.
- orientation: angle between each of Bob's links and the source bone's aligned
  rotation; twist: the part of it about the bone's long axis, for shins and forearms.
- smoothness: largest joint speed, RMS joint acceleration, largest step per
  frame, and Euler flips left (must be 0).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..joints import flip_frames
from .contacts import SIDES, stance_metrics
from .gate import reason
from .ik import BobIK, Pose, Problem


def _twist_about_z(r: np.ndarray) -> np.ndarray:
    """Angle (rad) of the twist of rotations (..., 3, 3) about their local z axis."""
    q = Rotation.from_matrix(r.reshape(-1, 3, 3)).as_quat()         # x, y, z, w
    return np.abs(2 * np.arctan2(q[:, 2], q[:, 3]) + np.pi) % (2 * np.pi) - np.pi


def quality_report(clip, ik: BobIK, problem: Problem, targets: dict, corner_contact: np.ndarray,
                   corners: dict, cleaning, requested_excess: dict, flips_repaired: int,
                   loop_residual: dict) -> dict:
    pose = Pose(clip.root_pos, clip.root_quat, clip.joint_pos)
    kin = ik.kinematics(pose)
    fps = clip.fps
    layout = ik.layout
    pen = float(max(0.0, -kin.low[..., 2].min()))

    stance = {}
    for i, s in enumerate(SIDES):
        pts = np.stack([ik.points(kin, f"{s}_foot", c) for c in corners[s]], axis=1)
        stance[s] = stance_metrics(pts, corner_contact[:, 4 * i:4 * i + 4], fps)

    lo, hi = layout.joint_range.T
    outside = (clip.joint_pos < lo - 1e-9) | (clip.joint_pos > hi + 1e-9)
    ee = {}
    body_of = {"knee": "shin", "ankle": "foot", "elbow": "forearm", "wrist": "hand"}
    for key, tgt in targets.items():
        if key == "pelvis":
            continue
        side, part = key.split("_", 1)
        p = kin.xpos[:, ik.body_index[f"{side}_{body_of[part]}"]]
        d = np.linalg.norm(p - tgt, axis=1)
        ee[key] = {"mean_cm": round(100 * float(d.mean()), 2), "max_cm": round(100 * float(d.max()), 2)}
    root_err = np.linalg.norm(clip.root_pos - targets["pelvis"], axis=1)

    orient, twist = {}, {}
    for task in problem.orient:
        cur = kin.xmat[:, ik.body_index[task.body]]
        rel = np.swapaxes(cur, -1, -2) @ task.target
        ang = Rotation.from_matrix(rel.reshape(-1, 3, 3)).magnitude()
        orient[task.body] = round(float(np.degrees(ang.mean())), 2)
        if task.body.endswith(("_shin", "_forearm")):
            twist[task.body] = round(float(np.degrees(np.abs(_twist_about_z(rel)).mean())), 2)

    vel = clip.joint_vel
    acc = np.diff(clip.joint_pos, n=2, axis=0) * fps * fps if clip.num_frames > 2 else np.zeros((1, vel.shape[1]))
    step = np.abs(np.diff(clip.joint_pos, axis=0))
    flips_left = flip_frames(clip.joint_pos, ik.spec, 0.5)
    worst_step = int(np.argmax(step.max(axis=0)))
    ee_all = [v["mean_cm"] for v in ee.values()]
    summary = {
        "frames": clip.num_frames, "fps": fps, "loop": clip.loop,
        "penetration_cm": round(100 * pen, 2),
        "stance_float_max_cm": max(v["float_max_cm"] for v in stance.values()),
        "stance_slide_mean_cm_s": round(float(np.mean([v["slide_mean_cm_s"] for v in stance.values()])), 2),
        "stance_slide_per_stance_max_cm": max(v["slide_per_stance_max_cm"] for v in stance.values()),
        "limit_violations": int(outside.sum()),
        "limit_clamped_joints": len(requested_excess),
        "ee_error_mean_cm": round(float(np.mean(ee_all)), 2) if ee_all else 0.0,
        "ee_error_max_cm": max((v["max_cm"] for v in ee.values()), default=0.0),
        "root_error_mean_cm": round(100 * float(root_err.mean()), 2),
        # Hands are left out: Bob's wrists are fixed, so a hand can only follow its forearm.
        "orientation_error_mean_deg": round(float(np.mean([v for k, v in orient.items() if not k.endswith("_hand")])), 2),
        "twist_error_mean_deg": round(float(np.mean(list(twist.values()))), 2) if twist else 0.0,
        "joint_speed_max_rad_s": round(float(np.abs(vel).max()), 2),
        "joint_acc_rms_rad_s2": round(float(np.sqrt(np.mean(acc ** 2))), 2),
        "euler_flips_left": len(flips_left),
    }
    return {
        "summary": summary,
        "stance": stance,
        "joint_limits": {"violations": int(outside.sum()),
                         "clamped_deg": {k: round(float(np.degrees(v)), 1) for k, v in
                                         sorted(requested_excess.items(), key=lambda kv: -kv[1])}},
        "end_effectors": ee,
        "root_error_cm": {"mean": round(100 * float(root_err.mean()), 2), "max": round(100 * float(root_err.max()), 2)},
        "orientation_error_deg": orient,
        "twist_error_deg": twist,
        "smoothness": {"joint_speed_max_rad_s": summary["joint_speed_max_rad_s"],
                       "joint_acc_rms_rad_s2": summary["joint_acc_rms_rad_s2"],
                       "step_max_rad": round(float(step.max()), 3),
                       "step_max_joint": layout.joint_names[worst_step],
                       "euler_flips_repaired": flips_repaired, "euler_flips_left": len(flips_left)},
        "cleaning": cleaning.to_dict(),
        "loop_residual_removed": loop_residual,
    }


def format_report(report: dict) -> str:
    s = report["summary"]
    lines = [f"  frames {s['frames']} at {s['fps']:g} fps{' (loop)' if s['loop'] else ''}",
             f"  floor penetration      {s['penetration_cm']:.2f} cm",
             f"  stance float (max)     {s['stance_float_max_cm']:.2f} cm",
             f"  stance slide           {s['stance_slide_mean_cm_s']:.2f} cm/s mean, "
             f"{s['stance_slide_per_stance_max_cm']:.2f} cm per stance at most",
             f"  joint-limit violations {s['limit_violations']} (source past Bob's range, clamped: "
             f"{', '.join(f'{k} {v}' for k, v in list(report['joint_limits']['clamped_deg'].items())[:4]) or 'none'})",
             f"  end-effector error     {s['ee_error_mean_cm']:.2f} cm mean, {s['ee_error_max_cm']:.2f} cm max; "
             f"root {s['root_error_mean_cm']:.2f} cm",
             f"  orientation error      {s['orientation_error_mean_deg']:.2f} deg mean, twist {s['twist_error_mean_deg']:.2f} deg",
             f"  smoothness             {s['joint_speed_max_rad_s']:.1f} rad/s max, "
             f"{s['joint_acc_rms_rad_s2']:.1f} rad/s^2 RMS, Euler flips left {s['euler_flips_left']}"]
    c = report["cleaning"]
    lines.append(f"  cleaning               T-pose {'dropped' if c['tpose_dropped'] else 'none'}, "
                 f"{c['glitches_repaired']} glitches repaired, {c['euler_flips_in_source']} Euler flips in the source (harmless)")
    gate = report.get("gate")
    if gate:
        lines.append(f"  quality gate           {'passed' if gate['passed'] else 'POOR' if gate['poor'] else 'refused'}"
                     + ("" if gate["passed"] else ": " + reason(gate)))
    return "\n".join(lines)
