"""The viewer's ROS-free core (bob_viewer.scene, .config, .page's form reading): what it
draws from a /tf tree and markers, and how it reads what a user types. Fast, no ROS."""
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bob_description.kinematics import UrdfKinematics
from bob_sim.bags.bag import make_typestore
from bob_sim.bags.bag_view import update_markers
from bob_viewer.config import ViewerConfig, load_config
from bob_viewer.page import EVENT_NAMES, floor_point, parse_position
from bob_viewer.scene import HIDDEN, TfTree, marker_shape, place, robot_batches, root_link

ROOT = Path(__file__).resolve().parents[1]
URDF = (ROOT / "src" / "bob_description" / "urdf" / "bob.urdf").read_text()
T = make_typestore().types


def _transform(parent, child, m, t=1.5):
    q = Rotation.from_matrix(m[:3, :3]).as_quat()
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(t % 1 * 1e9)),
                                      frame_id=parent)
    return T["geometry_msgs/msg/TransformStamped"](
        header=header, child_frame_id=child, transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=m[0, 3], y=m[1, 3], z=m[2, 3]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))


def _tf_of_a_pose(prefix=""):
    """Bob bent at every joint, his root moved and turned: the /tf a simulator would send,
    and the link poses robot_state_publisher's kinematics give for it."""
    kin = UrdfKinematics(URDF)
    positions = {name: 0.3 * math.sin(i + 1) for i, name in enumerate(kin.movable)}
    root = np.eye(4)
    root[:3, :3] = Rotation.from_euler("zyx", [0.7, 0.1, -0.2]).as_matrix()
    root[:3, 3] = (1.2, -0.4, 0.93)
    tfs = [_transform("world", prefix + kin.root, root)]
    tfs += [_transform(prefix + p, prefix + c, m) for p, c, m in kin.joint_transforms(positions)]
    return tfs, kin.link_poses(root, positions)


def test_bob_is_placed_where_his_kinematics_put_each_visual():
    batches = robot_batches(URDF)
    assert sum(len(b.links) for b in batches) == URDF.count("<visual>")
    tfs, links = _tf_of_a_pose()
    tree = TfTree()
    tree.update(tfs)
    assert tree.stamp == pytest.approx(1.5)
    poses = tree.poses()
    for batch, (positions, wxyz) in zip(batches, place(batches, poses)):
        for i, link in enumerate(batch.links):
            want = links[link] @ batch.origins[i]
            np.testing.assert_allclose(positions[i], want[:3, 3], atol=1e-5)
            got = Rotation.from_quat(np.roll(wxyz[i], -1)).as_matrix()
            np.testing.assert_allclose(got, want[:3, :3], atol=1e-5)
    assert root_link(URDF) == "pelvis"


def test_the_ghost_is_drawn_from_the_reference_frames_only():
    tfs, links = _tf_of_a_pose(prefix="reference/")
    tree = TfTree()
    tree.update(tfs)
    batches = robot_batches(URDF)
    bob = np.concatenate([p for p, _ in place(batches, tree.poses())])
    ghost = np.concatenate([p for p, _ in place(batches, tree.poses(), "reference/")])
    assert np.all(bob == HIDDEN.astype(np.float32))       # no frames of Bob: not drawn, as in RViz
    assert np.all(ghost[:, 2] > -1.0)


def test_shapes_keep_the_urdf_sizes():
    by_kind = {b.kind: b for b in robot_batches(URDF)}
    radius, length = (float(v) for v in re.search(r'<cylinder radius="([\d.]+)" length="([\d.]+)"', URDF).groups())
    cylinders = by_kind["cylinder"].scales
    assert any(np.allclose(s, (radius, radius, length)) for s in cylinders)
    sphere = float(re.search(r'<sphere radius="([\d.]+)"', URDF).group(1))
    assert any(np.allclose(s, (sphere,) * 3) for s in by_kind["sphere"].scales)


def _zero(typename):
    """A rosbags message of the type with every field zero or empty, nested ones too."""
    store = make_typestore()
    values = {}
    for name, (node, spec) in store.fielddefs[typename][1]:
        if node.name == "NAME":
            values[name] = _zero(spec)
        elif node.name == "BASE":
            values[name] = "" if spec[0] == "string" else False if spec[0] == "bool" else 0
        elif node.name in ("ARRAY", "SEQUENCE") and spec[0][0].name == "BASE" and spec[0][1][0] != "string":
            values[name] = np.zeros(spec[1] if node.name == "ARRAY" else 0, np.uint8)
        else:
            values[name] = []
    return store.types[typename](**values)


def _marker(kind, action=0, frame="world", ns="target", scale=(0.4, 0.4, 0.4), pos=(1.0, 2.0, 1.3)):
    m = _zero("visualization_msgs/msg/Marker")
    m.header.frame_id, m.ns, m.type, m.action = frame, ns, kind, action
    m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    m.color.r, m.color.g, m.color.b, m.color.a = 0.9, 0.2, 0.2, 0.6
    return m


def test_markers_as_rviz_shows_them():
    world = {"world": np.eye(4)}
    sphere = marker_shape(_marker(2), world)
    assert sphere.kind == "sphere" and sphere.scale == (0.2, 0.2, 0.2)       # a diameter of 0.4
    assert sphere.position == (1.0, 2.0, 1.3) and sphere.rgb == (230, 51, 51) and sphere.opacity == pytest.approx(0.6)
    disc = marker_shape(_marker(3, scale=(0.6, 0.6, 0.02)), world)
    assert disc.kind == "cylinder" and disc.scale == (0.3, 0.3, 0.02)
    assert marker_shape(_marker(9), world) is None                           # text: not drawn
    assert marker_shape(_marker(2, frame="nowhere"), world) is None          # a frame not in /tf
    moved = {"world": np.eye(4), "pelvis": np.eye(4)}
    moved["pelvis"][:3, 3] = (1.0, 0.0, 0.0)
    assert marker_shape(_marker(2, frame="pelvis"), moved).position == (2.0, 2.0, 1.3)
    shown = {}
    array = T["visualization_msgs/msg/MarkerArray"]
    update_markers(shown, array(markers=[_marker(2), _marker(2, ns="hit")]))
    assert set(shown) == {("target", 0), ("hit", 0)}
    update_markers(shown, array(markers=[_marker(2, action=2, ns="hit")]))
    assert set(shown) == {("target", 0)}
    update_markers(shown, array(markers=[_marker(2, action=3)]))
    assert shown == {}


def test_the_page_reads_numbers_as_typed_and_leaves_the_refusing_to_the_graph():
    x, y, z = parse_position("nan 0 1.2")
    assert math.isnan(x) and (y, z) == (0.0, 1.2)          # sent as is: the simulator refuses it
    assert parse_position("0.6, -0.1, 1.3") == (0.6, -0.1, 1.3)
    for bad in ("0.6 0.1", "a b c", ""):
        with pytest.raises(ValueError, match="three numbers"):
            parse_position(bad)
    assert floor_point((0.0, -4.0, 2.0), (0.0, 1.0, -1.0)) == pytest.approx((0.0, -2.0))
    assert floor_point((0.0, 0.0, 2.0), (1.0, 0.0, 0.1)) is None                # looking up: no floor


def test_event_names_are_the_messages():
    text = (ROOT / "src" / "bob_interfaces" / "msg" / "TaskEvent.msg").read_text()
    constants = {int(v): n for n, v in re.findall(r"^uint8 ([A-Z_]+)=(\d+)", text, re.M)}
    assert EVENT_NAMES == constants


def test_the_config_is_data_and_refuses_what_it_does_not_know(tmp_path):
    assert load_config() == ViewerConfig()
    bad = tmp_path / "viewer.yaml"
    bad.write_text("rate_hz: 30\ncamera_fvo_deg: 60\n")
    with pytest.raises(ValueError, match="camera_fvo_deg"):
        load_config(bad)
    bad.write_text("rate_hz: 0\n")
    with pytest.raises(ValueError, match="rate_hz"):
        load_config(bad)


def test_a_description_the_viewer_cannot_draw_says_why():
    for bad in ("<robot", "<robot name='r'><link name='a'/></robot>"):
        with pytest.raises(ValueError, match="robot description"):
            robot_batches(bad)
