"""Clip files, DeepMimic import and reference sampling."""
import json

import numpy as np
import pytest

from bob_description.model import load_bob
from bob_retarget.clip import Clip, ClipError, forward_kinematics, load_clip
from bob_retarget.deepmimic import import_deepmimic
from bob_retarget.library import available_clips, resolve_clip
from bob_retarget.sampler import ClipSampler

from pathlib import Path

MOTIONS = Path(__file__).resolve().parents[4] / "shared" / "data" / "deepmimic" / "motions"
needs_data = pytest.mark.skipif(not MOTIONS.is_dir(), reason="shared DeepMimic motions not found")


@pytest.fixture(scope="module")
def walk():
    return load_clip(resolve_clip("walk"))


def test_shipped_clips_load_and_fit_bob(walk):
    _, layout, _ = load_bob()
    clips = available_clips()
    assert {"deepmimic/walk", "deepmimic/backflip", "deepmimic/sideflip", "deepmimic/spinkick",
            "deepmimic/punch"} <= set(clips)
    for path in clips.values():
        clip = load_clip(path, layout)
        lo, hi = layout.joint_range.T
        assert np.all(clip.joint_pos >= lo - 1e-9) and np.all(clip.joint_pos <= hi + 1e-9), clip.name


def test_round_trip_keeps_every_array(tmp_path, walk):
    path = walk.save(tmp_path / "copy")
    again = load_clip(path)
    for key in ("root_pos", "root_quat", "joint_pos", "joint_vel", "body_pos", "foot_contact"):
        np.testing.assert_array_equal(getattr(again, key), getattr(walk, key))
    assert again.provenance == walk.provenance and again.loop == walk.loop and again.fps == walk.fps


def test_corrupt_and_missing_clips_are_clear_errors(tmp_path):
    with pytest.raises(ClipError, match="not found"):
        load_clip(tmp_path / "nope.clip.npz")
    bad = tmp_path / "bad.clip.npz"
    bad.write_bytes(b"PK\x03\x04 this is not a zip")
    with pytest.raises(ClipError, match="not a readable clip"):
        load_clip(bad)


def test_clip_of_another_skeleton_is_refused(walk):
    _, layout, _ = load_bob()
    other = Clip(name="other", fps=30, loop=False, joint_names=walk.joint_names[:-2],
                 root_pos=walk.root_pos, root_quat=walk.root_quat, joint_pos=walk.joint_pos[:, :-2])
    with pytest.raises(ClipError, match="does not fit Bob"):
        other.validate(layout)


def test_saving_an_unfinished_clip_writes_nothing(tmp_path, walk):
    raw = Clip(name="raw", fps=30, loop=False, joint_names=walk.joint_names,
               root_pos=walk.root_pos, root_quat=walk.root_quat, joint_pos=walk.joint_pos)
    with pytest.raises(ClipError, match="finalize"):
        raw.save(tmp_path / "raw")
    assert list(tmp_path.iterdir()) == []


@needs_data
def test_deepmimic_walk_import_sits_on_the_floor_and_loops():
    clip = import_deepmimic(MOTIONS / "humanoid3d_walk.txt")
    model, layout, _ = load_bob()
    _, _, low = forward_kinematics(model, layout, clip)
    assert low["all"].min() == pytest.approx(0.0, abs=1e-9)          # no penetration, no floating clip
    assert clip.loop and clip.num_frames == 39
    assert clip.foot_contact.any(axis=0).all()                          # each foot has a stance
    # Velocities agree with the positions they were derived from.
    mid = (clip.joint_pos[2:] - clip.joint_pos[:-2]) * clip.fps / 2
    np.testing.assert_allclose(clip.joint_vel[1:-1], mid)
    # Walking forward: the root advances along +X at a human pace.
    speed = (clip.root_pos[-1, 0] - clip.root_pos[0, 0]) / clip.duration
    assert 0.8 < speed < 1.8


@needs_data
@pytest.mark.parametrize("content, message", [
    ("{not json", "not JSON"),
    (json.dumps({"Loop": "wrap"}), "no 'Frames'"),
    (json.dumps({"Frames": [[0.03] * 40]}), "frame 0 has 40 values"),
    (json.dumps({"Frames": [[0.03] + [0.0] * 43, [0.03] + [float("nan")] * 43]}).replace("NaN", "NaN"),
     "frame 1 has non-finite"),
])
def test_malformed_deepmimic_files_are_refused(tmp_path, content, message):
    path = tmp_path / "bad.txt"
    path.write_text(content)
    with pytest.raises(ClipError, match=message):
        import_deepmimic(path)


def test_sampler_loops_with_the_root_carried_forward(walk):
    s = ClipSampler(walk)
    d = walk.duration
    a, b = s.sample(d - 1e-6), s.sample(d + 1e-6)
    # Across the seam the pose is continuous and the root keeps going.
    assert np.linalg.norm(a.root_pos - b.root_pos) < 1e-3
    np.testing.assert_allclose(a.joint_pos, b.joint_pos, atol=1e-3)
    assert s.sample(2 * d + 0.1).root_pos[0] > s.sample(d + 0.1).root_pos[0] + 0.5
    assert b.cycle == 1 and 0 <= b.phase < 1e-3
