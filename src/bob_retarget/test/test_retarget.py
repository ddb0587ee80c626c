"""BVH retargeting: every shipped take within the stated targets, and the
behaviours that a broken retargeter gets wrong (knee signs, twist, glitches,
axes and units, bad input)."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bob_description.model import load_bob
from bob_retarget.cli.retarget_cli import main as cli_main
from bob_retarget.clip import load_clip
from bob_retarget.data import bvh_path, shipped_bvh
from bob_retarget.pipeline.bvh import BvhJoint, BvhMotion, read_bvh
from bob_retarget.pipeline.cleaning import clean
from bob_retarget.pipeline.contacts import sole_corners
from bob_retarget.pipeline.plots import draw, knee_flexion_source
from bob_retarget.pipeline.retarget import RetargetError, load_options, retarget_bvh, retarget_motion
from bob_retarget.pipeline.skeletons import load_mapping, recognize, resolve_mapping, shipped_mappings
from bob_retarget.pipeline.units import detect_frame

SHARED = Path(__file__).resolve().parents[4] / "shared" / "data" / "bvh"
STEMS = sorted(shipped_bvh())

# The targets docs/clips.md states (every shipped take).
MAX_PENETRATION_CM = 1.0
MAX_STANCE_FLOAT_CM = 2.0
MAX_SLIDE_MEAN_CM_S = 10.0
MAX_SLIDE_PER_STANCE_CM = 10.0
MAX_EE_MEAN_CM = 5.0


@pytest.fixture(scope="module")
def results():
    return {stem: retarget_bvh(bvh_path(stem)) for stem in STEMS}


def test_all_seventeen_takes_are_shipped_and_match_the_reference_data():
    assert len(STEMS) == 17
    if SHARED.is_dir():
        for stem in STEMS:
            ours = hashlib.sha256(bvh_path(stem).read_bytes()).hexdigest()
            assert ours == hashlib.sha256((SHARED / f"{stem}.bvh").read_bytes()).hexdigest(), stem


@pytest.mark.parametrize("stem", STEMS)
def test_every_take_meets_the_targets(results, stem):
    r = results[stem]
    s = r.report["summary"]
    _, layout, _ = load_bob()
    lo, hi = layout.joint_range.T
    clip = r.clip
    # Checked on the clip itself, not only on the report.
    assert np.all(clip.joint_pos >= lo - 1e-9) and np.all(clip.joint_pos <= hi + 1e-9)
    assert s["limit_violations"] == 0
    assert s["penetration_cm"] <= MAX_PENETRATION_CM
    assert s["stance_float_max_cm"] <= MAX_STANCE_FLOAT_CM
    assert s["stance_slide_mean_cm_s"] <= MAX_SLIDE_MEAN_CM_S
    assert s["stance_slide_per_stance_max_cm"] <= MAX_SLIDE_PER_STANCE_CM
    assert s["ee_error_mean_cm"] <= MAX_EE_MEAN_CM
    assert s["euler_flips_left"] == 0
    assert r.report["gate"]["passed"], r.report["gate"]["failures"]
    assert np.all(np.isfinite(clip.joint_vel)) and np.abs(clip.joint_vel).max() < 40.0
    assert clip.provenance["sha256"] == hashlib.sha256(bvh_path(stem).read_bytes()).hexdigest()
    assert clip.provenance["mapping"] in shipped_mappings()


def _foot_corner_heights(clip, side):
    i = clip.body_names.index(f"{side}_foot")
    _, _, spec = load_bob()
    rot = Rotation.from_quat(clip.body_quat[:, i][:, [1, 2, 3, 0]])
    corners = sole_corners(spec, side)
    return np.stack([clip.body_pos[:, i] + rot.apply(c) for c in corners], axis=1)       # (T, 4, 3)


@pytest.mark.parametrize("stem", ["cmu_walk_02_01", "fair_zombie_walk", "fair_jump", "mass_walk_cycle"])
def test_stance_feet_touch_and_hold(results, stem):
    """Independent of the pipeline's own bookkeeping: wherever the clip's contact
    flag (foot low and slow) holds while the foot stands nearly still (ankle under
    0.3 m/s, a sole corner under 3 cm) for 3+ frames, the sole touches the floor
    (within 1 cm: no hovering stance), and every sole corner that is down
    (within 1 cm) in the middle half of the run moves less than 3 cm while down.
    (A rolling foot changes which corner is down; no corner slides.)"""
    clip = results[stem].clip
    runs = 0
    for k, side in enumerate(clip.foot_bodies):
        pts = _foot_corner_heights(clip, side.replace("_foot", ""))
        i = clip.body_names.index(side)
        still = np.linalg.norm(np.gradient(clip.body_pos[:, i], 1 / clip.fps, axis=0), axis=1) < 0.3
        contact = clip.foot_contact[:, k] & still & (pts[..., 2].min(axis=1) < 0.03)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], contact.astype(int), [0]])))
        for s, e in zip(edges[::2], edges[1::2]):
            if e - s < 3:
                continue
            runs += 1
            assert pts[s:e, :, 2].min() <= 0.01, f"{side} floats over frames {s}-{e}"
            a, b = s + (e - s) // 4, max(e - (e - s) // 4, s + (e - s) // 4 + 1)
            for c in range(4):
                down = pts[a:b, c, 2] <= 0.01
                if down.sum() >= 2:
                    xy = pts[a:b, c, :2][down]
                    travel = np.linalg.norm(xy.max(axis=0) - xy.min(axis=0))
                    assert travel < 0.03, f"{side} corner {c} slides {travel:.3f} m over frames {a}-{b}"
    assert runs >= 2


def test_bent_knees_and_elbows_have_positive_flexion(results):
    walk = results["cmu_walk_02_01"]
    src = knee_flexion_source(walk)
    for side in ("right", "left"):
        t = int(np.argmax(src[side]))                  # the most bent source knee (swing)
        k = walk.clip.joint_names.index(f"{side}_knee")
        assert src[side][t] > np.radians(50)
        assert walk.clip.joint_pos[t, k] > np.radians(45), "a bent knee must give positive flexion"
        assert abs(walk.clip.joint_pos[t, k] - src[side][t]) < np.radians(8)
        # And it bends backward: the ankle lies behind the thigh's line, in the thigh frame.
        names = walk.clip.body_names
        thigh, ankle = names.index(f"{side}_thigh"), names.index(f"{side}_foot")
        R = Rotation.from_quat(walk.clip.body_quat[t, thigh][[1, 2, 3, 0]])
        local = R.inv().apply(walk.clip.body_pos[t, ankle] - walk.clip.body_pos[t, thigh])
        assert local[0] < -0.1
    punch = results["cmu_punching_143_23"].clip
    for side in ("right", "left"):
        e = punch.joint_names.index(f"{side}_elbow")
        assert np.median(punch.joint_pos[:, e]) > np.radians(60), "a guard stance holds the elbows bent"


def _twist_source_bone(motion: BvhMotion, joint: str, child: str, deg: float) -> BvhMotion:
    """Turn a source segment (and everything below it) by `deg` about its own bone axis."""
    j, c = motion.joint(joint), motion.joint(child)
    axis = c.offset / np.linalg.norm(c.offset)
    L = Rotation.from_matrix(motion.local_rotations()[:, motion.joint_index(joint)])
    turned = L * Rotation.from_rotvec(np.radians(deg) * axis)
    ch = motion.channels.copy()
    cols = [j.channel_start + k for k, n in enumerate(j.channels) if n.endswith("rotation")]
    ch[:, cols] = turned.as_euler(j.rotation_order.upper(), degrees=True)
    return motion.with_channels(ch)


@pytest.mark.parametrize("stem,joint,child,link", [
    ("cmu_walk_02_01", "RightUpLeg", "RightLeg", "right_thigh"),             # hip rotation: the shin's twist
    ("cmu_punching_143_23", "RightArm", "RightForeArm", "right_upper_arm"),  # upper arm twist, elbow bent
])
def test_twist_is_carried_over(stem, joint, child, link):
    """Turning the source's thigh (upper arm) 25 deg about its own axis turns Bob's
    thigh (upper arm) by about 25 deg about its own axis: the change between the
    two clips is a rotation about the bone. Rebuilding rotations from bone
    directions would see no change at all."""
    motion = read_bvh(bvh_path(stem))
    motion = motion.with_channels(motion.channels[: min(motion.num_frames, 241)])
    base = retarget_motion(motion, source_path=bvh_path(stem)).clip
    turned = retarget_motion(_twist_source_bone(motion, joint, child, 25.0), source_path=bvh_path(stem)).clip
    i = base.body_names.index(link)
    Rb = Rotation.from_quat(base.body_quat[:, i][:, [1, 2, 3, 0]])
    Rt = Rotation.from_quat(turned.body_quat[:, i][:, [1, 2, 3, 0]])
    change = (Rt * Rb.inv()).as_rotvec()                                   # world frame
    bone = Rb.apply([0.0, 0.0, -1.0])                                      # Bob's limbs point down their -z
    angle = np.degrees(np.linalg.norm(change, axis=1))
    along = np.abs(np.sum(change * bone, axis=1)) / np.maximum(np.linalg.norm(change, axis=1), 1e-9)
    assert 18.0 < np.median(angle) < 32.0, f"{link} turned {np.median(angle):.1f} deg for a 25 deg twist"
    assert np.median(along) > 0.9, "the change must be a turn about the bone itself"


def test_shin_twist_follows_the_source(results):
    for stem in ("cmu_walk_02_01", "fair_zombie_walk", "mass_kick_right"):
        twist = results[stem].report["twist_error_deg"]
        assert twist["right_shin"] < 12 and twist["left_shin"] < 12, (stem, twist)


def test_forearms_bend_in_the_sources_elbow_plane(results):
    """Bob's elbow hinge sits on the source's elbow axis, found from the motion
    (bob_retarget.pipeline.rest): CMU's lies 30 deg off the T-pose's vertical, which a rest
    alignment from the zero pose put into the forearm as 23-27 deg of twist on the
    run and the punches. Now the forearms follow within a degree or two."""
    for stem in ("cmu_run_16_35", "cmu_punching_143_23", "cmu_dive_roll_127_24"):
        twist = results[stem].report["twist_error_deg"]
        assert twist["right_forearm"] < 2.0 and twist["left_forearm"] < 2.0, (stem, twist)
        assert results[stem].clip.provenance["rest_alignment"]["resolved"]["right_forearm"] == \
            "elbow hinge axis over the take"


@pytest.mark.parametrize("stem,row,joint", [("cmu_run_16_35", 86, "LeftFingerBase"),
                                             ("cmu_punching_143_23", 449, "LeftFingerBase"),
                                             ("cmu_jump_spin_kick_88_06", 13, "LeftToeBase")])
def test_known_glitch_frames_are_repaired(stem, row, joint):
    """The data README's glitches, at channel rows 86, 449 and 13 (T-pose = row 0)."""
    raw = read_bvh(bvh_path(stem))
    cleaned, report = clean(raw)
    assert report.tpose_dropped
    assert any(g["joint"] == joint and g["row"] == row for g in report.glitches), report.glitches[:10]

    def deviation(m, t):                                  # t: row of m's channels
        L = Rotation.from_matrix(m.local_rotations(frames=[t - 1, t, t + 1])[:, m.joint_index(joint)])
        mid = Rotation.from_quat(L[[0, 2]].as_quat().mean(axis=0))
        return np.degrees((mid.inv() * L[1]).magnitude())
    assert deviation(raw, row) > 10.0
    assert deviation(cleaned, row - 1) < 3.0              # cleaned rows lost the T-pose


def test_a_glitch_in_a_mapped_joint_does_not_reach_the_clip():
    path = bvh_path("cmu_run_16_35")
    motion = read_bvh(path)
    bad = motion.channels.copy()
    row = 1 + 4 * 20                                      # T-pose + a frame the 30 fps clip samples
    bad[row, motion.column("RightLeg", "Xrotation")] += 45.0
    bad[row, motion.column("RightLeg", "Zrotation")] -= 30.0
    glitched = motion.with_channels(bad)
    base = retarget_motion(motion, source_path=path).clip
    fixed = retarget_motion(glitched, source_path=path).clip
    kept = retarget_motion(glitched, source_path=path, options=load_options(overrides={"clean.glitches": False})).clip
    k = base.joint_names.index("right_knee")
    assert abs(kept.joint_pos[20, k] - base.joint_pos[20, k]) > np.radians(15)   # it would reach it
    assert np.abs(fixed.joint_pos[:, k] - base.joint_pos[:, k]).max() < np.radians(3)


def test_cmu_backflip_foot_half_turn_is_undone(results):
    """CMU 88_01's left foot turns half a turn about its toe line from row 76 on
    (127 of 202 rows). Without a zero pose to trust, the minority part is turned
    to match the rest (rows 1-75); either way the take is consistent, and the
    foot's rest alignment is then read from it: no ankle clamped, the foot
    follows its source bone within a few degrees."""
    r = results["cmu_backflip_88_01"]
    flips = r.report["cleaning"]["twist_flips"]
    assert len(flips) == 1 and flips[0]["joint"] == "LeftFoot"
    assert (flips[0]["first_row"], flips[0]["last_row"]) == (1, 75)
    assert not r.report["joint_limits"]["clamped_deg"].get("left_ankle_z")
    assert r.report["orientation_error_deg"]["left_foot"] < 8.0


def test_family_mappings_equal_what_recognition_finds():
    for stem in STEMS:
        motion = read_bvh(bvh_path(stem))
        chosen = resolve_mapping(motion)
        assert chosen.name in shipped_mappings()
        assert recognize(motion).links == chosen.links, stem


def test_recognition_of_other_naming_schemes():
    """CMU's skeleton renamed to Mixamo, 3ds Max Biped and Unreal names maps to the same bones."""
    motion = read_bvh(bvh_path("cmu_walk_02_01"))
    reference = resolve_mapping(motion, "cmu_mb").links
    schemes = {
        "mixamo": lambda n: "mixamorig:" + n,
        "biped": lambda n: "Bip01 " + n.replace("Left", "L ").replace("Right", "R "),
        "unreal": lambda n: (n.replace("Left", "").replace("Right", "") + ("_l" if "Left" in n else "_r" if "Right" in n else "")).lower(),
    }
    for scheme, rename in schemes.items():
        joints = tuple(BvhJoint(name=rename(j.name), parent=j.parent, offset=j.offset, channels=j.channels,
                                channel_start=j.channel_start, end_site=j.end_site) for j in motion.joints)
        renamed = BvhMotion(joints, motion.frame_time, motion.channels, source=f"{scheme}.bvh")
        links = recognize(renamed).links
        assert links == {k: rename(v) for k, v in reference.items()}, scheme


def _turn_to_z_up_metres(motion: BvhMotion) -> BvhMotion:
    """The same capture written Z up (X forward) in metres: offsets and root path
    turned and scaled, every joint's rotation conjugated, channels re-derived."""
    A = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]])           # CMU (x left, y up, z fwd) -> (x fwd, y left, z up)
    scale = 0.0254 / 0.45
    joints = tuple(BvhJoint(name=j.name, parent=j.parent, offset=scale * A @ j.offset, channels=j.channels,
                            channel_start=j.channel_start,
                            end_site=None if j.end_site is None else scale * A @ j.end_site) for j in motion.joints)
    L = motion.local_rotations()
    ch = motion.channels.copy()
    for i, j in enumerate(motion.joints):
        cols = [j.channel_start + k for k, n in enumerate(j.channels) if n.endswith("rotation")]
        ch[:, cols] = Rotation.from_matrix(A @ L[:, i] @ A.T).as_euler(j.rotation_order.upper(), degrees=True)
        pcols = [j.channel_start + k for k, n in enumerate(j.channels) if n.endswith("position")]
        if len(pcols) == 3:
            ch[:, pcols] = scale * motion.channels[:, pcols] @ A.T
    return BvhMotion(joints, motion.frame_time, ch, source=motion.source)


def test_axes_and_units_do_not_change_the_clip():
    path = bvh_path("cmu_walk_02_01")
    motion = read_bvh(path)
    motion = motion.with_channels(motion.channels[:121])
    turned = _turn_to_z_up_metres(motion)
    frame = detect_frame(turned, recognize(turned))
    assert (frame.up, frame.forward, frame.units) == ("z", "x", "m")
    assert detect_frame(motion, resolve_mapping(motion)).up == "y"
    a = retarget_motion(motion, source_path=path).clip
    b = retarget_motion(turned, source_path=path).clip
    assert np.abs(a.joint_pos - b.joint_pos).max() < 1e-3
    assert np.abs(a.root_pos - b.root_pos).max() < 1e-3


def test_units_and_axes_of_each_family():
    """Up from head over feet, forward the way the take starts facing (FAIR's rig
    faces -y at zero, its jump starts facing +y), units from an adult leg."""
    expect = {"cmu_walk_02_01": ("y", "z", "cmu"), "cmu_mjstyle_walk_131_01": ("y", "z", "cmu"),
              "fair_jump": ("z", "y", None), "mass_kick_right": ("y", "z", "cm")}
    for stem, (up, fwd, units) in expect.items():
        motion = read_bvh(bvh_path(stem))
        f = detect_frame(motion, resolve_mapping(motion))
        assert (f.up, f.forward) == (up, fwd)
        if units:
            assert f.units == units
        assert 0.65 < f.leg_length * f.metres_per_unit < 1.05


def test_resampling_to_other_rates(results):
    zombie = results["fair_zombie_walk"].clip                   # a 30 fps take: frame for frame
    assert zombie.num_frames == 779
    run60 = retarget_bvh(bvh_path("cmu_run_16_35"), options=load_options(overrides={"fps": 60.0})).clip
    run30 = results["cmu_run_16_35"].clip
    assert run60.fps == 60.0 and abs(run60.duration - run30.duration) < 1 / 30
    assert np.degrees(np.abs(run60.joint_pos[::2][: run30.num_frames] - run30.joint_pos).mean()) < 2.0


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_bad_input_names_the_line_or_joint_and_writes_nothing(tmp_path, capsys):
    good = bvh_path("mass_run_cycle").read_text().splitlines()
    motion_at = next(i for i, l in enumerate(good) if l.strip().upper() == "MOTION")
    cases = {
        "truncated.bvh": ("\n".join(good[:-10]), "truncated"),
        "channels.bvh": ("\n".join(good[:motion_at + 5] + [good[motion_at + 5] + " 1.0"] + good[motion_at + 6:]), "too many values"),
        "nan.bvh": ("\n".join(good[:motion_at + 6] + [" ".join(["nan"] + good[motion_at + 6].split()[1:])] + good[motion_at + 7:]), "non-finite"),
        "word.bvh": ("\n".join(good[:motion_at + 6] + [" ".join(["abc"] + good[motion_at + 6].split()[1:])] + good[motion_at + 7:]), "not a number"),
        "zero.bvh": ("\n".join(good[:motion_at + 1] + ["Frames: 0", "Frame Time: 0.0083333"]), "zero frames"),
    }
    out = tmp_path / "out"
    for name, (text, words) in cases.items():
        path = _write(tmp_path, name, text + "\n")
        with pytest.raises(RetargetError) as err:
            retarget_bvh(path)
        assert words in str(err.value) and "line" in str(err.value), str(err.value)
        assert cli_main([str(path), "-o", str(out / "x.clip.npz"), "--no-plot"]) == 1
    assert not out.exists() or not any(out.iterdir())
    assert "FAILED" in capsys.readouterr().err


def test_unknown_skeleton_without_mapping_is_refused(tmp_path):
    text = bvh_path("mass_run_cycle").read_text()
    for i, word in enumerate(["Character1_LeftFoot", "Character1_RightFoot", "Character1_LeftHand", "Character1_Head"]):
        text = text.replace(word, f"J{i}")
    path = _write(tmp_path, "odd.bvh", text)
    with pytest.raises(RetargetError) as err:
        retarget_bvh(path)
    assert "unknown skeleton" in str(err.value) and "mapping file" in str(err.value)
    with pytest.raises(RetargetError) as err:
        retarget_bvh(bvh_path("mass_run_cycle"), mapping="cmu_mb")
    assert "'Hips'" in str(err.value)                      # names the joint the file lacks


def test_a_mapping_file_fixes_an_unknown_skeleton(tmp_path):
    text = bvh_path("mass_run_cycle").read_text().replace("Character1_LeftFoot", "Zl").replace("Character1_RightFoot", "Zr")
    path = _write(tmp_path, "odd.bvh", text)
    mapping = load_mapping("mass_humanik").to_dict()
    mapping["links"].update(left_foot="Zl", right_foot="Zr")
    mapping["signature"] = []
    import yaml
    mfile = _write(tmp_path, "odd.yaml", yaml.safe_dump(mapping))
    clip = retarget_bvh(path, mapping=mfile).clip
    assert clip.provenance["mapping"] == "mass_humanik" and clip.num_frames > 10


def test_clip_file_round_trip_and_picture(results, tmp_path):
    r = results["mass_kick_right"]
    path = r.clip.save(tmp_path / "kick")
    again = load_clip(path)
    for key in ("root_pos", "root_quat", "joint_pos", "joint_vel", "body_pos", "body_quat", "foot_contact"):
        np.testing.assert_array_equal(getattr(again, key), getattr(r.clip, key))
    assert again.quality == r.report and again.provenance["mapping_links"] == r.clip.provenance["mapping_links"]
    png = draw(r, tmp_path / "kick.png")
    assert png.stat().st_size > 20_000


def test_shipped_bvh_clips_are_current(results):
    """The clips in clips/bvh/ are what the pipeline makes now (rebuild: ./bob retarget --shipped)."""
    from bob_retarget.library import available_clips
    clips = available_clips()
    for stem in STEMS:
        shipped = load_clip(clips[f"bvh/{stem}"])
        assert shipped.num_frames == results[stem].clip.num_frames
        assert np.abs(shipped.joint_pos - results[stem].clip.joint_pos).max() < 1e-6, stem
