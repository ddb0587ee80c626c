"""The /bob/state contract between the simulator and the policy node: what the sim
fills in, serialized and taken back as a subscriber would, is the state it came
from (the per-body arrays are flat, quaternions in geometry_msgs' x, y, z, w order)."""
from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from bob_interfaces.msg import BobState
from bob_policy.nodes.policy_node import observation
from bob_sim.core.simulator import BobSimulator
from bob_sim.nodes.ros_convert import StateMessages, body_rows


@pytest.fixture(scope="module")
def moving_state():
    sim = BobSimulator(root_mode="free")
    for _ in range(6):                 # falling and turning a little: no zero or identity left
        sim.step(sim.state().joint_pos + 0.3)
    return sim, sim.state()


def test_a_state_survives_the_wire_field_for_field(moving_state):
    sim, s = moving_state
    msgs = StateMessages(sim.layout.joint_names, sim.layout.body_names)
    got = deserialize_message(serialize_message(msgs.fill(s)), BobState)
    n = len(sim.layout.body_names)
    assert list(got.body_names) == list(sim.layout.body_names) and (got.step, got.episode) == (s.step, s.episode)
    np.testing.assert_array_equal(body_rows(got.body_positions, 3), s.body_pos)
    np.testing.assert_array_equal(body_rows(got.body_orientations, 4)[:, [3, 0, 1, 2]], s.body_quat)
    np.testing.assert_array_equal(body_rows(got.body_linear_velocities, 3), s.body_lin_vel)
    np.testing.assert_array_equal(body_rows(got.body_angular_velocities, 3), s.body_ang_vel)
    assert len(got.body_ground_contact) == n and len(got.joint_positions) == len(sim.layout.joint_names)
    # The policy node's view of the same message.
    o = observation(got)
    np.testing.assert_array_equal(o.body_pos, s.body_pos)
    np.testing.assert_array_equal(o.root_quat, s.root_quat)
    np.testing.assert_array_equal(o.joint_pos, s.joint_pos)
    assert o.time == pytest.approx(s.time) and o.step == s.step


def test_a_refilled_message_carries_the_new_state_not_the_old(moving_state):
    sim, s = moving_state
    msgs = StateMessages(sim.layout.joint_names, sim.layout.body_names)
    first = serialize_message(msgs.fill(s))
    sim.step(s.joint_pos)
    later = deserialize_message(serialize_message(msgs.fill(sim.state())), BobState)
    assert deserialize_message(first, BobState).step == s.step and later.step == s.step + 1
    assert not np.array_equal(body_rows(later.body_positions, 3), s.body_pos)


def test_a_message_with_a_ragged_body_array_is_refused():
    msg = BobState(body_positions=[0.0] * 7)
    with pytest.raises(ValueError):
        body_rows(msg.body_positions, 3)
