"""Metamorphic tests: the same motion written as another rig retargets to the same clip.

Shipped takes are re-expressed (`rigs.py`) as the rigs a new user brings: bones
along their parent's local X with the rest rotations compensated in the motion
(the zero pose a straight line), an A-pose rest, a random rest rotation per
joint, other channel orders, 6 channels on every joint (OFFSETs zero: only the
channels carry the bones), centimetres or inches, Y up turned to Z up (or Z to
Y), and all of them at once. Each file is written as BVH text and read back.
The retargeted clip must match the original rig's within 1 cm on every body's
position and 1 deg on every hinge, and pass the quality gate. A straight
limb's twist and a foot's roll are settled by the motion (`bob_retarget.pipeline.rest`):
the same way in every rig, so they match too.

Before this was built (rest alignment from the zero pose) these rigs moved the
clip by up to 100+ cm and 180 deg (docs/retargeting.md has the numbers).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bob_retarget.data import bvh_path
from bob_retarget.pipeline.bvh import read_bvh
from bob_retarget.pipeline.retarget import retarget_motion
from bob_retarget.pipeline.skeletons import SIDES, resolve_mapping
from bob_retarget.pipeline.units import detect_frame

import rigs

POS_TOL_CM = 1.0
ANGLE_TOL_DEG = 1.0
# A walk, a flip (its left foot half-turned for part of the take), a standing
# idle (straight knees: no hinge to find), a kick (a knee that twists, an elbow
# that wobbles off its hinge); CMU, FAIR (Z up) and MASS rigs. At most 3 s each.
TAKES = ("cmu_walk_02_01", "cmu_backflip_88_01", "fair_stand_wave_idle", "mass_kick_right")
VARIANTS = ("bones along local X", "A-pose", "random rest rotations", "other channel orders", "6 channels",
            "centimetres", "inches", "up axis turned", "the issue's rig", "all at once")


def _take(stem: str):
    motion = read_bvh(bvh_path(stem))
    return motion.with_channels(motion.channels[: min(motion.num_frames, 361)])


def _rig_kwargs(motion, variant: str) -> dict:
    mapping = resolve_mapping(motion)
    frame = detect_frame(motion, mapping)
    rest = motion.rest_pose_positions()               # the shipped rigs' zero pose is a T-pose
    idx = {k: motion.joint_index(v) for k, v in mapping.links.items()}
    up = rest[idx["head"]] - 0.5 * (rest[idx["left_foot"]] + rest[idx["right_foot"]])
    up /= np.linalg.norm(up)
    forward = np.cross(rest[idx["left_thigh"]] - rest[idx["right_thigh"]], up)
    forward /= np.linalg.norm(forward)
    to = {unit: frame.metres_per_unit / m for unit, m in (("cm", 0.01), ("inch", 0.0254))}
    turn = rigs.turn_up(frame.up.lstrip("-"))
    return {
        "bones along local X": dict(rest=rigs.bones_along_x(motion)),
        "A-pose": dict(rest=rigs.a_pose(motion, {s: mapping.links[f"{s}_upper_arm"] for s in SIDES}, forward, up)),
        "random rest rotations": dict(rest=rigs.random_rests(motion, seed=7)),
        "other channel orders": dict(orders=rigs.random_orders(motion, seed=3)),
        "6 channels": dict(six=True),
        "centimetres": dict(scale=to["cm"]),
        "inches": dict(scale=to["inch"]),
        "up axis turned": dict(world=turn),
        "the issue's rig": dict(rest=rigs.bones_along_x(motion), six=True, scale=to["cm"]),
        "all at once": dict(rest=rigs.random_rests(motion, seed=11), orders=rigs.random_orders(motion, seed=5),
                            six=True, scale=to["inch"], world=turn),
    }[variant]


def _zero_pose_line(motion) -> np.ndarray:
    """Feet -> head in the zero pose (every rotation 0, the bones as the channels have them)."""
    mapping = resolve_mapping(motion)
    t = motion.median_translations()
    pos = np.zeros((motion.num_joints, 3))
    for j, joint in enumerate(motion.joints):
        pos[j] = t[j] if joint.parent < 0 else pos[joint.parent] + t[j]
    idx = {k: motion.joint_index(v) for k, v in mapping.links.items()}
    return pos[idx["head"]] - 0.5 * (pos[idx["left_foot"]] + pos[idx["right_foot"]])


def _is_another_rig(original, rig, variant: str) -> None:
    """The re-expressed file differs from the original where the variant says."""
    if variant in ("bones along local X", "the issue's rig"):
        offsets = rig.median_translations()
        for j, joint in enumerate(rig.joints):         # each joint's first real bone along its local X
            kids = [c for c in rig.children(j) if np.linalg.norm(offsets[c]) > 1e-6]
            if kids:
                assert abs(offsets[kids[0]][0]) / np.linalg.norm(offsets[kids[0]]) > 0.999, joint.name
        a, b = _zero_pose_line(original), _zero_pose_line(rig)
        cos = abs(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))
        assert cos < np.cos(np.radians(45.0)), "the zero pose still stands upright"
    if variant in ("random rest rotations", "all at once"):
        assert not np.allclose(rig.local_rotations(0), original.local_rotations(0), atol=0.1)
    if variant in ("6 channels", "the issue's rig", "all at once"):
        assert all(j.num_channels == 6 for j in rig.joints)
        assert all(np.allclose(j.offset, 0.0) for j in rig.joints if j.parent >= 0)
    if variant in ("other channel orders", "all at once"):
        assert sum(a.rotation_order != b.rotation_order for a, b in zip(rig.joints, original.joints)) > 10


@pytest.fixture(scope="module")
def originals():
    return {stem: retarget_motion(_take(stem), source_path=bvh_path(stem)) for stem in TAKES}


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("stem", TAKES)
def test_another_rig_retargets_to_the_same_clip(originals, stem, variant):
    motion = _take(stem)
    rig = rigs.reexpress(motion, name=f"{stem}.bvh", **_rig_kwargs(motion, variant))
    _is_another_rig(motion, rig, variant)
    result = retarget_motion(rig, source_path=bvh_path(stem))
    base, clip = originals[stem].clip, result.clip
    assert clip.num_frames == base.num_frames
    pos_cm = 100 * np.abs(clip.body_pos - base.body_pos).max()
    angle_deg = np.degrees(np.abs(clip.joint_pos - base.joint_pos).max())
    worst = clip.joint_names[int(np.abs(clip.joint_pos - base.joint_pos).max(axis=0).argmax())]
    assert pos_cm < POS_TOL_CM, f"{variant}: bodies moved {pos_cm:.3f} cm"
    assert angle_deg < ANGLE_TOL_DEG, f"{variant}: {worst} moved {angle_deg:.3f} deg"
    assert result.report["gate"]["passed"], result.report["gate"]["failures"]
    # Straight limbs' twist and the feet's roll were settled by the same rules.
    assert result.clip.provenance["rest_alignment"]["resolved"] == \
        originals[stem].clip.provenance["rest_alignment"]["resolved"]


def test_the_axes_are_found_from_the_motion_in_every_rig(originals):
    """Up, forward and the leg in metres come out the same whatever the file's
    axes, units and zero pose."""
    motion = _take("cmu_walk_02_01")
    rig = rigs.reexpress(motion, **_rig_kwargs(motion, "all at once"))
    original = detect_frame(motion, resolve_mapping(motion))
    turned = detect_frame(rig, replace(resolve_mapping(rig), units="auto"))      # cmu_mb states its unit
    assert (original.up, original.forward) == ("y", "z")
    assert (turned.up, turned.forward) == ("z", "-y")          # the world turned +90 deg about x
    assert turned.units == "inch"
    assert abs(turned.leg_length * turned.metres_per_unit - original.leg_length * original.metres_per_unit) < 1e-6


def test_limbs_that_never_bend_are_settled_the_same_way_in_every_rig():
    """With knees and elbows held dead straight there is no hinge to find: the
    knee axis is taken square to the shin and the foot, the arm hangs untwisted
    from the torso when upright; the same way in a rig with random rest rotations."""
    motion = _take("fair_stand_wave_idle")
    ch = motion.channels.copy()
    for joint in ("LeftLeg", "RightLeg", "LeftForeArm", "RightForeArm"):
        ch[:, motion.joint(joint).columns] = 0.0
    straight = motion.with_channels(ch)
    base = retarget_motion(straight, source_path=bvh_path("fair_stand_wave_idle"))
    resolved = base.clip.provenance["rest_alignment"]["resolved"]
    assert resolved["left_thigh"] == "no knee hinge in the take: knee axis square to the shin and the foot"
    assert resolved["right_upper_arm"] == "no elbow hinge in the take: no twist from the torso when upright"
    knees = [base.clip.joint_names.index(f"{s}_knee") for s in SIDES]
    assert np.degrees(base.clip.joint_pos[:, knees]).max() < 5.0 and base.report["gate"]["passed"]
    rig = retarget_motion(rigs.reexpress(straight, **_rig_kwargs(straight, "random rest rotations")),
                          source_path=bvh_path("fair_stand_wave_idle"))
    assert 100 * np.abs(rig.clip.body_pos - base.clip.body_pos).max() < POS_TOL_CM
    assert np.degrees(np.abs(rig.clip.joint_pos - base.clip.joint_pos).max()) < ANGLE_TOL_DEG
