"""A standing clip made by holding one pose of another (the acrobatics' stand)."""
import numpy as np
import pytest

from bob_retarget.cli.clips_cli import main as clips_main
from bob_retarget.clip import load_clip
from bob_retarget.hold import hold
from bob_retarget.library import resolve_clip


def test_a_held_pose_is_a_still_loop_that_joins_its_clip_exactly():
    flip = load_clip(resolve_clip("deepmimic/backflip"))
    stand = hold(flip, 0, 2.0, "stand")
    assert stand.loop and stand.num_frames == 61 and stand.name == "stand"
    np.testing.assert_array_equal(stand.joint_pos, np.repeat(flip.joint_pos[:1], 61, axis=0))
    np.testing.assert_array_equal(stand.root_pos[0], flip.root_pos[0])
    np.testing.assert_array_equal(stand.root_quat[0], flip.root_quat[0])
    # Still: no joint or root velocity, no cycle offset, feet where the flip starts them.
    assert np.abs(stand.joint_vel).max() == 0 and np.abs(stand.root_lin_vel).max() == 0
    np.testing.assert_allclose(stand.body_pos[-1], flip.body_pos[0], atol=1e-9)
    assert stand.provenance["held"] == {"from": flip.name, "frame": 0, "seconds": 2.0}


def test_the_shipped_stand_is_the_backflips_first_pose():
    flip = load_clip(resolve_clip("deepmimic/backflip"))
    stand = load_clip(resolve_clip("deepmimic/stand"))
    np.testing.assert_allclose(stand.joint_pos, np.repeat(flip.joint_pos[:1], stand.num_frames, axis=0))


def test_a_frame_out_of_range_or_too_short_a_hold_is_refused(tmp_path, capsys):
    flip = load_clip(resolve_clip("deepmimic/backflip"))
    with pytest.raises(ValueError, match="frames 0-"):
        hold(flip, flip.num_frames, 2.0)
    with pytest.raises(ValueError, match="at least 2 frames"):
        hold(flip, 0, 0.01)
    assert clips_main(["hold", "deepmimic/backflip", "--frame", "999", "--name", "x", "-o", str(tmp_path)]) == 2
    assert "frames 0-" in capsys.readouterr().err
    assert clips_main(["hold", "deepmimic/backflip", "--name", "still", "-o", str(tmp_path)]) == 0
    assert load_clip(tmp_path / "still.clip.npz").loop
