"""Faults and lifecycle (issue 21), each as a whole-system test: real node processes,
signals sent as a user or a process manager would, the bag read back.

1. SIGTERM or SIGHUP to `./bob launch` stops every node and closes the bag.
2. A dead controller is noticed (a TIMEOUT event), Bob's last targets are held, and
   a controller that comes back gets a fresh start (a reset), not Bob lying fallen.
3. `/bob/reset` `default` puts Bob where the running skill carries on: no fall.
4. Absurd commands are refused with their reason, the last valid one kept; targets
   a little past a range are clipped and counted.
5. A run with resets: `duration` counts the whole run, eval-bag reports each episode.
6. SIGINT to a busy real-time simulator: no callback publishes into a dead context.
7. A recorder that falls behind where nothing waits for it (real time): the states
   its queues dropped are counted and said, not hidden. (In lock-step it answers each
   state, so it never falls behind: tests/test_soak.py.)
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from bob_interfaces.msg import BobState, JointCommand, TaskEvent
from bob_interfaces.srv import ResetSim
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from bob_description.ros.tf import stamp_to_sec
from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import bag_summary, read_bag
from bob_sim.evaluation.evaluate import evaluate_bag, write_report
from bob_sim.nodes import topics
from test_sim_node_bad_input import Graph

ROOT = Path(__file__).resolve().parents[1]


class Seen(Graph):
    """What the test node sees of the graph (states, events), and can send into it."""

    def event(self, kind: int, text: str = "", source: str = "bob_sim"):
        return next((e for e in self.events if e.type == kind and text in e.detail and e.source == source), None)

    def wait(self, condition, timeout: float = 60.0, what: str = "") -> None:
        assert self.ros.spin_until(condition, timeout), f"timed out waiting for {what}"

    def time(self) -> float:
        return stamp_to_sec(self.states[-1].header.stamp) if self.states else -1.0


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"


def _consecutive_steps(bag: Path) -> list[list[int]]:
    """The steps of the bag's states, one list per episode, each checked to go up by one."""
    runs: list[list[int]] = []
    last = None
    for _, _, _, m in read_bag(bag, [topics.STATE.name]):
        if last is None or m.episode != last.episode:
            runs.append([])
        if not runs[-1] or runs[-1][-1] != m.step:       # a state sent again (same step) is one step
            runs[-1].append(m.step)
        last = m
    for steps in runs:
        assert steps == list(range(steps[0], steps[0] + len(steps))), f"a step is missing: {steps[:50]}"
    return runs


# -- 1. stopping ----------------------------------------------------------------------------
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_to_the_launcher_stops_every_node_and_closes_the_bag(ros, tmp_path, sig):
    bag = tmp_path / "bag"
    seen = Seen(ros)
    log = tmp_path / "launch.log"
    with open(log, "w") as out:
        launcher = subprocess.Popen([str(ROOT / "bob"), "launch", "playback", f"record:={bag}"], stdout=out,
                                    stderr=subprocess.STDOUT, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    pids = []
    try:
        seen.wait(lambda: len(seen.states) >= 60, what="60 lock-step states")
        pids = [int(p) for p in re.findall(r"\[launch\] started \S+ \(pid (\d+)\)", log.read_text())]
        assert len(pids) == 3 and all(_alive(p) for p in pids)          # simulator, recorder, controller
        launcher.send_signal(sig)
        code = launcher.wait(30)
        assert code == 128 + sig, log.read_text()[-3000:]
        assert not [p for p in pids if _alive(p)], f"nodes left running after {sig.name}:\n{log.read_text()[-3000:]}"
    finally:
        if launcher.poll() is None:
            launcher.kill()
        for p in pids:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
    text = log.read_text()
    assert "Traceback" not in text and "context is invalid" not in text, text[-3000:]
    assert "bag closed" in text
    summary = bag_summary(bag)
    assert summary.closed
    counts = {t: n for t, (_type, n) in summary.topics.items()}
    # The whole run replays: every message readable, each state answered (the last at most not).
    assert sum(1 for _ in read_bag(bag)) == summary.message_count
    assert counts["/bob/state"] >= 60 and 0 <= counts["/bob/state"] - counts["/bob/command"] <= 1
    _consecutive_steps(bag)


# -- 2. a dead controller -------------------------------------------------------------------------
def test_a_dead_controller_is_noticed_and_one_that_comes_back_gets_a_fresh_start(ros, start_node, tmp_path):
    """Real time, the trained walk in full physics, as in the strike app. The policy node is
    killed (-9) mid-walk: the simulator reports it after its command_timeout (1 s) and holds the
    last targets. A new policy node answers: the simulator resets, and Bob walks on."""
    bag = tmp_path / "bag"
    seen = Seen(ros)
    sim = start_node("bob_sim", "sim_node", "bob_sim", mode="realtime", reference_clip="deepmimic/walk",
                     root_mode="skill", reset_mode="clip", min_subscribers=2, wait_for="bob_policy,bob_recorder")
    recorder = start_node("bob_sim", "recorder_node", "bob_recorder", output=str(bag))
    policy = dict(controller="skills", policy_set="strike", handover=True)
    first = start_node("bob_policy", "policy_node", "bob_policy", **policy)
    # Bob on his feet when the controller dies. Real time on a loaded machine can topple
    # him in the first seconds (once in a CI run, at 1.7 s), and the policy set's recovery
    # puts him back up within 2 s: wait for him up again rather than fail on it.
    seen.wait(lambda: seen.time() >= 3.0 and not seen.states[-1].fallen, timeout=30,
              what="3 s of walking, Bob on his feet")
    first.proc.kill()
    killed_at = time.monotonic()
    seen.wait(lambda: seen.event(TaskEvent.TIMEOUT, "controller lost"), timeout=10, what="the controller lost")
    noticed = time.monotonic() - killed_at
    lost = seen.event(TaskEvent.TIMEOUT, "controller lost")
    assert lost.goal_id == "" and "holding Bob's last PD targets" in lost.detail
    assert noticed < 3.0, f"noticed {noticed:.2f} s after the kill"
    episode = seen.states[-1].episode
    ros.spin_until(lambda: False, timeout=2.0)          # Bob, without a controller, most likely falls
    second = start_node("bob_policy", "policy_node", "bob_policy_2", **policy)
    seen.wait(lambda: seen.event(TaskEvent.RESET, "came back"), what="a reset for the returning controller")
    seen.wait(lambda: seen.states[-1].episode > episode and seen.time() >= 5.0, what="5 s of the new episode")
    new = [s for s in seen.states if s.episode > episode]
    down = [round(stamp_to_sec(s.header.stamp), 2) for s in new if s.fallen]
    # Bob starts the new episode on his feet, on the new controller's walk, and does not stay
    # down: on a loaded machine real time can still topple him, then the policy set's
    # recovery puts him back up within its 2 s (a RESPAWN).
    assert new[0].step == 0 and not (down and down[0] < 1.0), f"fell {down[:1]} s in:\n{second.output()[-3000:]}"
    assert not new[-1].fallen, f"Bob lies fallen 5 s into the fresh start (fell at {down[:1]} s)"
    fell = [s for s in seen.states if s.episode == episode and s.fallen]
    print(f"\ncontroller lost noticed {noticed:.2f} s after the kill; Bob "
          + (f"fell {stamp_to_sec(fell[0].header.stamp) - stamp_to_sec(lost.header.stamp):.2f} s after it"
             if fell else "did not fall") + f"; new episode: {len(new)} states, fell at {down[:1]} s")
    for node in (sim, second, recorder):               # the recorder last: it closes the bag
        node.stop()
    # The bag says it too: the loss, the reset for the controller, and Bob up in the new episode.
    events = [m for _, _, _, m in read_bag(bag, [topics.EVENTS.name])]
    assert any(e.type == TaskEvent.TIMEOUT and "controller lost" in e.detail for e in events)
    assert any(e.type == TaskEvent.RESET and "came back" in e.detail for e in events)
    report = evaluate_bag(bag)
    assert len(report.episodes) >= 2 and report.episodes[-1]["falls"] == 0


# -- 3 and 5. resets: Bob carries on, `duration` counts the whole run, eval-bag per episode ----------
DURATION = 7.0


def test_default_resets_keep_bob_on_his_feet_and_the_run_is_reported_per_episode(ros, tmp_path):
    """The strike app (its trained walk, full physics, lock-step) with two `default` resets
    in its 7 s: Bob does not fall after them, the app still ends after 7 simulated s in
    all, and eval-bag reports three episodes laid end to end."""
    bag = tmp_path / "bag"
    seen = Seen(ros)
    reset = seen.reset
    log = open(tmp_path / "app.log", "w")
    status = {}
    app = threading.Thread(target=lambda: status.update(code=run_app(
        "strike", {"duration": str(DURATION), "record": str(bag)}, log=log)))
    app.start()
    replies = []
    try:
        # The service found once the run is up, not at the first reset: discovery took wall
        # seconds on a loaded machine while lock-step ran on, through a run of fixed length.
        seen.wait(lambda: seen.states, what="the first state")
        assert reset.wait_for_service(timeout_sec=30)
        for after in (2.0, 1.5):
            episode = replies[-1].episode if replies else None
            seen.wait(lambda: seen.states and (episode is None or seen.states[-1].episode == episode)
                      and seen.time() >= after, what=f"{after} s into the episode")
            future = reset.call_async(ResetSim.Request(mode="default"))
            seen.wait(future.done, what="the reset's answer")
            assert future.result().success, future.result().message
            replies.append(future.result())
        app.join(180)
    finally:
        log.close()
    text = (tmp_path / "app.log").read_text()
    assert status.get("code") == 0, text[-3000:]
    assert not re.search(r"at frame -\d", text), "the policy node kept a frame of the episode before"
    # Bob did not fall: not after the resets, not at all.
    assert not [e for e in seen.events if e.type == TaskEvent.FALL], text[-3000:]
    runs = _consecutive_steps(bag)
    assert len(runs) == 3 and runs[0][0] == 0
    # `duration` is the run's simulated time, not the last episode's.
    assert sum(r[-1] - r[0] for r in runs) == round(DURATION * 30)
    report = evaluate_bag(bag)
    assert report.steps == round(DURATION * 30) and report.sim_seconds == pytest.approx(DURATION)
    eps = report.episodes
    assert [e["episode"] for e in eps] == [replies[0].episode - 1, replies[0].episode, replies[1].episode]
    assert [e["steps"] for e in eps] == [r[-1] - r[0] for r in runs]
    assert eps[0]["start"] == pytest.approx(0.0) and all(
        b["start"] == pytest.approx(a["end"]) for a, b in zip(eps, eps[1:]))
    assert eps[-1]["end"] == pytest.approx(DURATION) and all(e["falls"] == 0 for e in eps)
    # Everything on the run's time: the tracking error runs 0..7 s, ordered, with no spike
    # where an episode starts; the skill timeline does not overlap itself.
    t = np.array(report.series["time"])
    assert t.min() >= -1e-6 and t.max() <= DURATION + 1e-6 and np.all(np.diff(t) >= 0)
    assert report.tracking_error_cm["global"]["max"] < 50.0, report.tracking_error_cm
    timeline = report.skills["timeline"]
    assert all(a["end"] <= b["start"] + 1e-9 for a, b in zip(timeline, timeline[1:]))
    assert [s["start"] for s in timeline if s["skill"] == "walk"][:3] == pytest.approx([e["start"] for e in eps])
    print("\nepisodes:", [{k: round(e[k], 2) if isinstance(e[k], float) else e[k]
                           for k in ("episode", "start", "seconds", "steps", "falls")} for e in eps])
    paths = write_report(report, tmp_path / "eval")
    assert paths["timeline"].stat().st_size > 10_000 and paths["plot"].exists()
    assert all("at its first frame" in r.message for r in replies)      # the reset says where Bob went


# -- 4. absurd commands ------------------------------------------------------------------------
def test_absurd_commands_are_refused_and_the_last_valid_one_is_kept(ros, start_node):
    """Lock-step, Bob's root pinned (he cannot fall, so only the targets move him)."""
    sim = start_node("bob_sim", "sim_node", "bob_sim", mode="lockstep", root_mode="fixed", reference_clip="",
                     min_subscribers=1, lockstep_resend=0.2, command_margin=0.5)
    seen = Seen(ros)
    seen.wait(lambda: seen.states, what="the first state")

    def command(positions, names=()):
        step = seen.states[-1].step
        seen.cmd.publish(JointCommand(step=step, positions=[float(v) for v in positions], joint_names=list(names)))
        return step

    step = command([0.0] * 28)
    seen.wait(lambda: seen.states[-1].step == step + 1, what="a step on a valid command")
    command([1e9, -1e9] * 14)
    seen.wait(lambda: seen.event(TaskEvent.REJECTED, "past their joint ranges"), what="the absurd command refused")
    why = seen.event(TaskEvent.REJECTED, "past their joint ranges").detail
    assert "28 targets more than 0.5 rad past" in why and "keeping the last valid one" in why
    # Lock-step does not step on it; the next commands name one joint only: the others keep
    # the last valid targets (0), not the absurd ones clipped to their ranges.
    ros.spin_until(lambda: False, timeout=0.5)
    assert seen.states[-1].step == step + 1
    for _ in range(15):
        s = command([0.1], names=["right_knee"])
        seen.wait(lambda: seen.states[-1].step == s + 1, what="a step on a one-joint command")
    last = seen.states[-1]
    q = dict(zip(last.joint_names, np.abs(np.array(last.joint_positions)).round(2)))
    assert max(q.values()) < 0.25, f"joints moved toward the absurd targets: {q}"
    # Within the margin: clipped to the range, counted and said (the knee's range starts at 0).
    s = command([-0.2], names=["right_knee"])
    seen.wait(lambda: seen.states[-1].step == s + 1, what="a step on a command 0.2 rad past a range")
    ros.spin_until(lambda: "clipped to the joint ranges" in sim.output(), timeout=5)
    assert re.search(r"clipped to the joint ranges: 1 command\(s\).*0\.200 rad past \(right_knee\)", sim.output())


# -- 6. shutdown ---------------------------------------------------------------------------------
def test_sigint_to_a_busy_realtime_simulator_never_races_its_timer(ros, start_node):
    """20x real time with /tf and /joint_states listened to: its timer is nearly always in a
    step, publishing, when the signal comes (rclpy's own handler shut the context down
    under it: 7 of 8 stops logged `publisher's context is invalid`)."""
    got = []
    ros.node.create_subscription(JointState, topics.JOINT_STATES.name, got.append, topics.qos(topics.JOINT_STATES))
    ros.node.create_subscription(TFMessage, topics.TF.name, lambda _m: None, topics.qos(topics.TF))
    for i in range(4):
        got.clear()
        sim = start_node("bob_sim", "sim_node", f"bob_sim_{i}", mode="realtime", realtime_factor=20.0,
                         reference_clip="deepmimic/walk", min_subscribers=0)
        assert ros.spin_until(lambda: len(got) >= 30, timeout=60), sim.output()[-2000:]
        sim.proc.send_signal(signal.SIGINT)
        assert ros.spin_until(lambda: sim.proc.poll() is not None, timeout=15)
        out = sim.output()
        assert sim.proc.returncode == 0, out[-2000:]
        for bad in ("Traceback", "context is invalid", "Exception in"):
            assert bad not in out, out[-2000:]
        assert "SIGINT: stopping after" in out


# -- 7. a recorder behind ------------------------------------------------------------------------
def test_a_recorder_behind_in_real_time_counts_and_says_the_states_it_missed(ros, start_node, tmp_path):
    """A burst of 600 states (episode 1, steps 0..599) far faster than the recorder writes,
    into queues of 5: it misses some, and says how many, matching the gaps in its bag."""
    bag = tmp_path / "bag"
    rec = start_node("bob_sim", "recorder_node", "bob_recorder", output=str(bag), topics=[topics.STATE.name],
                     queue_depth=5)
    pub = ros.node.create_publisher(BobState, topics.STATE.name, topics.qos(topics.STATE))
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0), "the recorder never subscribed"
    ros.spin_until(lambda: False, timeout=0.5)          # discovery settles
    state = BobState(episode=1, joint_positions=[0.1] * 28, joint_velocities=[0.1] * 28,
                     body_positions=[0.0] * 60, body_orientations=[0.0] * 80)
    for step in range(600):
        state.step = step
        pub.publish(state)
    ros.spin_until(lambda: False, timeout=2.0)
    rec.proc.send_signal(signal.SIGINT)
    assert rec.proc.wait(20) == 0, rec.output()
    steps = [m.step for _, _, _, m in read_bag(bag)]
    in_bag_gaps = sum(b - a - 1 for a, b in zip(steps, steps[1:]))
    out = rec.output()
    said = re.search(r"bag closed: (\d+) messages on 1 topics; (\d+) states missed", out)
    assert said, out[-2000:]
    assert steps == sorted(steps) and int(said.group(1)) == len(steps) < 600, out[-2000:]
    assert int(said.group(2)) == in_bag_gaps > 0, f"{len(steps)} states in the bag: {steps[:20]} ..."
    assert "states never reached the recorder" in out


def test_the_run_clock_lays_episodes_end_to_end_and_places_each_message_in_its_own():
    """ROS-free: a reset (episode 1 -> 2, clock from 0) and a restarted simulator (episode 1
    again), each message placed by its stamp and when it came."""
    from bob_sim.evaluation.timeline import RunClock
    dt, states, recv = 1 / 30, [], 0
    for episode, steps in ((1, 90), (2, 30), (1, 60)):          # 3 s, then 1 s, then 2 s
        for k in range(steps + 1):
            recv += 10_000_000
            states.append((episode, k, k * dt, recv))
    clock = RunClock(states)
    assert [(e.number, e.steps) for e in clock.episodes] == [(1, 90), (2, 30), (1, 60)]
    assert [round(e.start, 6) for e in clock.episodes] == [0.0, 3.0, 4.0] and clock.end == pytest.approx(6.0)
    # Stamped 0.5 s: in each episode there is such a state; the one received nearest decides.
    first, second, third = (states[15][3], states[91 + 15][3], states[91 + 31 + 15][3])
    assert [clock.run_time(0.5, r + 1000) for r in (first, second, third)] == pytest.approx([0.5, 3.5, 4.5])
    # A stamp no state has (a goal stamped between steps): the episode spanning it, received nearest.
    assert clock.run_time(0.51, second) == pytest.approx(3.51) and clock.episode_of(2.5, third) == 0
