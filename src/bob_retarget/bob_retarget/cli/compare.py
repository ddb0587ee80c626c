"""Shipped BVH clips beside the DeepMimic clip of the same motion, measured alike.

    python -m bob_retarget.cli.compare        (prints a Markdown table)

Only what a clip itself holds is used, so both kinds are measured the same way
(`clip_metrics`): penetration (lowest point of Bob below the floor), contact
float and slide (over the frames the clip marks a foot in contact: the foot's
lowest point above the floor, and its horizontal speed), RMS joint acceleration,
largest joint speed, length.
"""
from __future__ import annotations

import sys

import numpy as np

from ..clip import forward_kinematics, load_clip
from ..library import available_clips

PAIRS = [("walk", "bvh/cmu_walk_02_01"), ("walk", "bvh/mass_walk_cycle"), ("run", "bvh/cmu_run_16_35"),
         ("run", "bvh/mass_run_cycle"), ("backflip", "bvh/cmu_backflip_88_01"), ("backflip", "bvh/mass_backflip"),
         ("sideflip", "bvh/mass_cartwheel"), ("kick", "bvh/mass_kick_right"),
         ("spinkick", "bvh/cmu_jump_spin_kick_88_06"), ("punch", "bvh/cmu_punching_143_23"),
         ("zombie_walk", "bvh/fair_zombie_walk"), ("jump", "bvh/fair_jump"), ("roll", "bvh/cmu_dive_roll_127_24")]


def clip_metrics(clip) -> dict:
    from bob_description.model import load_bob
    model, layout, _ = load_bob()
    _, _, low = forward_kinematics(model, layout, clip)
    feet = [clip.body_names.index(n) for n in clip.foot_bodies]
    contact = clip.foot_contact
    height = low["feet"]                                            # (T, F) lowest point of each foot
    vel = np.gradient(clip.body_pos[:, feet, :2], clip.dt, axis=0)
    speed = np.linalg.norm(vel, axis=-1)
    acc = np.diff(clip.joint_pos, n=2, axis=0) / clip.dt ** 2
    return {"frames": clip.num_frames, "seconds": round(clip.duration, 2), "loop": clip.loop,
            "penetration_cm": round(100 * max(0.0, -float(low["all"].min())), 2),
            "contact_float_mean_cm": round(100 * float(np.clip(height[contact], 0, None).mean()), 2) if contact.any() else 0.0,
            "contact_slide_mean_cm_s": round(100 * float(speed[contact].mean()), 1) if contact.any() else 0.0,
            "joint_acc_rms": round(float(np.sqrt(np.mean(acc ** 2))), 1),
            "joint_speed_max": round(float(np.abs(clip.joint_vel).max()), 1)}


def main(argv=None) -> int:
    clips = available_clips()
    keys = ["frames", "seconds", "penetration_cm", "contact_float_mean_cm", "contact_slide_mean_cm_s",
            "joint_acc_rms", "joint_speed_max"]
    print("| motion | clip | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 2) + "|")
    seen = set()
    for dm, bvh in PAIRS:
        rows = ([] if dm in seen else [f"deepmimic/{dm}"]) + [bvh]
        seen.add(dm)
        for name in rows:
            if name not in clips:
                continue
            m = clip_metrics(load_clip(clips[name]))
            print(f"| {dm} | `{name}` | " + " | ".join(str(m[k]) for k in keys) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
