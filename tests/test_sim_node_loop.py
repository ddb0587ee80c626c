"""The simulation node in its loop with the other nodes: it puts Bob on a reference
that asks for it (the policy node's recovery after a fall), and in lock-step it waits
for the nodes it is told to wait for (the script node's StepDone)."""
import math

import numpy as np
from bob_interfaces.msg import BobState, JointCommand, ReferenceMotion, StepDone, TaskEvent
from bob_interfaces.srv import ResetSim

from bob_sim.nodes import topics


def test_a_respawn_reference_puts_bob_on_it_and_sends_the_state_again(ros, start_node):
    start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", reference_clip="deepmimic/walk",
               min_subscribers=1, lockstep_resend=0.2)
    states, events = [], []
    n = ros.node
    n.create_subscription(BobState, topics.STATE.name, states.append, topics.qos(topics.STATE))
    n.create_subscription(TaskEvent, topics.EVENTS.name, events.append, topics.qos(topics.EVENTS))
    pub = n.create_publisher(ReferenceMotion, topics.REFERENCE.name, topics.qos(topics.REFERENCE))
    assert ros.spin_until(lambda: states), "no state from the simulation node"
    first = states[-1]
    # The walk's reference turned a quarter turn and moved 2 m along x, from clip time 0.5 s.
    msg = ReferenceMotion(episode=first.episode, step=first.step, skill="walk", controller="policy:walk",
                          respawn=True, clip="deepmimic/walk", clip_time=0.5, yaw=math.pi / 2)
    msg.header.stamp = first.header.stamp
    msg.header.frame_id = "world"
    msg.offset.x = 2.0
    count = len(states)
    pub.publish(msg)
    assert ros.spin_until(lambda: any(e.type == TaskEvent.RESPAWN for e in events))
    back = next(e for e in events if e.type == TaskEvent.RESPAWN)
    assert back.detail == "walk" and back.source == "bob_sim"
    assert ros.spin_until(lambda: len(states) > count and states[-1].root_pose.position.x > 1.0)
    s = states[-1]
    assert s.step == first.step and s.episode == first.episode        # the same step, sent again
    # Bob stands where the reference puts him: 2 m along x, at walking height.
    p = s.root_pose.position
    assert abs(p.x - 2.0) < 0.5 and p.z > 0.7
    assert np.isfinite(list(s.joint_positions)).all()


def test_lockstep_waits_for_step_done_and_not_for_a_node_that_went_away(ros, start_node):
    n = ros.node        # named bob_test
    done = n.create_publisher(StepDone, topics.STEP_DONE.name, topics.qos(topics.STEP_DONE))
    start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", min_subscribers=1, lockstep_resend=0.2,
               wait_for_done="bob_test")
    states = []
    n.create_subscription(BobState, topics.STATE.name, states.append, topics.qos(topics.STATE))
    cmd = n.create_publisher(JointCommand, topics.COMMAND.name, topics.qos(topics.COMMAND))
    assert ros.spin_until(lambda: states), "no state from the simulation node"
    last = lambda: states[-1].step      # noqa: E731
    episode = states[-1].episode
    cmd.publish(JointCommand(step=0, positions=[0.0] * 28))
    ros.spin_until(lambda: last() > 0, timeout=1.5)
    assert last() == 0, "stepped on without bob_test's StepDone"
    done.publish(StepDone(episode=episode, step=0, node="bob_test"))
    assert ros.spin_until(lambda: last() == 1)
    # Done first, then the command: the same.
    done.publish(StepDone(episode=episode, step=1, node="bob_test"))
    cmd.publish(JointCommand(step=1, positions=[0.0] * 28))
    assert ros.spin_until(lambda: last() == 2)
    # A StepDone for another step does not count.
    done.publish(StepDone(episode=episode, step=7, node="bob_test"))
    cmd.publish(JointCommand(step=2, positions=[0.0] * 28))
    ros.spin_until(lambda: last() > 2, timeout=1.5)
    assert last() == 2
    # bob_test stops sending StepDone: lock-step goes on with the command alone.
    n.destroy_publisher(done)
    assert ros.spin_until(lambda: last() == 3)
    cmd.publish(JointCommand(step=3, positions=[0.0] * 28))
    assert ros.spin_until(lambda: last() == 4)


def _command_waiting_on_a_reference(ros, start_node, **params):
    """A lock-step simulator (a skill-root walk) sent a command that follows a reference
    which has not come: it must not step on it within 1.5 s. Returns the states seen, the
    command publisher and the state the command answered."""
    start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", reference_clip="deepmimic/walk",
               root_mode="skill", min_subscribers=1, **params)
    states = []
    ros.node.create_subscription(BobState, topics.STATE.name, states.append, topics.qos(topics.STATE))
    cmd = ros.node.create_publisher(JointCommand, topics.COMMAND.name, topics.qos(topics.COMMAND))
    assert ros.spin_until(lambda: states), "no state from the simulation node"
    first = states[-1]
    cmd.publish(JointCommand(step=first.step, positions=[0.0] * 28, after_reference=True))
    ros.spin_until(lambda: states[-1].step > first.step, timeout=1.5)
    assert states[-1].step == first.step, "stepped on a command whose reference had not come"
    return states, cmd, first


def test_lockstep_steps_on_a_command_after_a_reference_only_with_that_reference(ros, start_node):
    """The policy node sends a skill change's reference and then its command, on two
    topics that keep no order: the simulator must not step (and carry the root the old
    way) before the reference is in."""
    states, cmd, first = _command_waiting_on_a_reference(ros, start_node, lockstep_resend=5.0)
    n = ros.node
    ref = n.create_publisher(ReferenceMotion, topics.REFERENCE.name, topics.qos(topics.REFERENCE))
    msg = ReferenceMotion(episode=first.episode, step=first.step, skill="spinkick", hold_root=True,
                          controller="clip_tracking:deepmimic/spinkick", clip="deepmimic/spinkick")
    msg.header.stamp = first.header.stamp
    msg.header.frame_id = "world"
    ref.publish(msg)
    assert ros.spin_until(lambda: states[-1].step == first.step + 1), "the reference came; no step"
    # A command without the flag steps at once, as before.
    cmd.publish(JointCommand(step=first.step + 1, positions=[0.0] * 28))
    assert ros.spin_until(lambda: states[-1].step == first.step + 2)
    # After a reset (steps count from 0 again), a reference of the episode before does
    # not stand in for the new episode's.
    reset = n.create_client(ResetSim, topics.RESET_SERVICE)
    assert reset.wait_for_service(timeout_sec=10)
    future = reset.call_async(ResetSim.Request(mode="default"))
    assert ros.spin_until(future.done) and future.result().success
    episode = future.result().episode
    assert ros.spin_until(lambda: states[-1].episode == episode)
    start = states[-1].step
    cmd.publish(JointCommand(step=start, positions=[0.0] * 28, after_reference=True))
    ros.spin_until(lambda: states[-1].step > start, timeout=1.5)
    assert states[-1].step == start, "stepped on the old episode's reference"
    msg.episode, msg.step = episode, start
    msg.header.stamp = states[-1].header.stamp
    ref.publish(msg)
    assert ros.spin_until(lambda: states[-1].step == start + 1)


def test_tf_reaches_a_viewer_that_joins_mid_run(ros, start_node):
    # RViz-only output is built only while someone listens: one that comes later gets it from then on.
    from tf2_msgs.msg import TFMessage
    start_node("bob_sim", "sim_node", "bob_sim", mode="realtime", reference_clip="deepmimic/walk", min_subscribers=0)
    n = ros.node
    states, tfs = [], []
    n.create_subscription(BobState, topics.STATE.name, states.append, topics.qos(topics.STATE))
    assert ros.spin_until(lambda: len(states) > 10), "no states from the simulation node"
    n.create_subscription(TFMessage, topics.TF.name, tfs.append, topics.qos(topics.TF))
    assert ros.spin_until(lambda: len(tfs) > 3), "a late /tf subscriber got no transforms"
    frames = {t.child_frame_id for t in tfs[-1].transforms}
    assert "pelvis" in frames and any(f.startswith("reference/") for f in frames)


def test_lockstep_waits_for_a_late_reference_longer_than_its_resend(ros, start_node):
    """A reference late on loaded cores must still be taken in: the simulator re-sends
    its state every `lockstep_resend` s but steps without the reference only after
    `reference_timeout` s (before, it stepped after one resend, and two runs of one
    script diverged at load 15)."""
    states, _, first = _command_waiting_on_a_reference(ros, start_node, lockstep_resend=0.2, reference_timeout=3.0)
    assert len([s for s in states if s.step == first.step]) >= 3, "the state was not re-sent while waiting"
    assert ros.spin_until(lambda: states[-1].step == first.step + 1, timeout=10), \
        "never stepped without a reference that does not come"
