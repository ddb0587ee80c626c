"""The playback app runs headless as real nodes; its bag holds every topic, and
is evaluated and drawn from the bag alone."""
import numpy as np
import pytest

from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import bag_summary, read_bag
from bob_sim.bags.bag_view import render_bag
from bob_sim.evaluation.evaluate import evaluate_bag

DURATION = 2.0
STEPS = int(DURATION * 30)


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("playback") / "bag"
    status = run_app("playback", {"duration": str(DURATION), "record": str(path)})
    assert status == 0
    return path


def test_every_topic_of_the_graph_is_in_the_bag(bag):
    s = bag_summary(bag)
    assert s.closed
    counts = {topic: count for topic, (_type, count) in s.topics.items()}
    # One state, clock, joint state, tf and marker message per control step, plus the initial one;
    # lock-step means none is lost and the controller answered each.
    for topic in ("/bob/state", "/clock", "/joint_states", "/tf", "/markers", "/reference/joint_states",
                  "/bob/command"):
        assert counts[topic] == STEPS + 1, topic
    assert counts["/robot_description"] == 1
    assert counts["/bob/events"] >= 1
    assert s.qos["/robot_description"][0].durability.name.lower() == "transient_local"


def test_states_are_consecutive_and_match_the_clock(bag):
    steps, clock = [], []
    for topic, _t, _ts, msg in read_bag(bag, ["/bob/state", "/clock"]):
        if topic == "/bob/state":
            steps.append(msg.step)
        else:
            clock.append(msg.clock.sec + msg.clock.nanosec * 1e-9)
    assert steps == list(range(STEPS + 1))
    np.testing.assert_allclose(np.diff(clock), 1 / 30, atol=1e-6)


def test_tf_carries_world_to_pelvis_and_every_link(bag):
    _, _, _, msg = next(read_bag(bag, ["/tf"]))
    edges = {(t.header.frame_id, t.child_frame_id) for t in msg.transforms}
    assert ("world", "pelvis") in edges and ("world", "reference/pelvis") in edges
    children = {c for _, c in edges}
    for link in ("right_foot", "left_hand", "head", "right_hip_y_link", "reference/right_foot"):
        assert link in children


def test_the_run_is_evaluated_from_the_bag(bag):
    report = evaluate_bag(bag)
    assert report.steps == STEPS
    assert report.falls == 0 and not report.rejected
    assert report.tracking_error_cm["frames"] == STEPS + 1
    assert report.tracking_error_cm["root_relative"]["mean"] < 8.0


def test_the_bag_is_drawn_as_rviz_would(bag, tmp_path):
    import imageio.v2 as imageio
    paths = render_bag(bag, tmp_path, fps=10, width=160, height=120)
    sheet = imageio.imread(paths["sheet"])
    assert sheet.shape[0] == 2 * 120 and sheet.shape[1] == 3 * 160
    frames = imageio.mimread(paths["video"])
    assert len(frames) == pytest.approx(DURATION * 10 + 1, abs=1)
    # Bob is drawn: the picture is not just floor and sky.
    assert np.std(imageio.imread(paths["last"])[..., :3].astype(float)) > 5


def test_realtime_mode_runs_the_same_graph(tmp_path):
    path = tmp_path / "rt"
    assert run_app("playback", {"duration": "1.0", "mode": "realtime", "record": str(path)}) == 0
    steps = [m.step for _, _, _, m in read_bag(path, ["/bob/state"])]
    # Real time holds the latest command between steps: every step is there, in order.
    assert steps[-1] == 30 and steps == sorted(steps)
    report = evaluate_bag(path)
    assert report.falls == 0 and report.tracking_error_cm["root_relative"]["mean"] < 10.0
