"""How every Bob node process runs: start ROS, build the node (a bad parameter or
file is one line on stderr and a non-zero exit), spin until Ctrl-C or the
launcher's shutdown, then clean up and shut ROS down. One place, so the nodes
end the same way."""
from __future__ import annotations

import sys
from typing import Callable, Optional

import rclpy
from rclpy.executors import ExternalShutdownException


def run_node(make: Callable[[], "rclpy.node.Node"], name: str, args=None, failure_code: int = 2,
             on_exit: Optional[Callable[["rclpy.node.Node"], None]] = None) -> int:
    rclpy.init(args=args)
    try:
        node = make()
    except Exception as exc:        # a bad parameter, script or file: say so, exit non-zero
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return failure_code
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass     # Ctrl-C, or the launcher's SIGINT shut the context down under spin
    finally:
        if on_exit is not None:
            on_exit(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
