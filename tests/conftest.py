"""Whole-system test helpers: real node processes, a real rclpy test node."""
from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor

from bob_sim.apps.definitions import NodeSpec
from bob_sim.apps.runner import executable


@pytest.fixture(autouse=True)
def _isolated_ros():
    # run_tests.sh sets a random domain and localhost discovery for the whole run.
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST" or os.environ.get("ROS_LOCALHOST_ONLY")
    yield


class NodeProcess:
    """One installed node executable, with parameters, output kept for failures."""

    def __init__(self, package: str, exe: str, name: str, params: dict, tmp: Path):
        params_file = tmp / f"{name}.yaml"
        params_file.write_text(yaml.safe_dump({name: {"ros__parameters": params}}))
        self.log = tmp / f"{name}.log"
        self._out = open(self.log, "w")
        path = executable(NodeSpec(package, exe, name))
        self.proc = subprocess.Popen([str(path), "--ros-args", "-r", f"__node:={name}", "--params-file",
                                      str(params_file)], stdout=self._out, stderr=subprocess.STDOUT,
                                     env=dict(os.environ, PYTHONUNBUFFERED="1"))

    def output(self) -> str:
        self._out.flush()
        return self.log.read_text()

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(2)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self._out.close()


@pytest.fixture
def start_node(tmp_path):
    started = []

    def start(package, exe, name, **params):
        p = NodeProcess(package, exe, name, params, tmp_path)
        started.append(p)
        return p

    yield start
    for p in started:
        p.stop()


class TestNode:
    """An rclpy node in the test process, spun on demand."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("bob_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition, timeout: float = 20.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def ros():
    node = TestNode()
    yield node
    node.close()
