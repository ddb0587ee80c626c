"""Tests for bob_sim.bags.bag: rosbag2 writing/reading, rclpy interop, crash safety."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest
import yaml

_PKG_ROOT = Path(__file__).resolve().parents[1]
if str(_PKG_ROOT) not in sys.path:
    sys.path.insert(0, str(_PKG_ROOT))

from bob_sim.bags import bag  # noqa: E402
from bob_sim.bags.bag import (  # noqa: E402
    BagError,
    BagExistsError,
    BagNotFoundError,
    BagRecorder,
    bag_summary,
    make_typestore,
    read_bag,
    recover_bag,
)

STORAGES = ["sqlite3", "mcap"]
INFINITE = {"sec": 9223372036, "nsec": 854775807}


@pytest.fixture(scope="module")
def ts():
    return make_typestore()


def _string(ts, text):
    return ts.types["std_msgs/msg/String"](data=text)


def _metadata(folder: Path) -> dict:
    return yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


# ----------------------------------------------------------------------- typestore


def test_module_is_ros_free():
    code = "import sys, bob_sim.bags.bag; assert 'rclpy' not in sys.modules, 'rclpy imported'"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(_PKG_ROOT), os.environ.get("PYTHONPATH", "")]))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=60)


def test_typestore_has_bob_interfaces_and_tf(ts):
    assert make_typestore() is ts  # cached
    for name in ("BobState", "JointCommand", "SkillSelect", "TaskEvent", "TaskGoal"):
        assert f"bob_interfaces/msg/{name}" in ts.types
    for name in ("tf2_msgs/msg/TFMessage", "sensor_msgs/msg/JointState", "rosgraph_msgs/msg/Clock",
                 "visualization_msgs/msg/MarkerArray", "std_msgs/msg/String"):
        assert name in ts.types


def test_type_hashes_match_rosidl(ts):
    """rosbags' RIHS01 hashes equal those rosidl generated for the installed packages."""
    ament = pytest.importorskip("ament_index_python.packages")
    checked = 0
    for pkg, names in (("bob_interfaces", ["BobState", "JointCommand", "SkillSelect", "TaskEvent", "TaskGoal"]),
                       ("tf2_msgs", ["TFMessage"])):
        try:
            share = Path(ament.get_package_share_directory(pkg))
        except LookupError:
            continue
        for name in names:
            desc = share / "msg" / f"{name}.json"
            if not desc.exists():
                continue
            hashes = {h["type_name"]: h["hash_string"] for h in json.loads(desc.read_text())["type_hashes"]}
            typename = f"{pkg}/msg/{name}"
            assert ts.hash_rihs01(typename) == hashes[typename]
            checked += 1
    if not checked:
        pytest.skip("no rosidl type descriptions installed")


# ------------------------------------------------------------------ rclpy interop


@pytest.fixture(scope="module")
def rclmsgs():
    ser = pytest.importorskip("rclpy.serialization")
    bob = pytest.importorskip("bob_interfaces.msg")
    tf2 = pytest.importorskip("tf2_msgs.msg")
    std = pytest.importorskip("std_msgs.msg")
    sensor = pytest.importorskip("sensor_msgs.msg")
    geom = pytest.importorskip("geometry_msgs.msg")
    return ser, bob, tf2, std, sensor, geom


def _rcl_samples(rclmsgs):
    _, bob, tf2, std, sensor, geom = rclmsgs
    state = bob.BobState()
    state.header.stamp.sec, state.header.stamp.nanosec, state.header.frame_id = 12, 345, "world"
    state.step, state.episode, state.fallen = 2**40 + 7, 3, True
    state.root_pose.position.z = 0.93
    state.root_pose.orientation.w = 1.0
    state.joint_names = ["hip", "knee"]
    state.joint_positions = [0.5, -1.25]
    state.joint_velocities = [0.0, 2.0]
    state.body_names = ["pelvis"]
    state.body_positions = [0.1, 0.2, 0.93]
    state.body_orientations = [0.0, 0.0, 0.0, 1.0]
    state.body_ground_contact = [False]
    state.com.x = -0.5

    tf = tf2.TFMessage()
    t = geom.TransformStamped()
    t.header.frame_id, t.child_frame_id = "world", "pelvis"
    t.transform.translation.y = 1.5
    t.transform.rotation.w = 1.0
    tf.transforms = [t]

    js = sensor.JointState()
    js.name = ["a", "b", "c"]
    js.position = [1.0, 2.0, 3.0]
    js.effort = [0.25]

    skill = bob.SkillSelect()
    skill.name = "walk"
    return [
        ("/bob/state", "bob_interfaces/msg/BobState", state),
        ("/tf", "tf2_msgs/msg/TFMessage", tf),
        ("/robot_description", "std_msgs/msg/String", std.String(data="<robot name='bob'/>")),
        ("/joint_states", "sensor_msgs/msg/JointState", js),
        ("/skill_select", "bob_interfaces/msg/SkillSelect", skill),
    ]


@pytest.mark.parametrize("storage", STORAGES)
def test_rclpy_raw_bytes_roundtrip(tmp_path, rclmsgs, storage):
    ser = rclmsgs[0]
    samples = _rcl_samples(rclmsgs)
    with BagRecorder(tmp_path / "bag", storage=storage) as rec:
        for topic, msgtype, _ in samples:
            qos = "latched" if topic in ("/robot_description", "/skill_select") else "default"
            rec.add_topic(topic, msgtype, qos=qos)
        for i, (topic, _, msg) in enumerate(samples):
            rec.write_raw(topic, 1_000 + i, ser.serialize_message(msg))

    got = {topic: (msgtype, stamp, msg) for topic, msgtype, stamp, msg in read_bag(tmp_path / "bag")}
    assert list(got) == [s[0] for s in samples]  # timestamp order
    msgtype, stamp, state = got["/bob/state"]
    assert (msgtype, stamp) == ("bob_interfaces/msg/BobState", 1_000)
    assert (state.header.stamp.sec, state.header.stamp.nanosec, state.header.frame_id) == (12, 345, "world")
    assert (state.step, state.episode, state.fallen) == (2**40 + 7, 3, True)
    assert state.root_pose.position.z == 0.93 and state.com.x == -0.5
    assert state.joint_names == ["hip", "knee"]
    assert list(state.joint_positions) == [0.5, -1.25]
    assert list(state.body_ground_contact) == [False] and list(state.body_positions) == [0.1, 0.2, 0.93]
    tf = got["/tf"][2]
    assert tf.transforms[0].child_frame_id == "pelvis" and tf.transforms[0].transform.translation.y == 1.5
    assert got["/robot_description"][2].data == "<robot name='bob'/>"
    js = got["/joint_states"][2]  # rclpy's bytes carry 8 stray tail bytes that plain rosbags rejects
    assert js.name == ["a", "b", "c"] and list(js.position) == [1.0, 2.0, 3.0] and list(js.effort) == [0.25]
    skill = got["/skill_select"][2]
    assert skill.name == "walk" and skill.index == -1  # rclpy applied the .msg default


def test_rclpy_trailing_bytes_are_tolerated(ts, rclmsgs):
    """rmw_fastrtps' serialize_message returns its size estimate; rosbags' strict decoder refuses it."""
    ser, _, _, _, sensor, _ = rclmsgs
    js = sensor.JointState(name=["a"], position=[1.0], effort=[0.5])
    raw = ser.serialize_message(js)
    from rosbags.serde import SerdeError

    try:
        ts.deserialize_cdr(raw, "sensor_msgs/msg/JointState")
        strict_ok = True
    except SerdeError:
        strict_ok = False
    msg = bag._deserialize(ts, raw, "sensor_msgs/msg/JointState")
    assert msg.name == ["a"] and list(msg.position) == [1.0] and list(msg.effort) == [0.5]
    assert strict_ok or len(raw) > len(bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/JointState")))


@pytest.mark.parametrize("storage", STORAGES)
def test_rosbags_messages_deserialize_in_rclpy(tmp_path, ts, rclmsgs, storage):
    ser, bob, tf2, std, sensor, geom = rclmsgs
    T = ts.types
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=7, nanosec=8), frame_id="world")
    event = T["bob_interfaces/msg/TaskEvent"](
        header=header, type=1, source="bob_sim", goal_id="g1", detail="hit",
        position=T["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=3.0), value=2.5,
    )
    with BagRecorder(tmp_path / "bag", storage=storage) as rec:
        rec.add_topic("/bob/events", "bob_interfaces/msg/TaskEvent")
        rec.add_topic("/chatter", "std_msgs/msg/String")
        rec.write("/bob/events", 10, event)
        rec.write("/chatter", 11, _string(ts, "hello"))

    from rosbags.rosbag2 import Reader

    with Reader(tmp_path / "bag") as reader:
        raws = {c.topic: raw for c, _, raw in reader.messages()}
    ev = ser.deserialize_message(raws["/bob/events"], bob.TaskEvent)
    assert ev.type == bob.TaskEvent.HIT and ev.source == "bob_sim" and ev.goal_id == "g1"
    assert (ev.header.stamp.sec, ev.header.stamp.nanosec, ev.header.frame_id) == (7, 8, "world")
    assert (ev.position.x, ev.position.y, ev.position.z, ev.value) == (1.0, 2.0, 3.0, 2.5)
    assert ser.deserialize_message(raws["/chatter"], std.String).data == "hello"
    # and rosbags bytes equal rclpy's for the same message
    assert bytes(ts.serialize_cdr(_string(ts, "hello"), "std_msgs/msg/String")) == ser.serialize_message(
        std.String(data="hello"))


def test_qos_from_rclpy():
    qos_mod = pytest.importorskip("rclpy.qos")
    from rclpy.duration import Duration

    profile = qos_mod.QoSProfile(
        depth=1, durability=qos_mod.DurabilityPolicy.TRANSIENT_LOCAL,
        reliability=qos_mod.ReliabilityPolicy.RELIABLE, deadline=Duration(seconds=1, nanoseconds=5),
    )
    q = bag.qos_from_rclpy(profile)
    assert q.durability.name == "TRANSIENT_LOCAL" and q.reliability.name == "RELIABLE"
    assert q.history.name == "KEEP_LAST" and q.depth == 1
    assert tuple(q.deadline) == (1, 5)
    sensor = bag.qos_from_rclpy(qos_mod.qos_profile_sensor_data)
    assert sensor.reliability.name == "BEST_EFFORT" and sensor.depth == 5


# ------------------------------------------------------------------------ metadata


@pytest.mark.parametrize("storage", STORAGES)
def test_metadata_yaml(tmp_path, ts, storage):
    folder = tmp_path / "bag"
    with BagRecorder(folder, storage=storage) as rec:
        rec.add_topic("/robot_description", "std_msgs/msg/String", qos="latched")
        rec.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos="sensor")
        rec.add_topic("/bob/state", "bob_interfaces/msg/BobState")
        rec.write("/robot_description", 100, _string(ts, "<robot/>"))
        JS = ts.types["sensor_msgs/msg/JointState"]
        header = ts.types["std_msgs/msg/Header"](stamp=ts.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                                  frame_id="")
        import numpy as np

        for i in range(3):
            rec.write("/joint_states", 200 + i, JS(header=header, name=["j"], position=np.array([float(i)]),
                                                   velocity=np.array([], float), effort=np.array([], float)))
        assert rec.counts == {"/robot_description": 1, "/joint_states": 3, "/bob/state": 0}

    meta = _metadata(folder)
    assert meta["version"] == 9
    assert meta["storage_identifier"] == storage
    assert meta["message_count"] == 4
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 100
    assert meta["duration"]["nanoseconds"] == 102
    (datafile,) = meta["relative_file_paths"]
    assert (folder / datafile).is_file() and datafile.endswith(".db3" if storage == "sqlite3" else ".mcap")
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert {k: v["message_count"] for k, v in topics.items()} == {
        "/robot_description": 1, "/joint_states": 3, "/bob/state": 0}
    for name, t in topics.items():
        md = t["topic_metadata"]
        assert md["serialization_format"] == "cdr"
        assert md["type_description_hash"] == ts.hash_rihs01(md["type"])
        (profile,) = md["offered_qos_profiles"]  # v9: a YAML list of maps, enum names as strings
        assert profile["history"] == "keep_last"
        assert profile["liveliness"] == "automatic"
        assert profile["deadline"] == profile["lifespan"] == profile["liveliness_lease_duration"] == INFINITE
        assert profile["avoid_ros_namespace_conventions"] is False
    latched = topics["/robot_description"]["topic_metadata"]["offered_qos_profiles"][0]
    assert (latched["durability"], latched["reliability"], latched["depth"]) == ("transient_local", "reliable", 1)
    sensor = topics["/joint_states"]["topic_metadata"]["offered_qos_profiles"][0]
    assert (sensor["durability"], sensor["reliability"]) == ("volatile", "best_effort")
    default = topics["/bob/state"]["topic_metadata"]["offered_qos_profiles"][0]
    assert (default["durability"], default["reliability"], default["depth"]) == ("volatile", "reliable", 10)

    summary = bag_summary(folder)
    assert summary.closed and summary.storage == storage
    assert summary.topics == {"/robot_description": ("std_msgs/msg/String", 1),
                              "/joint_states": ("sensor_msgs/msg/JointState", 3),
                              "/bob/state": ("bob_interfaces/msg/BobState", 0)}
    assert (summary.start_ns, summary.end_ns, summary.duration_ns, summary.message_count) == (100, 202, 102, 4)
    assert summary.qos["/robot_description"][0].durability.name == "TRANSIENT_LOCAL"


@pytest.mark.parametrize("storage", STORAGES)
def test_storage_embeds_definitions_and_qos(tmp_path, ts, storage):
    folder = tmp_path / "bag"
    with BagRecorder(folder, storage=storage) as rec:
        rec.add_topic("/robot_description", "std_msgs/msg/String", qos="latched")
        rec.add_topic("/bob/state", "bob_interfaces/msg/BobState")
    from rosbags.rosbag2 import Reader

    datafile = next(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap"))
    with Reader(datafile) as reader:  # the storage file alone, ignoring metadata.yaml
        conns = {c.topic: c for c in reader.connections}
    state = conns["/bob/state"].msgdef
    assert state.format.name == "MSG"
    assert "geometry_msgs/Pose root_pose" in state.data and "MSG: std_msgs/Header" in state.data
    assert conns["/robot_description"].ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
    if storage == "sqlite3":
        con = sqlite3.connect(datafile)
        qos_text = dict(con.execute("SELECT name, offered_qos_profiles FROM topics"))
        defs = dict(con.execute("SELECT topic_type, encoding FROM message_definitions"))
        con.close()
        assert yaml.safe_load(qos_text["/robot_description"])[0]["durability"] == "transient_local"
        assert defs == {"std_msgs/msg/String": "ros2msg", "bob_interfaces/msg/BobState": "ros2msg"}


# ---------------------------------------------------------------- errors & misuse


def test_refuses_existing_folder(tmp_path, ts):
    folder = tmp_path / "bag"
    with BagRecorder(folder) as rec:
        rec.add_topic("/chatter", "std_msgs/msg/String")
        rec.write("/chatter", 1, _string(ts, "first run"))
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    for storage in STORAGES:
        with pytest.raises(BagExistsError, match="exists already"):
            BagRecorder(folder, storage=storage)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileExistsError):
        BagRecorder(empty)
    assert [m.data for *_, m in read_bag(folder)] == ["first run"]


def test_missing_and_corrupt_bags(tmp_path):
    with pytest.raises(BagNotFoundError, match="no bag"):
        read_bag(tmp_path / "nope")  # raises at the call, not at iteration
    with pytest.raises(FileNotFoundError):
        bag_summary(tmp_path / "nope")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BagNotFoundError, match="not a rosbag2 bag"):
        bag_summary(empty)
    bad_yaml = tmp_path / "bad_yaml"
    bad_yaml.mkdir()
    (bad_yaml / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping\n")
    with pytest.raises(BagError):
        read_bag(bad_yaml)
    bad_db = tmp_path / "bad_db"
    bad_db.mkdir()
    (bad_db / "bad_db.db3").write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(BagError):
        bag_summary(bad_db)
    missing_file = tmp_path / "missing_file"
    with BagRecorder(missing_file) as rec:
        rec.add_topic("/chatter", "std_msgs/msg/String")
    (missing_file / "missing_file.db3").unlink()
    with pytest.raises(BagError, match="missing"):
        list(read_bag(missing_file))


def test_misuse_errors(tmp_path, ts):
    with pytest.raises(BagError, match="unknown storage"):
        BagRecorder(tmp_path / "x", storage="rosbag1")
    rec = BagRecorder(tmp_path / "bag")
    rec.add_topic("/chatter", "std_msgs/msg/String")
    with pytest.raises(BagError, match="added already"):
        rec.add_topic("/chatter", "std_msgs/msg/String")
    with pytest.raises(BagError, match="unknown message type"):
        rec.add_topic("/x", "nope_msgs/msg/Nope")
    with pytest.raises(BagError, match="unknown QoS preset"):
        rec.add_topic("/y", "std_msgs/msg/String", qos="latchd")
    with pytest.raises(BagError, match="not added"):
        rec.write_raw("/other", 1, b"\x00\x01\x00\x00")
    with pytest.raises(BagError, match="non-negative"):
        rec.write_raw("/chatter", -5, b"")
    with pytest.raises(BagError, match="takes std_msgs/msg/String"):
        rec.write("/chatter", 1, ts.types["std_msgs/msg/Bool"](data=True))
    rec.close()
    rec.close()  # idempotent
    assert rec.closed
    with pytest.raises(BagError, match="closed"):
        rec.write("/chatter", 1, _string(ts, "late"))
    with pytest.raises(BagError, match="no topic"):
        read_bag(tmp_path / "bag", topics=["/missing"])


def test_exception_in_with_block_still_closes(tmp_path, ts):
    folder = tmp_path / "bag"
    with pytest.raises(RuntimeError):
        with BagRecorder(folder) as rec:
            rec.add_topic("/chatter", "std_msgs/msg/String")
            rec.write("/chatter", 1, _string(ts, "kept"))
            raise RuntimeError("node crashed in Python")
    assert bag_summary(folder).closed
    assert [m.data for *_, m in read_bag(folder)] == ["kept"]


def test_topic_filter_and_order(tmp_path, ts):
    folder = tmp_path / "bag"
    with BagRecorder(folder) as rec:
        rec.add_topic("/a", "std_msgs/msg/String")
        rec.add_topic("/b", "std_msgs/msg/String")
        for stamp, topic in [(30, "/a"), (10, "/b"), (20, "/a"), (40, "/b")]:
            rec.write(topic, stamp, _string(ts, f"{topic}{stamp}"))
    assert [(t, s) for t, _, s, _ in read_bag(folder)] == [("/b", 10), ("/a", 20), ("/a", 30), ("/b", 40)]
    assert [m.data for *_, m in read_bag(folder, topics=["/a"])] == ["/a20", "/a30"]


def test_write_from_another_thread(tmp_path, ts):
    folder = tmp_path / "bag"
    rec = BagRecorder(folder, commit_every=5)
    rec.add_topic("/chatter", "std_msgs/msg/String")
    errors = []

    def worker(offset):
        try:
            for i in range(20):
                rec.write("/chatter", offset + i, _string(ts, str(offset + i)))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(k * 100,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    rec.close()
    assert not errors
    assert bag_summary(folder).topics["/chatter"] == ("std_msgs/msg/String", 60)


# -------------------------------------------------------------------- crash safety

_CHILD = textwrap.dedent(
    """
    import os, signal, sys
    from bob_sim.bags.bag import BagRecorder, make_typestore
    folder, storage = sys.argv[1], sys.argv[2]
    ts = make_typestore()
    S = ts.types["std_msgs/msg/String"]
    kwargs = {{"commit_every": 50, "commit_interval_s": 3600.0}} if storage == "sqlite3" else {{}}
    rec = BagRecorder(folder, storage=storage, **kwargs)
    rec.add_topic("/robot_description", "std_msgs/msg/String", qos="latched")
    rec.add_topic("/chatter", "std_msgs/msg/String")
    rec.write("/robot_description", 1, S(data="<robot/>"))
    for i in range({n}):
        rec.write("/chatter", 10 + i, S(data="x" * 200 + str(i)))
    print("written", flush=True)
    os.kill(os.getpid(), signal.SIGKILL)  # no close, no finally, no atexit
    """
)


def _run_killed_child(folder: Path, storage: str, n: int) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(_PKG_ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", _CHILD.format(n=n), str(folder), storage],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert "written" in proc.stdout


def test_killed_recorder_leaves_readable_bag_default_storage(tmp_path):
    assert bag.DEFAULT_STORAGE == "sqlite3"
    folder = tmp_path / "bag"
    _run_killed_child(folder, bag.DEFAULT_STORAGE, n=130)
    assert not (folder / "metadata.yaml").exists()  # the recorder never closed

    # 1 latched message committed at once + 100 /chatter messages (two commits of 50);
    # the last 30 were in the open transaction and are rolled back.
    summary = bag_summary(folder)
    assert not summary.closed and summary.storage == "sqlite3"
    assert summary.topics == {"/robot_description": ("std_msgs/msg/String", 1), "/chatter": ("std_msgs/msg/String", 100)}
    assert summary.qos["/robot_description"][0].durability.name == "TRANSIENT_LOCAL"
    msgs = list(read_bag(folder))
    assert msgs[0][0] == "/robot_description" and msgs[0][3].data == "<robot/>"
    assert [m.data for t, _, _, m in msgs if t == "/chatter"] == ["x" * 200 + str(i) for i in range(100)]

    # recover_bag turns it into a normal closed bag (what `ros2 bag reindex` does)
    assert recover_bag(folder) is True
    assert recover_bag(folder) is False
    meta = _metadata(folder)
    assert meta["version"] == 9 and meta["message_count"] == 101
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics["/chatter"]["message_count"] == 100
    assert topics["/robot_description"]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    after = bag_summary(folder)
    assert after.closed and after.topics == summary.topics and after.duration_ns == summary.duration_ns
    assert len(list(read_bag(folder))) == 101


_CHILD_HOT_JOURNAL = textwrap.dedent(
    """
    import os, signal, sys
    import bob_sim.bags.bag as bag
    bag._MAX_PENDING_BYTES = 1 << 40  # let one transaction outgrow SQLite's page cache
    S = bag.make_typestore().types["std_msgs/msg/String"]
    rec = bag.BagRecorder(sys.argv[1], commit_every=10**9, commit_interval_s=1e9)
    rec.add_topic("/chatter", "std_msgs/msg/String")
    for i in range(10):
        rec.write("/chatter", i, S(data=str(i)))
    rec.flush()
    for i in range(40):
        rec.write("/chatter", 100 + i, S(data="y" * 100_000))
    print("written", flush=True)
    os.kill(os.getpid(), signal.SIGKILL)
    """
)


def test_killed_mid_transaction_hot_journal_is_rolled_back(tmp_path):
    """A kill after SQLite spilled uncommitted pages into the .db3 leaves a hot journal."""
    folder = tmp_path / "bag"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(_PKG_ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", _CHILD_HOT_JOURNAL, str(folder)],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    journal = folder / "bag.db3-journal"
    assert journal.exists() and journal.read_bytes()[:8] != bytes(8)  # hot: header written
    summary = bag_summary(folder)
    assert summary.topics == {"/chatter": ("std_msgs/msg/String", 10)}
    assert [m.data for *_, m in read_bag(folder)] == [str(i) for i in range(10)]
    assert not journal.exists()  # SQLite rolled the transaction back


def test_killed_recorder_mcap_is_unreadable(tmp_path):
    """Documents why mcap is not the default: a killed mcap recording cannot be read."""
    folder = tmp_path / "bag"
    _run_killed_child(folder, "mcap", n=130)
    assert not (folder / "metadata.yaml").exists()
    with pytest.raises(BagError, match="mcap"):
        read_bag(folder)
    with pytest.raises(BagError, match="mcap"):
        bag_summary(folder)


def test_a_bag_recorded_before_a_message_gained_a_field_still_reads(tmp_path):
    """A bag keeps each type's definition as it was recorded; JointCommand has gained
    a field since (after_reference), and CDR has no field names: the bag's own
    definition must be used to read it."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    old_text = "std_msgs/Header header\nuint64 step\nstring[] joint_names\nfloat64[] positions\n"
    old = get_typestore(Stores.ROS2_KILTED)
    old.register(get_types_from_msg(old_text, "bob_interfaces/msg/JointCommand"))
    Cmd, Header, Time = (old.types[t] for t in ("bob_interfaces/msg/JointCommand", "std_msgs/msg/Header",
                                                 "builtin_interfaces/msg/Time"))
    folder = tmp_path / "old"
    rec = BagRecorder(folder, typestore=old)
    rec.add_topic("/bob/command", "bob_interfaces/msg/JointCommand")
    for step in range(3):
        rec.write("/bob/command", 10 + step, Cmd(header=Header(stamp=Time(sec=step, nanosec=0), frame_id=""),
                                                 step=step, joint_names=[], positions=np.full(28, 0.5 * step)))
    rec.close()
    assert "after_reference" in [f[0] for f in make_typestore().fielddefs["bob_interfaces/msg/JointCommand"][1]]
    msgs = [m for _, _, _, m in read_bag(folder)]
    assert [m.step for m in msgs] == [0, 1, 2]
    assert list(msgs[2].positions) == [1.0] * 28 and not hasattr(msgs[2], "after_reference")


def test_bag_diff_finds_the_first_message_where_two_runs_part(tmp_path, ts):
    from bob_sim.bags.bag_diff import compare
    Cmd, Header, Time = (ts.types[t] for t in ("bob_interfaces/msg/JointCommand", "std_msgs/msg/Header",
                                                "builtin_interfaces/msg/Time"))

    def record(name, wobble_at=None):
        rec = BagRecorder(tmp_path / name)
        rec.add_topic("/bob/command", "bob_interfaces/msg/JointCommand")
        rec.add_topic("/chatter", "std_msgs/msg/String")
        for step in range(5):
            q = np.full(28, 0.1 * step)
            if step == wobble_at:
                q[3] += 1e-12                   # floats are compared exactly
            rec.write("/bob/command", 1000 * step + len(name),    # the recorder's clock differs: ignored
                      Cmd(header=Header(stamp=Time(sec=step, nanosec=0), frame_id=""), step=step,
                          joint_names=[], positions=q, after_reference=False))
        rec.write("/chatter", 1, _string(ts, "hello"))
        rec.close()
        return tmp_path / name

    a, same, other = record("a"), record("same"), record("other", wobble_at=3)
    assert set(compare(a, same).values()) == {None}
    diff = compare(a, other)
    assert diff["/chatter"] is None
    assert diff["/bob/command"].startswith("message 3 (step 3): positions[3]")


def test_bag_diff_takes_two_nodes_events_at_one_stamp_in_either_order(tmp_path, ts):
    """The simulator's RESPAWN and the policy node's SKILL_CHANGED it brings share a stamp
    and reach the recorder in either order: the same run. Each node's own order counts."""
    from bob_sim.bags.bag_diff import compare
    Event, Header, Time, Point = (ts.types[t] for t in ("bob_interfaces/msg/TaskEvent", "std_msgs/msg/Header",
                                                         "builtin_interfaces/msg/Time", "geometry_msgs/msg/Point"))

    def event(kind, source, detail, x=0.0):
        return Event(header=Header(stamp=Time(sec=8, nanosec=666666667), frame_id=""), type=kind, source=source,
                     goal_id="", detail=detail, position=Point(x=x, y=0.0, z=0.0), value=0.0)

    def record(name, events):
        rec = BagRecorder(tmp_path / name)
        rec.add_topic("/bob/events", "bob_interfaces/msg/TaskEvent")
        for i, e in enumerate(events):
            rec.write("/bob/events", i, e)
        rec.close()
        return tmp_path / name

    respawn, walk, kick = event(10, "bob_sim", "walk", 1.31), event(7, "bob_policy", "walk"), \
        event(7, "bob_policy", "spinkick")
    a = record("a", [respawn, walk, kick])
    assert compare(a, record("b", [walk, respawn, kick]))["/bob/events"] is None
    assert compare(a, record("c", [walk, kick, respawn]))["/bob/events"] is None
    # One node's own two events in the other order: a different run.
    assert compare(a, record("d", [respawn, kick, walk]))["/bob/events"] is not None


def test_a_flood_of_latched_messages_is_committed_at_a_bounded_rate(tmp_path, monkeypatch):
    """A latched message is committed once latched_commit_s has passed since the last
    commit, not each one: 200 selections in a burst cost a handful of commits, and the
    last is committed by the next write after the interval."""
    from bob_sim.bags.bag import BagRecorder, make_typestore
    S = make_typestore().types["std_msgs/msg/String"]
    rec = BagRecorder(tmp_path / "bag", commit_interval_s=3600.0, commit_every=10_000, latched_commit_s=0.05)
    rec.add_topic("/skill_select", "std_msgs/msg/String", qos="latched")
    rec.add_topic("/chatter", "std_msgs/msg/String")
    commits = []
    real = rec._commit
    monkeypatch.setattr(rec, "_commit", lambda: (commits.append(1), real()))
    for i in range(200):
        rec.write("/skill_select", i, S(data=str(i)))
    assert len(commits) <= 2, len(commits)
    import time as _t
    _t.sleep(0.06)
    rec.write("/chatter", 1000, S(data="x"))        # the next write after the interval commits the tail
    assert rec._pending == 0
    rec.close()
