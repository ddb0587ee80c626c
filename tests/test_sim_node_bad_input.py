"""The simulation node refuses bad input with a reason and keeps running."""
import math

import pytest
from bob_interfaces.msg import BobState, JointCommand, TaskEvent, TaskGoal
from bob_interfaces.srv import ResetSim

from bob_sim.nodes import topics


class Graph:
    def __init__(self, ros):
        self.ros = ros
        self.states, self.events = [], []
        n = ros.node
        n.create_subscription(BobState, topics.STATE.name, self.states.append, topics.qos(topics.STATE))
        n.create_subscription(TaskEvent, topics.EVENTS.name, self.events.append, topics.qos(topics.EVENTS))
        self.cmd = n.create_publisher(JointCommand, topics.COMMAND.name, topics.qos(topics.COMMAND))
        self.goal = n.create_publisher(TaskGoal, topics.TASK_GOAL.name, topics.qos(topics.TASK_GOAL))
        self.reset = n.create_client(ResetSim, topics.RESET_SERVICE)

    def last_step(self):
        return self.states[-1].step if self.states else -1

    def command(self, positions, step=None):
        self.cmd.publish(JointCommand(step=self.last_step() if step is None else step, positions=positions))

    def rejected(self, text):
        return any(e.type == TaskEvent.REJECTED and text in e.detail for e in self.events)


@pytest.fixture
def graph(ros, start_node):
    start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", min_subscribers=1, lockstep_resend=0.2)
    g = Graph(ros)
    assert ros.spin_until(lambda: g.states), "no state from the simulation node"
    return g


def test_nan_and_wrong_length_commands_are_rejected_and_the_sim_goes_on(graph, ros):
    graph.command([math.nan] * 28)
    assert ros.spin_until(lambda: graph.rejected("NaN"))
    graph.command([0.0] * 5)
    assert ros.spin_until(lambda: graph.rejected("5 joint targets"))
    assert graph.last_step() == 0
    for _ in range(3):
        step = graph.last_step()
        graph.command([0.0] * 28)
        assert ros.spin_until(lambda: graph.last_step() == step + 1)


def test_unknown_reset_mode_is_refused(graph, ros):
    assert graph.reset.wait_for_service(timeout_sec=10)
    future = graph.reset.call_async(ResetSim.Request(mode="teleport"))
    assert ros.spin_until(future.done)
    assert not future.result().success and "unknown reset mode" in future.result().message
    assert ros.spin_until(lambda: graph.rejected("reset"))
    future = graph.reset.call_async(ResetSim.Request(mode="default"))
    assert ros.spin_until(future.done) and future.result().success


def test_nan_and_unreachable_goals_are_refused(graph, ros):
    bad = TaskGoal(id="nan", type=TaskGoal.STRIKE, radius=0.2, limb="right_foot")
    bad.position.x = math.nan
    graph.goal.publish(bad)
    assert ros.spin_until(lambda: graph.rejected("NaN"))
    far = TaskGoal(id="far", type=TaskGoal.NAVIGATE, radius=0.5)
    far.position.x = 1e4
    graph.goal.publish(far)
    assert ros.spin_until(lambda: graph.rejected("unreachable"))
    ok = TaskGoal(id="ok", type=TaskGoal.STRIKE, radius=0.2, limb="right_foot")
    ok.position.x, ok.position.z = 0.5, 1.3
    graph.goal.publish(ok)
    assert ros.spin_until(lambda: any(e.type == TaskEvent.GOAL_SET and e.goal_id == "ok" for e in graph.events))


def test_a_missing_clip_is_reported_and_the_sim_runs_without_it(ros, start_node):
    start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", reference_clip="no_such_clip",
               root_mode="reference", lockstep_resend=0.2)
    g = Graph(ros)
    assert ros.spin_until(lambda: g.states)
    assert ros.spin_until(lambda: g.rejected("no_such_clip"))
    step = g.last_step()
    g.command([0.0] * 28)
    assert ros.spin_until(lambda: g.last_step() == step + 1)
