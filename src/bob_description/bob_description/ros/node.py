"""How every Bob node process runs: start ROS, build the node (a bad parameter or
file is one line on stderr and a non-zero exit), spin until Ctrl-C, the
launcher's shutdown or the node saying it is done, then clean up and shut ROS
down. One place, so the nodes end the same way.

The executor is made once and kept for the node's life. `rclpy.spin_once(node)`
adds the node to the global executor and removes it again on every call, which
rebuilds the wait set each time; and rclpy's SingleThreadedExecutor builds its
wait set in Python. On a 2-core machine that overhead was about a third of the
nodes' CPU time in a lock-step step. The EventsExecutor (rclpy's C++ executor, Kilted and later) dispatches
from the middleware's own event callbacks instead: Bob's nodes use it where it
exists. `BOB_EXECUTOR=single` picks rclpy's SingleThreadedExecutor (to compare,
or where the EventsExecutor misbehaves)."""
from __future__ import annotations

import os
import sys
import time
from typing import Callable, Optional

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

EXECUTORS = ("events", "single")


def make_executor(kind: Optional[str] = None, context=None):
    """The executor Bob's nodes spin in: `kind` (default: $BOB_EXECUTOR, else
    `events` where this rclpy has it, else `single`). Asking for `events` where
    rclpy has none is an error, not a quiet fallback: a benchmark would measure the
    other one."""
    asked = kind or os.environ.get("BOB_EXECUTOR", "")
    if asked and asked not in EXECUTORS:
        raise ValueError(f"BOB_EXECUTOR={asked!r}; expected one of {EXECUTORS}")
    if asked == "single":
        return SingleThreadedExecutor(context=context)
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:     # before Kilted
        if asked:
            raise ValueError("BOB_EXECUTOR=events: this rclpy has no EventsExecutor") from None
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def run_node(make: Callable[[], "rclpy.node.Node"], name: str, args=None, failure_code: int = 2,
             on_exit: Optional[Callable[["rclpy.node.Node"], None]] = None,
             until: Optional[Callable[["rclpy.node.Node"], bool]] = None,
             after_start: Optional[Callable[["rclpy.node.Node"], None]] = None) -> int:
    """Run the node `make()` builds. `until(node)`, checked at least every 0.1 s,
    ends the spin early (then a last half second lets subscribers take the final
    messages); `after_start(node)` runs once the node is built, before spinning;
    `on_exit(node)` at the end, however it came."""
    rclpy.init(args=args)
    try:
        executor = make_executor()      # first: a bad choice costs no node start-up
        node = make()
    except Exception as exc:        # a bad parameter, script or file: say so, exit non-zero
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return failure_code
    executor.add_node(node)
    try:
        if after_start is not None:
            after_start(node)
        # spin_once with a timeout, never spin(): this rclpy's EventsExecutor.spin()
        # busy-waits at half a core and does not return on shutdown.
        while rclpy.ok() and not (until is not None and until(node)):
            executor.spin_once(timeout_sec=0.1)
        if until is not None:
            _spin_for(executor, 0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass     # Ctrl-C, or the launcher's SIGINT shut the context down under spin
    finally:
        try:
            if on_exit is not None:
                on_exit(node)
        finally:
            executor.remove_node(node)
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
    return 0


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while rclpy.ok() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
