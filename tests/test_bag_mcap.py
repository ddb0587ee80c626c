"""MCAP bags, what Foxglove opens and Jazzy's and Kilted's `ros2 bag` write by default.

One lock-step run of the playback app, recorded twice: as sqlite3 (the default) and with
`storage:=mcap`. The MCAP file, decoded by the `mcap` library's ROS 2 support from the
schemas in the file alone (as Foxglove reads it, no ROS types installed), holds message
for message what the sqlite3 bag holds; and every ./bob bag tool (bag-info, bag-diff,
eval-bag, view, view --live's frames) reads the MCAP bag as it reads the sqlite3 one.
"""
import dataclasses
import shutil

import numpy as np
import pytest

from bob_sim.apps.runner import run_app
from bob_sim.bags import bag_cli, bag_diff
from bob_sim.bags.bag import BagError, bag_summary, read_bag
from bob_sim.bags.bag_view import bag_frames, render_bag
from bob_sim.evaluation.evaluate import evaluate_bag
from bob_sim.nodes import topics

DURATION = "1.0"


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("mcap")
    out = {}
    for storage in ("sqlite3", "mcap"):
        out[storage] = root / storage / "bag"
        assert run_app("playback", {"duration": DURATION, "record": str(out[storage]), "storage": storage}) == 0
    return out


def _plain(value):
    """A decoded message as plain Python, whichever library decoded it: rosbags'
    dataclasses and numpy arrays, or mcap_ros2's generated classes and arrays."""
    if dataclasses.is_dataclass(value):         # rosbags keeps a message's constants as fields too
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name != "__msgtype__" and not f.name.isupper()}
    if hasattr(value, "__slots__") and not isinstance(value, (str, bytes)):
        return {name: _plain(getattr(value, name)) for name in value.__slots__ if not name.startswith("_")}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple, np.ndarray)) or type(value).__name__ == "array":
        return [_plain(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def _by_topic_mcap(folder):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (path,) = folder.glob("*.mcap")
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, decoded in reader.iter_decoded_messages(log_time_order=True):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            out.setdefault(channel.topic, []).append(_plain(decoded))
    return out


def _by_topic_sqlite3(folder):
    out = {}
    for topic, _, _, msg in read_bag(folder):
        out.setdefault(topic, []).append(_plain(msg))
    return out


def test_storage_argument_picks_the_format(bags):
    assert bag_summary(bags["sqlite3"]).storage == "sqlite3"
    s = bag_summary(bags["mcap"])
    assert s.storage == "mcap" and s.closed
    assert [p.suffix for p in bags["mcap"].iterdir() if p.suffix in (".mcap", ".db3")] == [".mcap"]


def test_the_mcap_file_alone_decodes_to_the_sqlite3_bag_message_for_message(bags):
    mcap, sqlite = _by_topic_mcap(bags["mcap"]), _by_topic_sqlite3(bags["sqlite3"])
    assert set(mcap) == set(sqlite) and {topics.TF.name, topics.STATE.name, topics.ROBOT_DESCRIPTION.name} <= set(mcap)
    steps = int(float(DURATION) * 30)
    assert len(mcap[topics.STATE.name]) == steps + 1
    for topic in sqlite:
        a, b = mcap[topic], sqlite[topic]
        if topic == topics.EVENTS.name:         # two publishers keep no order between them (bag_diff)
            key = lambda m: (m["header"]["stamp"]["sec"], m["header"]["stamp"]["nanosec"], m["source"])  # noqa: E731
            a, b = sorted(a, key=key), sorted(b, key=key)
        assert len(a) == len(b), topic
        for i, (x, y) in enumerate(zip(a, b)):
            assert x == y, f"{topic} message {i} differs"


def test_every_bag_tool_reads_mcap_as_it_reads_sqlite3(bags, capsys, tmp_path):
    assert bag_cli.main([str(bags["mcap"])]) == 0
    info = capsys.readouterr().out
    assert "(mcap)" in info and topics.TF.name in info
    assert bag_diff.main([str(bags["sqlite3"]), str(bags["mcap"])]) == 0
    assert "the same run" in capsys.readouterr().out
    reports = [evaluate_bag(bags[s]) for s in ("sqlite3", "mcap")]
    assert reports[0].tracking_error_cm == reports[1].tracking_error_cm and reports[0].steps == reports[1].steps
    frames = [bag_frames(bags[s], fps=10) for s in ("sqlite3", "mcap")]
    assert frames[0][0] == frames[1][0] and len(frames[0][1]) == len(frames[1][1]) > 5
    assert all(np.array_equal(a[1]["pelvis"], b[1]["pelvis"]) for a, b in zip(frames[0][1], frames[1][1]))
    paths = render_bag(bags["mcap"], tmp_path / "view", fps=5, width=160, height=120)
    assert paths["video"].stat().st_size > 0


def test_a_whole_mcap_file_reads_without_its_metadata_and_a_cut_one_says_why(bags, tmp_path):
    (path,) = bags["mcap"].glob("*.mcap")
    lone = tmp_path / "lone"
    lone.mkdir()
    shutil.copy(path, lone / path.name)
    # A folder with a closed MCAP file and no metadata.yaml (another tool's, or one whose
    # metadata got lost) reads as the bag it is; so does the file itself.
    for where in (lone, lone / path.name):
        s = bag_summary(where)
        assert s.closed and s.storage == "mcap" and s.message_count == bag_summary(bags["mcap"]).message_count
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / path.name).write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(BagError, match="mcap recover"):
        read_bag(cut)


def test_an_unknown_storage_is_refused_before_anything_starts():
    with pytest.raises(ValueError, match="storage:=parquet"):
        run_app("playback", {"duration": "1", "record": "/tmp/never", "storage": "parquet"})
