"""Turning clips bent from a straight loop."""
import math

import numpy as np
import pytest

from bob_retarget.bend import bend
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip


def _heading(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))


@pytest.mark.parametrize("direction,sign", [("left", 1.0), ("right", -1.0)])
def test_a_bent_walk_turns_steadily_one_full_circle_and_loops(direction, sign):
    walk = load_clip(resolve_clip("deepmimic/walk"))
    turn = bend(walk, direction, min_rate_deg=45.0)
    assert turn.loop and turn.num_frames - 1 == 6 * (walk.num_frames - 1)
    heading = np.unwrap(_heading(turn.root_quat))
    total = heading[-1] - heading[0]
    straight = np.unwrap(_heading(walk.root_quat))
    # A full turn, the walk's own sway on top; at least 45 deg/s on average.
    assert abs(total - sign * 2 * math.pi) < 0.05
    assert abs(math.degrees(total) / turn.duration) >= 45.0
    # The path closes into a circle: the clip loops with no cycle offset.
    np.testing.assert_allclose(turn.root_pos[-1], turn.root_pos[0], atol=1e-9)
    centre = turn.root_pos[:, :2].mean(0)
    radius = np.linalg.norm(turn.root_pos[:, :2] - centre, axis=1)
    assert 0.8 < radius.mean() < 2.0 and radius.std() < 0.1
    # Joints as captured, cycle after cycle; the root turns, it does not tilt.
    period = walk.num_frames - 1
    np.testing.assert_array_equal(turn.joint_pos[:period], walk.joint_pos[:period])
    np.testing.assert_allclose(turn.root_pos[:, 2], np.tile(walk.root_pos[:period, 2], 7)[:turn.num_frames])
    assert np.abs(np.diff(straight)).max() < 0.2


def test_only_a_looping_clip_bends():
    with pytest.raises(ValueError, match="does not loop"):
        bend(load_clip(resolve_clip("bvh/fair_jump")), "left")
    with pytest.raises(ValueError, match="direction"):
        bend(load_clip(resolve_clip("deepmimic/walk")), "up")
