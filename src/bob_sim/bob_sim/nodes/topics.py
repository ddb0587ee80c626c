"""The running graph's topic names, types and QoS: one table for every node, the
recorder and the tests."""
from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


@dataclass(frozen=True)
class Topic:
    name: str
    type: str        # ROS type name, e.g. "sensor_msgs/msg/JointState"
    latched: bool = False


CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock")
ROBOT_DESCRIPTION = Topic("/robot_description", "std_msgs/msg/String", latched=True)
JOINT_STATES = Topic("/joint_states", "sensor_msgs/msg/JointState")
TF = Topic("/tf", "tf2_msgs/msg/TFMessage")
STATE = Topic("/bob/state", "bob_interfaces/msg/BobState")
COMMAND = Topic("/bob/command", "bob_interfaces/msg/JointCommand")
EVENTS = Topic("/bob/events", "bob_interfaces/msg/TaskEvent")
MARKERS = Topic("/markers", "visualization_msgs/msg/MarkerArray")
SKILL_SELECT = Topic("/skill_select", "bob_interfaces/msg/SkillSelect", latched=True)
TASK_GOAL = Topic("/task_goal", "bob_interfaces/msg/TaskGoal", latched=True)
REFERENCE_JOINT_STATES = Topic("/reference/joint_states", "sensor_msgs/msg/JointState")
# Latched, so a late listener (RViz, a test, a script node) knows the running skill. A
# restarted simulator is handed the last run's too: it ignores a reference for another
# episode or for a step it has not reached (the policy node resends on every new episode).
REFERENCE = Topic("/bob/reference", "bob_interfaces/msg/ReferenceMotion", latched=True)
# The script node's "done with this state": lock-step waits for it (sim_node's wait_for_done).
STEP_DONE = Topic("/bob/step_done", "bob_interfaces/msg/StepDone")

RESET_SERVICE = "/bob/reset"

# What an app records by default: everything needed to evaluate and to redraw a run.
RECORDED = (CLOCK, ROBOT_DESCRIPTION, JOINT_STATES, TF, STATE, COMMAND, EVENTS, MARKERS,
            SKILL_SELECT, TASK_GOAL, REFERENCE_JOINT_STATES, REFERENCE)
BY_NAME = {t.name: t for t in RECORDED}

# Reference frames of the ghost (the reference clip) carry this TF prefix.
REFERENCE_PREFIX = "reference/"


def qos(topic: Topic, depth: int = 100, latched_depth: int = 1) -> QoSProfile:
    """Reliable everywhere (lock-step must not lose a command); latched topics keep
    their last message for late joiners, as robot_state_publisher does. A reader that
    must see every message of a latched topic (the recorder) asks for a deeper
    `latched_depth`: a depth-1 reader keeps only the latest of a burst."""
    if topic.latched:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=latched_depth,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def message_class(type_name: str):
    """Import a message class from its ROS type name ("pkg/msg/Name")."""
    import importlib
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
