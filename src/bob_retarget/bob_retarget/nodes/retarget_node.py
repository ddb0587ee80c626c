"""The retarget node: BVH (or DeepMimic) to Bob clips on request, and a player
that shows a clip beside the simulated Bob.

Service `/bob_retarget/retarget` (bob_interfaces/srv/Retarget): retargets
`source_path` (a BVH file, or a DeepMimic `*.txt` motion) with `mapping` ("" to
detect) at `fps`, writes the clip to `output_path` (or `output_dir`/NAME.clip.npz),
answers with the clip path and its quality report as JSON; bad input gives
success=false and the reason (the line or joint), and writes nothing. A clip the
quality gate refuses (`gate`) gives success=false and the reason with the
failing numbers, and writes nothing; with the parameter `write_poor` it is
written anyway, marked poor, and the answer is still success=false with the
reason (and the clip path). With `publish` a written clip is then played.

Playback: `sensor_msgs/JointState` on `joint_state_topic` (default
/reference/joint_states) at the clip's rate, and `/tf` for every URDF link
under the frame prefix `reference/` (world -> reference/pelvis and on, as the
simulation node publishes its reference ghost), so RViz shows the clip beside
the simulated Bob. Parameters: `output_dir`, `joint_state_topic`, `publish_tf`,
`frame_prefix`, `loop_playback`, `play_clip` (a clip to play from the start:
name or path), `write_poor`.
"""
from __future__ import annotations

import json
import sys
import tempfile
import threading
from pathlib import Path
from typing import Optional

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from bob_description.kinematics import UrdfKinematics
from bob_description.model import default_urdf_path
from bob_description.ros.node import run_node
from bob_description.ros.tf import tf_tree
from bob_interfaces.srv import Retarget

from ..clip import CLIP_SUFFIX, Clip, ClipError, load_clip
from ..library import resolve_clip
from ..pipeline.gate import QualityRefused, enforce
from ..pipeline.retarget import RetargetError, load_options, retarget_bvh
from ..pipeline.skeletons import MappingError

SERVICE = "/bob_retarget/retarget"


def retarget_request(source_path: str, output_path: str, mapping: str, fps: float,
                     output_dir: Path, write_poor: bool = False) -> tuple[Clip, Path, dict, Optional[str]]:
    """What the service does, without ROS: returns (clip, path written, report,
    the gate's reason where it was written anyway as poor, else None). A clip
    the gate refuses raises QualityRefused and nothing is written."""
    src = Path(source_path)
    if not source_path:
        raise RetargetError("source_path is empty")
    if not src.exists():
        raise RetargetError(f"source file not found: {src}")
    if not (np.isfinite(fps) and fps > 0):
        raise RetargetError(f"fps must be positive, got {fps}")
    if src.suffix.lower() == ".txt":
        from ..deepmimic import import_deepmimic
        clip = import_deepmimic(src, fps=fps)
        report = clip.quality
    else:
        result = retarget_bvh(src, mapping=mapping or None, options=load_options(overrides={"fps": fps}))
        clip, report = result.clip, result.report
    poor = enforce(report, write_poor=write_poor)
    out = Path(output_path) if output_path else output_dir / (clip.name + CLIP_SUFFIX)
    return clip, clip.save(out), report, poor


class RetargetNode(Node):
    def __init__(self):
        super().__init__("bob_retarget")
        self.declare_parameter("output_dir", str(Path(tempfile.gettempdir()) / "bob_retarget"))
        self.declare_parameter("joint_state_topic", "/reference/joint_states")
        self.declare_parameter("publish_tf", True)
        self.declare_parameter("frame_prefix", "reference/")
        self.declare_parameter("loop_playback", True)
        self.declare_parameter("play_clip", "")
        self.declare_parameter("write_poor", False)
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.output_dir = Path(p("output_dir"))
        self.prefix = str(p("frame_prefix"))
        self.loop_playback = bool(p("loop_playback"))
        self.write_poor = bool(p("write_poor"))
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_joints = self.create_publisher(JointState, str(p("joint_state_topic")), qos)
        self.pub_tf = self.create_publisher(TFMessage, "/tf", qos) if bool(p("publish_tf")) else None
        self.kin = UrdfKinematics(default_urdf_path().read_text())
        self.create_service(Retarget, SERVICE, self.on_retarget)
        self._lock = threading.Lock()
        self._clip: Optional[Clip] = None
        self._frame = 0
        self._timer = None
        if p("play_clip"):
            try:
                self.play(load_clip(resolve_clip(str(p("play_clip")))))
            except ClipError as exc:
                self.get_logger().error(f"play_clip: {exc}")
        self.get_logger().info(f"retarget service on {SERVICE}; clips to {self.output_dir}")

    # -- service -------------------------------------------------------------------------
    def on_retarget(self, request: Retarget.Request, response: Retarget.Response) -> Retarget.Response:
        try:
            clip, path, report, poor = retarget_request(request.source_path, request.output_path, request.mapping,
                                                        float(request.fps), self.output_dir, self.write_poor)
        except (RetargetError, MappingError, ClipError, QualityRefused, OSError) as exc:
            response.success = False
            response.message = str(exc)
            self.get_logger().warning(f"retarget refused: {exc}")
            return response
        response.success = poor is None
        response.clip_path = str(path)
        response.report_json = json.dumps(report)
        s = report.get("summary", {})
        if poor:
            response.message = f"{clip.name}: poor, written anyway (write_poor): {poor}"
            self.get_logger().warning(f"retargeted {request.source_path} -> {path}, POOR: {poor}")
        else:
            response.message = (f"{clip.name}: {clip.num_frames} frames at {clip.fps:g} fps"
                                + (f"; penetration {s['penetration_cm']} cm, limit violations {s['limit_violations']}, "
                                   f"end-effector error {s['ee_error_mean_cm']} cm" if s else ""))
            self.get_logger().info(f"retargeted {request.source_path} -> {path}")
        if request.publish:
            self.play(clip)
        return response

    # -- playback --------------------------------------------------------------------------
    def play(self, clip: Clip) -> None:
        with self._lock:
            self._clip, self._frame = clip, 0
            if self._timer is not None:
                self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / clip.fps, self._tick)

    def _tick(self) -> None:
        with self._lock:
            clip = self._clip
            if clip is None:
                return
            t = self._frame
            if t >= clip.num_frames:
                if not self.loop_playback:
                    return
                t = self._frame = 0
            self._frame += 1
        stamp = self.get_clock().now().to_msg()
        js = JointState(name=list(clip.joint_names), position=clip.joint_pos[t].tolist(),
                        velocity=clip.joint_vel[t].tolist())
        js.header.stamp = stamp
        self.pub_joints.publish(js)
        if self.pub_tf is None:
            return
        self.pub_tf.publish(TFMessage(transforms=tf_tree(self.kin, clip.root_pos[t], clip.root_quat[t],
                                                         clip.joint_names, clip.joint_pos[t], stamp, self.prefix)))


def main(args=None) -> int:
    return run_node(RetargetNode, "bob_retarget", args, failure_code=1)


if __name__ == "__main__":
    sys.exit(main())
