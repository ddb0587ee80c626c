"""Tests for the BVH reader: real files, kinematics conventions, and every error path."""
from __future__ import annotations

import os
import pickle
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

# Test the package source next to this file (nothing is installed in the venv).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bob_retarget.pipeline.bvh import (  # noqa: E402
    CHANNEL_NAMES,
    BvhError,
    BvhJoint,
    BvhMotion,
    euler_to_matrix,
    parse_bvh,
    read_bvh,
)

_REPO = Path(__file__).resolve().parents[3]


def _data_dir() -> Path | None:
    candidates = [os.environ.get("BOB_BVH_DIR"), _REPO / "shared/data/bvh",
                  _REPO.parent / "shared/data/bvh"]
    for c in candidates:
        if c and Path(c, "cmu_walk_02_01.bvh").is_file():
            return Path(c)
    return None


DATA = _data_dir()
needs_data = pytest.mark.skipif(DATA is None, reason="shared BVH data not found "
                                "(set BOB_BVH_DIR to shared/data/bvh)")

# file: (fps, frames, seconds, family), from shared/data/README.md
TABLE = {
    "cmu_walk_02_01.bvh": (120, 344, 2.87, "cmu-mb"),
    "cmu_hop_turnaround_01_01.bvh": (120, 2752, 22.93, "cmu-mb"),
    "cmu_mjstyle_walk_131_01.bvh": (120, 994, 8.28, "cmu-max"),
    "cmu_jumpingjacks_14_14seg.bvh": (30, 125, 4.17, "cmu-max"),
    "fair_zombie_walk.bvh": (30, 779, 25.97, "fair"),
    "fair_jump.bvh": (120, 654, 5.46, "fair"),
    "fair_stand_wave_idle.bvh": (120, 839, 7.0, "fair"),
    "mass_walk_cycle.bvh": (120, 132, 1.1, "mass"),
    "mass_run_cycle.bvh": (120, 66, 0.55, "mass"),
    "mass_kick_right.bvh": (120, 231, 1.92, "mass"),
    "mass_backflip.bvh": (120, 199, 1.66, "mass"),
    "mass_cartwheel.bvh": (120, 286, 2.38, "mass"),
    "cmu_backflip_88_01.bvh": (60, 203, 3.38, "cmu-mb"),
    "cmu_jump_spin_kick_88_06.bvh": (60, 231, 3.85, "cmu-mb"),
    "cmu_run_16_35.bvh": (120, 163, 1.36, "cmu-mb"),
    "cmu_dive_roll_127_24.bvh": (120, 340, 2.83, "cmu-mb"),
    "cmu_punching_143_23.bvh": (60, 815, 13.58, "cmu-mb"),
}
FAMILY_JOINTS = {"cmu-mb": 31, "cmu-max": 31, "fair": 27, "mass": 37}
CMU_UNIT = 0.056444  # metres per CMU unit (README)

_cache: dict[str, BvhMotion] = {}


def load(name: str) -> BvhMotion:
    if name not in _cache:
        _cache[name] = read_bvh(DATA / name)
    return _cache[name]


def naive_frames(text: str) -> np.ndarray:
    """Independent, slow reference: every line after 'Frame Time' through float()."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    start = next(i for i, ln in enumerate(lines) if ln.strip().startswith("Frame Time")) + 1
    return np.array([[float(v) for v in ln.split()] for ln in lines[start:] if ln.strip()])


# --------------------------------------------------------------------------- real data
@needs_data
def test_table_lists_every_shared_file():
    assert sorted(p.name for p in DATA.glob("*.bvh")) == sorted(TABLE)


@needs_data
@pytest.mark.parametrize("name", sorted(TABLE))
def test_shared_file_parses_with_readme_facts(name):
    fps, frames, seconds, family = TABLE[name]
    m = load(name)
    assert m.num_frames == frames
    assert m.fps == pytest.approx(fps, rel=2e-3)
    assert m.duration == pytest.approx(seconds, abs=0.006)
    assert m.num_joints == FAMILY_JOINTS[family]
    assert m.channels.shape == (frames, 6 + 3 * (m.num_joints - 1))
    assert m.channels.dtype == np.float64
    assert m.source == str(DATA / name)
    root = m.joints[0]
    assert root.parent == -1 and all(j.parent >= 0 for j in m.joints[1:])
    assert root.position_axes == "XYZ"
    assert all(not j.has_position_channels for j in m.joints[1:])
    # every leaf carries an End Site in these files
    leaves = [i for i in range(m.num_joints) if not m.children(i)]
    assert set(leaves) <= set(m.end_site_joints.tolist())


@needs_data
@pytest.mark.parametrize("name", sorted(TABLE))
def test_channel_matrix_is_exactly_the_file_text(name):
    m = load(name)
    ref = naive_frames((DATA / name).read_text())
    assert np.array_equal(m.channels, ref)


@needs_data
def test_family_channel_orders_and_names():
    mb = load("cmu_walk_02_01.bvh")
    assert mb.joints[0].channels == ("Xposition", "Yposition", "Zposition",
                                     "Zrotation", "Yrotation", "Xrotation")
    assert {j.rotation_order for j in mb.joints} == {"ZYX"}
    assert mb.joint_names[:6] == ("Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot",
                                  "LeftToeBase")
    assert np.allclose(mb.joint("LeftToeBase").end_site, [0, 0, 1.11249])
    assert mb.joint("Hips").end_site is None

    mx = load("cmu_mjstyle_walk_131_01.bvh")
    orders = Counter(j.rotation_order for j in mx.joints)
    assert orders == {"ZYX": 19, "ZXY": 12}  # root included in ZYX
    assert {"LeftHip", "LeftKnee", "lowerback", "Chest2", "LeftCollar"} <= set(mx.joint_names)

    fair = load("fair_jump.bvh")
    assert fair.joints[0].channels[3:] == ("Xrotation", "Yrotation", "Zrotation")
    yxz = [j.name for j in fair.joints if j.rotation_order == "YXZ"]
    assert yxz == ["RightHandThumb1", "LeftHandThumb1"]
    assert Counter(j.rotation_order for j in fair.joints)["XYZ"] == 25

    mass = load("mass_walk_cycle.bvh")
    assert {j.rotation_order for j in mass.joints} == {"ZXY"}
    assert sum(n.endswith("_RIGMESH") for n in mass.joint_names) == 16
    assert mass.joints[0].name == "Character1_Hips"
    assert np.allclose(mass.joints[0].offset, [-32.577, 102.068, -114.726])
    # the kick file names its helper joints without the _RIGMESH suffix
    kick = load("mass_kick_right.bvh")
    assert "L_Radius" in kick.joint_names and "L_Radius_RIGMESH" not in kick.joint_names


@needs_data
def test_mass_right_helpers_are_read_as_written():
    # Upstream quirk, kept faithfully: MASS's right-arm helper offsets point at
    # the LEFT helper's place (mirror-image bug). Later stages must ignore helpers.
    m = load("mass_walk_cycle.bvh")
    assert m.joint("R_Radius_RIGMESH").offset[0] == pytest.approx(104.095)
    rest = m.rest_pose_positions()
    assert np.allclose(rest[m.joint_index("R_Radius_RIGMESH")],
                       rest[m.joint_index("L_Radius_RIGMESH")], atol=0.01)


@needs_data
@pytest.mark.parametrize("name,row,joint,channel", [
    # README says frames 85 / 448 / 12: those count from 0 after the added
    # T-pose frame, so in channel rows (T-pose = row 0) they are one later.
    ("cmu_run_16_35.bvh", 86, "LThumb", "Yrotation"),
    ("cmu_punching_143_23.bvh", 449, "LeftFingerBase", "Yrotation"),
    ("cmu_jump_spin_kick_88_06.bvh", 13, "LeftToeBase", "Xrotation"),
])
def test_single_frame_glitches_are_read_faithfully(name, row, joint, channel):
    m = load(name)
    col = m.channels[:, m.column(joint, channel)]
    before, glitch, after = col[row - 1:row + 2]
    assert abs(glitch - before) > 10 and abs(glitch - after) > 10
    assert abs(after - before) < 3
    pose = m.forward_kinematics()
    assert np.isfinite(pose.positions).all()


@needs_data
@pytest.mark.parametrize("name", sorted(TABLE))
def test_bone_lengths_constant_over_frames(name):
    m = load(name)
    p = m.global_positions()
    lengths = np.linalg.norm(p[:, 1:] - p[:, m.parents[1:]], axis=-1)
    expected = np.linalg.norm(m.offsets[1:], axis=-1)
    assert np.abs(lengths - expected).max() < 1e-9
    # rotations stay orthonormal through the whole chain
    R = m.forward_kinematics(frames=slice(0, None, 25)).rotations
    assert np.abs(R @ np.swapaxes(R, -1, -2) - np.eye(3)).max() < 1e-12
    # End Sites sit at their offset's distance from their joint in every frame
    e = m.end_site_positions()
    d = np.linalg.norm(e - p[:, m.end_site_joints], axis=-1)
    assert np.abs(d - np.linalg.norm(m.end_site_offsets, axis=-1)).max() < 1e-9


def _extremes(m: BvhMotion, up: int, joints=None):
    p = m.global_positions()
    idx = np.arange(m.num_joints) if joints is None else np.array(joints)
    h = p[:, idx, up]
    names = np.array(m.joint_names)[idx]
    return names[np.argmin(h, axis=1)], names[np.argmax(h, axis=1)], p


@needs_data
def test_fk_cmu_walk_feet_lowest_head_highest_in_y():
    m = load("cmu_walk_02_01.bvh")
    lowest, highest, p = _extremes(m, up=1)
    assert set(lowest) <= {"LeftToeBase", "RightToeBase", "LeftFoot", "RightFoot"}
    assert set(highest) == {"Head"}
    height = (p[:, m.joint_index("Head"), 1] - p[:, :, 1].min(axis=1)) * CMU_UNIT
    assert 1.2 < height.mean() < 1.9          # metres, human-sized
    hips = p[:, 0]
    travel = np.linalg.norm(hips[-1, [0, 2]] - hips[1, [0, 2]]) * CMU_UNIT
    assert travel > 1.5                       # it walks: ~2.9 s at ~1 m/s
    assert np.ptp(hips[:, 1]) * CMU_UNIT < 0.15   # at a steady height


@needs_data
def test_fk_other_families_up_axes():
    _, highest, _ = _extremes(load("cmu_hop_turnaround_01_01.bvh"), up=1)
    assert set(highest) == {"Head"}
    mass = load("mass_walk_cycle.bvh")            # Y-up; helper joints excluded
    core = [i for i, n in enumerate(mass.joint_names) if n.startswith("Character1_")]
    lowest, highest, _ = _extremes(mass, up=1, joints=core)
    assert set(lowest) <= {"Character1_LeftToeBase", "Character1_RightToeBase"}
    assert set(highest) == {"Character1_Head"}
    fair = load("fair_zombie_walk.bvh")            # Z-up
    lowest, highest, _ = _extremes(fair, up=2)
    assert set(lowest) <= {"LeftToeBase", "RightToeBase"}
    assert np.mean(highest == "Head") > 0.9


@needs_data
def test_rest_pose_and_position_channels_replace_offset():
    m = load("mass_walk_cycle.bvh")   # root OFFSET is far from zero
    rest = m.rest_pose_positions()
    for i, j in enumerate(m.joints):
        assert np.allclose(rest[i], (rest[j.parent] if j.parent >= 0 else 0) + j.offset)
    zero = np.zeros((2, m.num_channels))
    assert np.allclose(m.with_channels(zero).global_positions()[0], rest - m.joints[0].offset)
    zero[:, :3] = m.joints[0].offset  # root position channels hold the absolute position
    assert np.allclose(m.with_channels(zero).global_positions(), rest)
    assert np.allclose(m.rest_end_site_positions(),
                       rest[m.end_site_joints] + m.end_site_offsets)


@needs_data
def test_frame_selection_matches_full_computation():
    m = load("cmu_walk_02_01.bvh")
    full = m.forward_kinematics()
    for sel, ref in [([5, 100, 7], [5, 100, 7]), (slice(10, 20, 3), slice(10, 20, 3)),
                     (42, [42]), (np.array([343]), [343])]:
        part = m.forward_kinematics(frames=sel)
        assert np.array_equal(part.positions, full.positions[ref])
        assert np.array_equal(part.rotations, full.rotations[ref])
    assert m.local_rotations(3).shape == (1, 31, 3, 3)
    assert m.local_translations([1, 2]).shape == (2, 31, 3)


@needs_data
def test_line_endings_do_not_matter():
    text = (DATA / "cmu_walk_02_01.bvh").read_text()
    lf = text.replace("\r\n", "\n")
    ref = parse_bvh(lf)
    for variant in (lf.replace("\n", "\r\n"), lf.replace("\n", "\r"), lf + "\n\n  \n"):
        m = parse_bvh(variant)
        assert np.array_equal(m.channels, ref.channels)
        assert np.array_equal(m.offsets, ref.offsets)
        assert m.joint_names == ref.joint_names


# --------------------------------------------------------------------------- hand-made files
# Line numbers matter below: keep BASE's lines where they are.
BASE = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 2 0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 0 0 0 0 0 0 0 0
1 2 3 10 20 30 40 50 60
0 0 0 90 0 0 0 0 0
"""


def edit(text: str, line: int, new: str) -> str:
    """Replace 1-based line ``line`` (the new text may hold several lines)."""
    lines = text.split("\n")
    lines[line - 1] = new
    return "\n".join(lines)


def head(text: str, n: int) -> str:
    return "\n".join(text.split("\n")[:n]) + "\n"


def test_base_file_structure():
    m = parse_bvh(BASE)
    assert m.joint_names == ("Hips", "Chest")
    assert m.parents.tolist() == [-1, 0]
    assert m.joints[1].channels == ("Xrotation", "Yrotation", "Zrotation")
    assert m.joints[0].rotation_order == "ZXY" and m.joints[1].rotation_order == "XYZ"
    assert m.joints[1].channel_start == 6 and m.joints[1].columns == slice(6, 9)
    assert m.joints[1].line == 6
    assert m.end_site_joints.tolist() == [1]
    assert np.array_equal(m.joints[1].end_site, [0, 1, 0])
    assert m.joints[0].end_site is None
    assert m.frame_time == 0.0333333 and m.num_frames == 3
    assert m.column("Chest", "Yrotation") == 7 and m.column(0, "zrotation") == 3
    assert m.column_labels[4] == ("Hips", "Xrotation")
    assert np.array_equal(m.joint_channels("Chest")[1], [40, 50, 60])
    assert m.children("Hips") == (1,) and m.children(1) == ()
    assert np.array_equal(m.rest_pose_positions(), [[0, 0, 0], [0, 2, 0]])
    assert "frames=3" in repr(m)


def test_fk_matches_scipy_for_zxy_root_and_xyz_child():
    m = parse_bvh(BASE)
    pose = m.forward_kinematics()
    # frame 1: root ZXY (10, 20, 30) at (1, 2, 3); child XYZ (40, 50, 60)
    R_root = Rotation.from_euler("ZXY", [10, 20, 30], degrees=True).as_matrix()
    R_chest = R_root @ Rotation.from_euler("XYZ", [40, 50, 60], degrees=True).as_matrix()
    chest = np.array([1, 2, 3]) + R_root @ [0, 2, 0]
    tip = chest + R_chest @ [0, 1, 0]
    assert np.allclose(pose.positions[1], [[1, 2, 3], chest], atol=1e-12)
    assert np.allclose(pose.rotations[1], [R_root, R_chest], atol=1e-12)
    assert np.allclose(m.end_site_positions(pose)[1, 0], tip, atol=1e-12)
    # frame 2: a pure 90 deg turn about Z, checkable by hand
    assert np.allclose(pose.positions[2], [[0, 0, 0], [-2, 0, 0]], atol=1e-12)
    assert np.allclose(m.end_site_positions(pose)[2, 0], [-3, 0, 0], atol=1e-12)
    # frame 0: rest pose
    assert np.allclose(pose.positions[0], m.rest_pose_positions())


def test_channel_order_changes_the_result():
    """Same numbers in the columns, different declared order -> scipy of that order."""
    angles = [40, 50, 60]
    out = {}
    for order in ("XYZ", "ZXY", "ZYX", "YXZ"):
        decl = " ".join(f"{a}rotation" for a in order)
        m = parse_bvh(edit(BASE, 9, f"\t\tCHANNELS 3 {decl}"))
        tip = m.end_site_positions()[1, 0]
        R_root = Rotation.from_euler("ZXY", [10, 20, 30], degrees=True)
        R = R_root * Rotation.from_euler(order, angles, degrees=True)
        chest = np.array([1, 2, 3]) + R_root.apply([0, 2, 0])
        assert np.allclose(tip, chest + R.apply([0, 1, 0]), atol=1e-12)
        out[order] = tip
    tips = np.array(list(out.values()))
    assert np.min(np.linalg.norm(tips[:, None] - tips[None], axis=-1)
                  + np.eye(len(tips)) * 9) > 0.05   # all four orders disagree


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                                   "XYX", "ZXZ", "X", "Y", "Z", "YX", "ZX"])
def test_euler_to_matrix_matches_scipy_intrinsic(order):
    rng = np.random.default_rng(len(order) * 7 + ord(order[0]))
    a = rng.uniform(-720, 720, size=(4, 5, len(order)))
    a[0, 0] = [0.0, 90.0, 180.0][:len(order)]
    ref = Rotation.from_euler(order, a.reshape(-1, len(order)), degrees=True).as_matrix()
    assert np.abs(euler_to_matrix(a, order).reshape(-1, 3, 3) - ref).max() < 1e-14
    assert euler_to_matrix(np.zeros((2, 0)), "").shape == (2, 3, 3)
    with pytest.raises(ValueError):
        euler_to_matrix(a, order + "X")


def test_rotation_channel_subsets():
    text = head(edit(BASE, 9, "\t\tCHANNELS 2 Yrotation Xrotation"), 18)
    m = parse_bvh(text + "0 0 0 0 0 0 0 0\n1 2 3 10 20 30 40 50\n0 0 0 90 0 0 0 0\n")
    R = m.local_rotations()[1, 1]
    assert np.allclose(R, Rotation.from_euler("YX", [40, 50], degrees=True).as_matrix())
    one = parse_bvh(edit(BASE, 9, "\t\tCHANNELS 3 Xposition Zrotation Yposition")
                    .replace("40 50 60", "7 30 9"))
    assert one.joints[1].rotation_order == "Z" and one.joints[1].position_axes == "XY"
    assert np.allclose(one.local_rotations()[1, 1], euler_to_matrix([30], "Z"))
    assert np.allclose(one.local_translations()[1, 1], [7, 9, 0])   # Z from OFFSET


SIX_CHANNEL_CHILD = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Slider
  {
    OFFSET 0 5 0
    CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
    JOINT Tip
    {
      OFFSET 1 0 0
      CHANNELS 3 Zrotation Yrotation Xrotation
      End Site
      {
        OFFSET 0 0 1
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
10 0 0 0 0 0   1 2 3   0 0 0     0 0 0
10 0 0 90 0 0  0 3 0   0 0 90    0 0 0
"""


def test_six_channel_child_joint():
    m = parse_bvh(SIX_CHANNEL_CHILD)
    assert m.joints[1].has_position_channels and m.num_channels == 15
    t = m.local_translations()
    assert np.array_equal(t[:, 1], [[1, 2, 3], [0, 3, 0]])      # channels replace OFFSET
    assert np.array_equal(t[:, 2], [[1, 0, 0], [1, 0, 0]])
    p = m.global_positions()
    assert np.allclose(p[0], [[10, 0, 0], [11, 2, 3], [12, 2, 3]])
    # frame 1: root yaw 90 about Z moves the slider to (10-3, 0, 0); the slider's
    # own ZYX (0, 0, 90) is a roll about X, which leaves Tip's +X offset alone.
    Rz = euler_to_matrix([90], "Z")
    slider = np.array([10, 0, 0]) + Rz @ [0, 3, 0]
    R_slider = Rz @ euler_to_matrix([0, 0, 90], "ZYX")
    assert np.allclose(p[1], [[10, 0, 0], slider, slider + R_slider @ [1, 0, 0]], atol=1e-12)
    assert np.allclose(m.end_site_positions()[1, 0],
                       slider + R_slider @ [1, 0, 0] + R_slider @ [0, 0, 1], atol=1e-12)
    # bone lengths change when a child joint translates
    length = np.linalg.norm(p[:, 1] - p[:, 0], axis=-1)
    assert not np.isclose(length[0], length[1])
    # ... and the bone the rest of the pipeline sees is the channels' (median), not the OFFSET
    assert np.allclose(m.median_translations()[1], [0.5, 2.5, 1.5])
    assert np.allclose(m.bone_lengths(), [0.0, np.linalg.norm([0.5, 2.5, 1.5]), 1.0])
    assert np.allclose(m.rest_pose_positions()[1], [0, 5, 0])          # the zero pose: OFFSETs only


def test_lenient_but_unambiguous_formatting():
    text = """hierarchy
ROOT  Bip01 Pelvis {
   offset 0 0 0
   channels 6 XPOSITION yposition Zposition zrotation Xrotation Yrotation
   JOINT Bip01 L Thigh {
      OFFSET 0 -1 0   CHANNELS 3 Zrotation Xrotation Yrotation
      End site { OFFSET 0 -2 0 }
   }
}
ROOT Prop
{
  OFFSET 5 0 0
  CHANNELS 0
}
motion

Frames:\t2
Frame Time:0.5

1 2 3 0 0 0 0 0 0\t
\t1 2 3 0 0 90 0 0 0

"""
    m = parse_bvh(text)
    assert m.joint_names == ("Bip01 Pelvis", "Bip01 L Thigh", "Prop")
    assert m.parents.tolist() == [-1, 0, -1]
    assert m.joints[0].channels[:3] == ("Xposition", "Yposition", "Zposition")
    assert set(m.joints[0].channels) <= set(CHANNEL_NAMES)
    assert np.array_equal(m.joints[1].end_site, [0, -2, 0])
    assert m.fps == 2.0 and m.num_frames == 2
    p = m.global_positions()
    assert np.allclose(p[1, 1], [1, 2, 3] + euler_to_matrix([90], "Y") @ [0, -1, 0])
    assert np.allclose(p[:, 2], [[5, 0, 0], [5, 0, 0]])


def test_arrays_are_read_only_and_with_channels_validates():
    m = parse_bvh(BASE)
    with pytest.raises(ValueError):
        m.channels[0, 0] = 1.0
    with pytest.raises(ValueError):
        m.joints[0].offset[0] = 1.0
    cleaned = m.channels.copy()
    cleaned[1, 3] = 0.0
    m2 = m.with_channels(cleaned)
    assert m2.channels[1, 3] == 0 and m.channels[1, 3] == 10
    with pytest.raises(ValueError):
        m.with_channels(np.zeros((3, 8)))
    with pytest.raises(ValueError):
        m.with_channels(np.zeros((0, 9)))
    with pytest.raises(KeyError):
        m.joint_index("Nope")
    with pytest.raises(KeyError):
        m.column("Chest", "Xposition")
    with pytest.raises(ValueError):
        BvhJoint("J", -1, [0, 0, 0], ("Wrotation",), 0)


# --------------------------------------------------------------------------- errors
ERROR_CASES = [
    # id, text, line, fragments expected in the message
    ("empty", "", 1, ["empty file"]),
    ("blank", "\n   \n\t\n", 1, ["empty file"]),
    ("no-hierarchy", BASE.split("\n", 1)[1], 1, ["missing HIERARCHY", "'ROOT'"]),
    ("no-root", "HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n", 2, ["missing ROOT"]),
    ("joint-first", edit(BASE, 2, "JOINT Hips"), 2, ["missing ROOT"]),
    ("no-motion-eof", head(BASE, 15), 15, ["missing MOTION"]),
    ("no-motion-typo", edit(BASE, 16, "MOTON"), 16, ["unexpected 'MOTON'"]),
    ("missing-close-brace", edit(BASE, 14, ""), 16, ["'Hips'", "line 2", "missing '}'"]),
    ("extra-close-brace", edit(BASE, 15, "} }"), 15, ["unexpected '}'", "unbalanced"]),
    ("extra-open-brace", edit(BASE, 8, "{ OFFSET 0 2 0"), 8, ["unexpected '{'", "'Chest'"]),
    ("missing-open-brace", edit(BASE, 7, ""), 8, ["expected '{'", "'Chest'", "line 6"]),
    ("eof-in-hierarchy", head(BASE, 9), 9, ["end of file", "'Chest'", "never closed"]),
    ("unknown-channel", edit(BASE, 9, "\t\tCHANNELS 3 Xrotation Wrotation Zrotation"), 9,
     ["unknown channel name 'Wrotation'", "'Chest'"]),
    ("channel-count", edit(BASE, 9, "\t\tCHANNELS 4 Xrotation Yrotation Zrotation"), 9,
     ["declares 4", "lists 3", "'Chest'"]),
    ("channel-no-count", edit(BASE, 9, "\t\tCHANNELS Xrotation Yrotation Zrotation"), 9,
     ["channel count", "'Chest'"]),
    ("channel-twice", edit(BASE, 9, "\t\tCHANNELS 3 Xrotation Xrotation Zrotation"), 9,
     ["Xrotation listed twice", "'Chest'"]),
    ("no-channels", edit(BASE, 9, ""), 10, ["before the joint's CHANNELS", "'Chest'"]),
    ("offset-short", edit(BASE, 8, "\t\tOFFSET 0 2"), 8, ["OFFSET needs 3 values, found 2",
                                                          "'Chest'"]),
    ("offset-long", edit(BASE, 8, "\t\tOFFSET 0 2 0 1"), 8, ["OFFSET needs 3 values, found 4"]),
    ("offset-then-keyword", edit(BASE, 8, "\t\tOFFSET 0 2 CHANNELS 1 Xrotation"), 8,
     ["OFFSET needs 3 values, found 2"]),
    ("offset-text", edit(BASE, 8, "\t\tOFFSET 0 two 0"), 8, ["not a number", "'two'"]),
    ("offset-nan", edit(BASE, 8, "\t\tOFFSET 0 nan 0"), 8, ["non-finite", "'Chest'"]),
    ("duplicate-joint", edit(BASE, 6, "\tJOINT Hips"), 6,
     ["duplicate joint name 'Hips'", "line 2"]),
    ("nameless-joint", edit(BASE, 6, "\tJOINT"), 6, ["without a joint name"]),
    ("joint-outside-root", edit(BASE, 16, "JOINT Stray\n{"), 16, ["outside any ROOT"]),
    ("frame-too-few", edit(BASE, 20, "1 2 3 10 20 30 40 50"), 20,
     ["frame 1", "too few", "expected 9, found 8"]),
    ("frame-too-many", edit(BASE, 20, "1 2 3 10 20 30 40 50 60 70"), 20,
     ["too many", "expected 9, found 10"]),
    ("truncated", head(BASE, 20), 20, ["truncated", "'Frames: 3'", "line 17",
                                       "only 2 frame lines"]),
    ("truncated-mid-line", head(BASE, 19) + "1 2 3 10", 20,
     ["truncated", "only 2 frame lines", "4 of 9 values"]),
    ("no-frame-lines", head(BASE, 18), 18, ["truncated", "only 0 frame lines"]),
    ("extra-frame-line", BASE + "0 0 0 0 0 0 0 0 0\n", 22, ["more frame lines", "4 found"]),
    ("value-text", edit(BASE, 20, "1 2 3 10 abc 30 40 50 60"), 20,
     ["not a number 'abc'", "value 5 of 9", "'Hips' Xrotation"]),
    ("value-comma", edit(BASE, 21, "0 0 0 90 0 0 0 1,5 0"), 21,
     ["not a number '1,5'", "'Chest' Yrotation"]),
    ("value-nan", edit(BASE, 21, "0 0 0 90 0 0 nan 0 0"), 21,
     ["non-finite value 'nan'", "'Chest' Xrotation"]),
    ("value-inf", edit(BASE, 19, "-inf 0 0 0 0 0 0 0 0"), 19, ["non-finite value '-inf'"]),
    ("value-overflow", edit(BASE, 19, "0 1e999 0 0 0 0 0 0 0"), 19, ["non-finite", "1e999"]),
    ("zero-frames", head(edit(BASE, 17, "Frames: 0"), 18), 17, ["zero frames"]),
    ("negative-frames", edit(BASE, 17, "Frames: -3"), 17, ["non-negative integer", "'-3'"]),
    ("fractional-frames", edit(BASE, 17, "Frames: 2.5"), 17, ["non-negative integer"]),
    ("no-frames-line", edit(BASE, 17, ""), 18, ["expected 'Frames: <count>'"]),
    ("eof-after-motion", head(BASE, 16), 16, ["end of file", "Frames"]),
    ("frame-time-zero", edit(BASE, 18, "Frame Time: 0"), 18, ["frame time must be positive"]),
    ("frame-time-negative", edit(BASE, 18, "Frame Time: -0.01"), 18, ["must be positive"]),
    ("frame-time-text", edit(BASE, 18, "Frame Time: fast"), 18, ["must be a number", "'fast'"]),
    ("frame-time-nan", edit(BASE, 18, "Frame Time: nan"), 18, ["must be a number"]),
    ("no-frame-time", edit(BASE, 18, ""), 19, ["expected 'Frame Time: <seconds>'"]),
    ("second-end-site", edit(BASE, 13, "\t\t}\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}"),
     14, ["second End Site", "line 10"]),
]


@pytest.mark.parametrize("text,line,fragments", [c[1:] for c in ERROR_CASES],
                         ids=[c[0] for c in ERROR_CASES])
def test_error_names_line_and_cause(text, line, fragments):
    with pytest.raises(BvhError) as info:
        parse_bvh(text, source="case.bvh")
    err = info.value
    msg = str(err)
    assert msg.startswith(f"case.bvh, line {line}: "), msg
    assert err.line == line and err.source == "case.bvh"
    for frag in fragments:
        assert frag in msg, msg


def test_error_carries_joint_and_survives_pickle():
    with pytest.raises(BvhError) as info:
        parse_bvh(edit(BASE, 9, "\t\tCHANNELS 3 Xrotation Qrotation Zrotation"), "x.bvh")
    err = info.value
    assert isinstance(err, ValueError) and err.joint == "Chest"
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) and again.line == 9 and again.joint == "Chest"
    with pytest.raises(BvhError) as info:
        parse_bvh(edit(BASE, 21, "0 0 0 90 0 0 0 0 nan"))
    assert info.value.joint == "Chest" and "<string>, line 21" in str(info.value)


def test_read_bvh_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text(edit(BASE, 20, "1 2 3 10 20 30 40 50"))
    with pytest.raises(BvhError, match=rf"^{repr(str(bad))[1:-1]}, line 20: "):
        read_bvh(bad)
    with pytest.raises(FileNotFoundError):
        read_bvh(tmp_path / "missing.bvh")
    latin = tmp_path / "latin.bvh"
    latin.write_bytes(BASE.replace("Chest", "Brust\xe9").encode("latin-1"))
    assert read_bvh(latin).joint_names[1] == "Brust\xe9"


@needs_data
def test_truncated_copy_of_real_file(tmp_path):
    lines = (DATA / "cmu_walk_02_01.bvh").read_text().split("\n")
    assert lines[185].startswith("Frames: 344")       # line 186; frames start at 188
    cut = tmp_path / "walk_cut.bvh"
    cut.write_text("\n".join(lines[:287]) + "\n")     # header + 100 frames
    with pytest.raises(BvhError) as info:
        read_bvh(cut)
    msg = str(info.value)
    assert msg.startswith(f"{cut}, line 287: truncated file: 'Frames: 344' (line 186)"), msg
    assert "only 100 frame lines" in msg
    half = tmp_path / "walk_half.bvh"
    raw = (DATA / "cmu_walk_02_01.bvh").read_bytes()
    half.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(BvhError, match=r"truncated file.*of 96 values"):
        read_bvh(half)


@needs_data
def test_every_prefix_of_a_real_file_is_rejected():
    text = (DATA / "cmu_run_16_35.bvh").read_text()
    last_line_start = text.rstrip().rfind("\n")
    cuts = np.linspace(1, last_line_start, 40).astype(int)
    cuts = np.concatenate([cuts, [text.index("MOTION"), text.index("Frame Time"),
                                  text.index("End Site") + 3]])
    for k in cuts:
        with pytest.raises(BvhError):
            parse_bvh(text[:k])


@needs_data
def test_corrupt_value_in_real_file_is_located():
    text = (DATA / "cmu_punching_143_23.bvh").read_text()
    lines = text.split("\n")
    m = load("cmu_punching_143_23.bvh")
    rng = np.random.default_rng(5)
    for _ in range(4):
        row = int(rng.integers(0, m.num_frames))
        col = int(rng.integers(0, m.num_channels))
        lineno = 188 + row
        toks = lines[lineno - 1].split()
        toks[col] = "12.3.4"
        broken = "\n".join(lines[:lineno - 1] + [" ".join(toks)] + lines[lineno:])
        with pytest.raises(BvhError) as info:
            parse_bvh(broken, "punch.bvh")
        jn, cn = m.column_labels[col]
        assert str(info.value).startswith(f"punch.bvh, line {lineno}: frame {row}, "
                                          f"value {col + 1} of 96 (joint {jn!r} {cn})")
