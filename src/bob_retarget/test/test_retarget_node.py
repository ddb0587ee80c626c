"""The retarget node as a real process: service round-trip, refusal of a bad
file and of a clip the quality gate refuses, and playback as joint states and
TF under `reference/`."""
from __future__ import annotations

import json
import os
import subprocess
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from bob_interfaces.srv import Retarget  # noqa: E402
from bob_retarget.pipeline.bvh import read_bvh  # noqa: E402
from bob_retarget.clip import load_clip  # noqa: E402
from bob_retarget.data import bvh_path  # noqa: E402

import rigs  # noqa: E402


def _executable():
    from bob_sim.apps.definitions import NodeSpec
    from bob_sim.apps.runner import executable
    try:
        return executable(NodeSpec("bob_retarget", "retarget_node", "bob_retarget"))
    except Exception as exc:  # noqa: BLE001 - not built: say how to build it
        pytest.skip(f"retarget_node not installed ({exc}); run bash tools/setup.sh")


@pytest.fixture
def node_process(tmp_path):
    log = open(tmp_path / "node.log", "w")
    proc = subprocess.Popen([str(_executable()), "--ros-args", "-p", f"output_dir:={tmp_path / 'clips'}",
                             "-p", "joint_state_topic:=/test_reference/joint_states"],
                            stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    yield proc, tmp_path
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
    log.close()


@pytest.fixture
def client():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("retarget_test", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(cond, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not cond():
            executor.spin_once(timeout_sec=0.05)
        return cond()
    yield node, spin_until
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def _call(node, spin_until, request):
    cli = node.create_client(Retarget, "/bob_retarget/retarget")
    assert cli.wait_for_service(timeout_sec=20), "no /bob_retarget/retarget service"
    future = cli.call_async(request)
    assert spin_until(future.done, 60.0)
    return future.result()


def test_service_round_trip_publish_and_bad_file(node_process, client, tmp_path):
    proc, tmp = node_process
    node, spin_until = client
    joints, tfs = [], []
    node.create_subscription(JointState, "/test_reference/joint_states", joints.append, 10)
    node.create_subscription(TFMessage, "/tf", tfs.append, 10)

    ok = _call(node, spin_until, Retarget.Request(source_path=str(bvh_path("mass_kick_right")), output_path="",
                                                  mapping="", fps=30.0, publish=True))
    assert ok.success, ok.message
    clip = load_clip(ok.clip_path)
    assert clip.num_frames > 10 and ok.clip_path.startswith(str(tmp / "clips"))
    report = json.loads(ok.report_json)
    assert report["summary"]["limit_violations"] == 0 and report["summary"]["penetration_cm"] <= 1.0
    assert spin_until(lambda: len(joints) > 3 and tfs)
    assert list(joints[-1].name) == clip.joint_names
    frames = {t.child_frame_id for m in tfs for t in m.transforms}
    assert "reference/pelvis" in frames and "reference/right_foot" in frames

    bad = tmp_path / "bad.bvh"
    bad.write_text(bvh_path("mass_run_cycle").read_text().replace("Zrotation", "Wrotation", 1))
    refused = _call(node, spin_until, Retarget.Request(source_path=str(bad), output_path=str(tmp_path / "x.clip.npz"),
                                                       mapping="", fps=30.0, publish=False))
    assert not refused.success and "line" in refused.message and "Wrotation" in refused.message
    assert not (tmp_path / "x.clip.npz").exists()
    missing = _call(node, spin_until, Retarget.Request(source_path=str(tmp_path / "none.bvh"), fps=30.0))
    assert not missing.success and "not found" in missing.message
    # A clip the quality gate refuses: success=false, the failing number, nothing written.
    legs = tmp_path / "legs.bvh"
    legs.write_text(rigs.rig_text(rigs.turned_legs(read_bvh(bvh_path("cmu_walk_02_01")))))
    poor = _call(node, spin_until, Retarget.Request(source_path=str(legs), output_path=str(tmp_path / "legs.clip.npz"),
                                                    mapping="", fps=30.0, publish=False))
    assert not poor.success and "quality gate" in poor.message and "cm max > 20" in poor.message, poor.message
    assert not (tmp_path / "legs.clip.npz").exists()
    assert proc.poll() is None, "the node must survive bad requests"
