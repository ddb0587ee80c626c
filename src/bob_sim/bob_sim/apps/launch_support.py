"""Turn an app definition (bob_sim.apps.definitions) into a ROS 2 LaunchDescription.

Imported only by the launch files, on a machine with `launch` and `launch_ros`.
"""
from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from .definitions import App
from .runner import STOPPED_LAST, STOPPED_LAST_GRACE


def _node_action(spec) -> Node:
    params = dict(spec.parameters)
    arguments = []
    if spec.package == "rviz2":
        from ament_index_python.packages import get_package_share_directory
        pkg, rel = params.pop("__rviz_config").split("/", 1)
        arguments = ["-d", f"{get_package_share_directory(pkg)}/{rel}"]
    # The recorder takes in what is still on its way after SIGINT before it closes its bag
    # (bob_sim.nodes.recorder_node): launch's SIGTERM comes only after the runner's grace, not 5 s.
    extra = {"sigterm_timeout": str(STOPPED_LAST_GRACE)} if spec.executable in STOPPED_LAST else {}
    return Node(package=spec.package, executable=spec.executable, name=spec.name, output="screen",
                parameters=[params] if params else [], arguments=arguments, **extra)


def launch_description(app: App) -> LaunchDescription:
    def build(context):
        given = {a.name: LaunchConfiguration(a.name).perform(context) for a in app.arguments}
        actions = []
        for spec in app.nodes(given):
            node = _node_action(spec)
            actions.append(node)
            if spec.required:
                actions.append(RegisterEventHandler(OnProcessExit(
                    target_action=node, on_exit=[EmitEvent(event=Shutdown(reason=f"{spec.name} exited"))])))
        return actions

    return LaunchDescription(
        [DeclareLaunchArgument(a.name, default_value=a.default, description=a.description) for a in app.arguments]
        + [OpaqueFunction(function=build)])
