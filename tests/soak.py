"""Soak: the strike app in lock-step for a while under a scripted flood of skill
selections and strike goals (bad ones among them), recorded; then checked.

    python tests/soak.py --seconds 600 --out runs/soak     # the benchmark: 10 simulated minutes
    tests/test_soak.py                                      # the short version CI runs

Checks (each a number in the result, and `problems` lists what failed):
  - memory: each node's resident set (VmRSS) sampled once a wall second; its growth
    from the end of the warm-up (the first quarter of the run) to the end stays
    within `--rss-bound` MiB;
  - no lost step: the simulator took `seconds` of steps and the policy node answered
    each (their own counts); the bag holds a state for every one of them (as many
    distinct states as steps taken, plus each episode's step 0), every episode's
    states go up one step at a time, every state but the last has a command for its
    step, and the recorder says it missed none;
  - the bag replays whole: closed, every message reads back, as many as its
    metadata says, and eval-bag reports the run's steps.
Run from the repository root inside Bob's environment (`source tools/env.sh`, a ROS
domain of its own: ROS_DOMAIN_ID).

The recorder is in the lock-step loop (it answers each state with a StepDone, as the
script node does). Before it was, it fell behind where it was slower than the
simulator, and past its queues' depth (1000 messages a topic) the bag lost messages
while the run lost none: the 10-minute soak on a 2-core machine beside two trainings
(load 8) took all 18,000 steps and kept 12,020 of its states. `--record-queue`
makes the queues shorter, so a short run shows such a loss (tests/test_soak.py).
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import threading
import time
from pathlib import Path

import yaml

SELECTIONS = ({"name": "walk"}, {"name": "spinkick"}, {"index": 2}, {"one_hot": [0, 1, 0]}, {"name": "walk"},
              {"name": "fly"}, {"index": 9}, {"one_hot": [1, 1, 0]})      # the last three are refused
GOALS = ({"limb": "right_foot", "frame": "bob", "position": [0.6, 0.0, 1.35], "timeout": 2.0},
         {"limb": "right_hand", "frame": "bob", "position": [0.5, -0.2, 1.3], "timeout": 2.0},
         {"limb": "left_hand", "frame": "bob", "position": [0.5, 0.2, 1.3], "timeout": 2.0},     # no skill: refused
         {"limb": "right_foot", "frame": "world", "position": [500.0, 0.0, 1.3]})              # unreachable: refused


def flood_script(seconds: float, selections_per_s: float = 60.0, goals_per_s: float = 10.0,
                 start: float = 1.0) -> dict:
    """A script with `selections_per_s` selections and `goals_per_s` goals every simulated second."""
    actions = []
    for i in range(int((seconds - start) * selections_per_s)):
        actions.append({"at": round(start + i / selections_per_s, 4), "select": SELECTIONS[i % len(SELECTIONS)]})
    for i in range(int((seconds - start) * goals_per_s)):
        actions.append({"at": round(start + i / goals_per_s, 4),
                        "strike": {"id": f"g{i}", **GOALS[i % len(GOALS)]}})
    return {"actions": actions}


def _rss_mib(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except FileNotFoundError:
        return None
    return None


def run_soak(seconds: float, out: Path, rss_bound_mib: float = 30.0, selections_per_s: float = 60.0,
             goals_per_s: float = 10.0, record_queue: int = 1000) -> dict:
    from bob_sim.bags.bag import bag_summary, read_bag
    from bob_sim.evaluation.evaluate import evaluate_bag
    from bob_sim.apps.runner import run_app

    out.mkdir(parents=True, exist_ok=True)
    script = out / "flood.yaml"
    script.write_text(yaml.safe_dump(flood_script(seconds, selections_per_s, goals_per_s)))
    bag, log_path = out / "bag", out / "app.log"
    log = open(log_path, "w")
    status: dict = {}
    started = time.monotonic()
    app = threading.Thread(target=lambda: status.update(code=run_app(
        "strike", {"duration": str(seconds), "record": str(bag), "script": str(script),
                   "record_queue": str(record_queue)}, log=log)))
    app.start()
    samples: dict[str, list[tuple[float, float]]] = {}
    pids: dict[str, int] = {}
    exited: dict[str, float] = {}             # wall s from the start at which each node was gone
    ready = None                              # ... at which the policy node was up (the run starts)
    done = None                               # ... at which the simulator said the run was over
    while app.is_alive():
        log.flush()
        text = log_path.read_text()
        if len(pids) < 4:
            pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\S+) \(pid (\d+)\)", text)}
        now = time.monotonic() - started
        if ready is None and "[bob_policy]: controller " in text:
            ready = now
        if done is None and "[bob_sim]: reached duration" in text:
            done = now
        for name, pid in pids.items():
            rss = _rss_mib(pid)
            if rss is not None:
                samples.setdefault(name, []).append((now, rss))
            elif name in samples:
                exited.setdefault(name, now)
        app.join(0.5 if exited else 1.0)
    wall = time.monotonic() - started
    for name in samples:
        exited.setdefault(name, wall)
    log.close()
    problems = []
    if status.get("code") != 0:
        problems.append(f"the app exited with {status.get('code')}")

    # Memory: from the end of the warm-up (the first quarter of the run, from the policy node
    # being up to the simulator's end: torch allocates as each policy first acts) to that end.
    # The end is when the simulator said the run was over: the nodes' shutdown after it
    # (the policy node's last report, rclpy's teardown) is not the run's growth, and a
    # sample taken then had once read as 63 MiB of it.
    ready = ready or 0.0
    run_end = min(done, exited.get("bob_sim", wall)) if done is not None else exited.get("bob_sim", wall)
    warm_end = ready + 0.25 * (run_end - ready)
    memory = {}
    for name, series in samples.items():
        warm = [r for t, r in series if warm_end <= t < run_end]        # (a sample at the end is after it)
        if len(warm) < 2:
            problems.append(f"{name}: too few memory samples after the warm-up")
            continue
        growth = warm[-1] - warm[0]
        peak_at, peak = max(series, key=lambda tr: tr[1])
        memory[name] = {"start_mib": round(series[0][1], 1), "after_warmup_mib": round(warm[0], 1),
                        "end_mib": round(warm[-1], 1), "max_mib": round(peak, 1), "max_at_s": round(peak_at, 1),
                        "growth_mib": round(growth, 1), "samples": len(warm),
                        # (wall s from the start, MiB), 40 points at most: where a growth came from
                        "series": [(round(t, 1), round(r, 1)) for t, r in series[::max(1, len(series) // 40)]]}
        if growth > rss_bound_mib:
            problems.append(f"{name} grew {growth:.1f} MiB after the warm-up (bound {rss_bound_mib:g})")

    summary = bag_summary(bag)
    if not summary.closed:
        problems.append("the bag was not closed")
    read, states, commanded = 0, [], set()
    for topic, _type, _t, msg in read_bag(bag):
        read += 1
        if topic == "/bob/state":
            states.append((msg.episode, msg.step))
        elif topic == "/bob/command":
            commanded.add(msg.step)
    if read != summary.message_count:
        problems.append(f"read back {read} messages; the bag says {summary.message_count}")
    episodes: list[list[int]] = []
    for i, (episode, step) in enumerate(states):
        if i == 0 or episode != states[i - 1][0]:
            episodes.append([])
        if not episodes[-1] or episodes[-1][-1] != step:
            episodes[-1].append(step)
    lost = [(i, e) for i, e in enumerate(episodes) if e != list(range(e[0], e[0] + len(e)))]
    if lost:
        problems.append(f"steps missing in episode(s) {[i for i, _ in lost]}")
    steps = sum(e[-1] - e[0] for e in episodes)
    if steps != round(seconds * 30):
        problems.append(f"{steps} steps over the run, not {round(seconds * 30)}")
    unanswered = sorted({s for _, s in states[:-1]} - commanded) if len(episodes) == 1 else []
    if unanswered:
        problems.append(f"states without a command: steps {unanswered[:10]}")
    # The run itself, from the nodes' own words: every step taken and answered, and the
    # recorder's count of the states that never reached it.
    text = log_path.read_text()
    taken = re.search(r"reached duration \S+ s after (\d+) steps", text)
    answered = re.search(r"\[bob_policy\] (\d+) commands", text)
    run_steps = int(taken.group(1)) if taken else None
    if run_steps != round(seconds * 30):
        problems.append(f"the simulator took {run_steps} steps, not {round(seconds * 30)}")
    # Every step the simulator took has its state in the bag: steps 0..n of each episode.
    distinct = sum(len(e) for e in episodes)
    if run_steps is not None and distinct != run_steps + len(episodes):
        problems.append(f"the bag holds {distinct} distinct states for {run_steps} steps in {len(episodes)} "
                        f"episode(s) ({run_steps + len(episodes) - distinct} missing)")
    said = re.search(r"bag closed: \d+ messages on \d+ topics; (\d+) states missed", text)
    recorder_missed = int(said.group(1)) if said else None
    if recorder_missed != 0:
        problems.append(f"the recorder says it missed {recorder_missed} states")
    if answered is None or int(answered.group(1)) < round(seconds * 30):
        problems.append(f"the policy node answered {answered and answered.group(1)} states")
    # The policy node's view: no episode restarted mid-run (a state answered twice looked
    # like a step back), and few states answered without the task they name (TaskSync).
    # Every node of the app in the loop from the first step (a script node still starting when
    # the simulator's wait ran out, under load 15, sent its first 20 s of the flood at once).
    partial = re.search(r"starting with \d+ of \d+ /bob/state subscribers \(missing: [^)]*\)", text)
    if partial:
        problems.append(f"the simulator started without all its nodes: {partial.group(0)}")
    restarts = re.findall(r"episode \d+ from step [1-9]\d*", text)
    if restarts:
        problems.append(f"the policy node restarted an episode mid-run: {restarts[:3]}")
    late = text.count("did not reach this node in time")
    report = evaluate_bag(bag)
    if report.steps != round(seconds * 30):
        problems.append(f"eval-bag reports {report.steps} steps")
    counts = {t: n for t, (_type, n) in summary.topics.items()}
    result = {
        "simulated_s": seconds, "wall_s": round(wall, 1), "run_wall_s": round(run_end - ready, 1),
        "run_from_to_s": [round(ready, 1), round(run_end, 1)],          # wall s from the start (memory's times)
        "lockstep_x_realtime": round(seconds / max(run_end - ready, 1e-9), 2),
        "flood": {"selections_per_s": selections_per_s, "goals_per_s": goals_per_s,
                  "selections_recorded": counts.get("/skill_select", 0), "goals_recorded": counts.get("/task_goal", 0)},
        "memory": memory, "bag": {"messages": summary.message_count, "read_back": read, "closed": summary.closed,
                                  "states": counts.get("/bob/state", 0), "distinct_states": distinct,
                                  "commands": counts.get("/bob/command", 0), "recorder_missed": recorder_missed,
                                  "record_queue": record_queue},
        "run": {"steps_taken": run_steps, "commands_sent": int(answered.group(1)) if answered else None},
        "steps": steps, "episodes": len(episodes), "policy_late_answers": late,
        # How far the recorder ran behind: from the simulator's end to the recorder's.
        "recorder_drain_s": round(exited.get("bob_recorder", wall) - run_end, 1),
        "events": report.events, "falls": report.falls, "respawns": len(report.respawns_at),
        "strike": {k: report.strike.get(k) for k in ("attempts", "hits")} if report.strike else {},
        "problems": problems}
    (out / "soak.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=600.0, help="simulated seconds (default: 10 minutes)")
    parser.add_argument("--out", type=Path, default=Path("runs/soak"))
    parser.add_argument("--rss-bound", type=float, default=30.0, help="MiB a node may grow after the warm-up")
    parser.add_argument("--selections-per-s", type=float, default=60.0)
    parser.add_argument("--goals-per-s", type=float, default=10.0)
    parser.add_argument("--record-queue", type=int, default=1000, help="the recorder's queue per topic (messages)")
    args = parser.parse_args(argv)
    result = run_soak(args.seconds, args.out, args.rss_bound, args.selections_per_s, args.goals_per_s,
                      args.record_queue)
    print(json.dumps(result, indent=2))
    return 1 if result["problems"] else 0


if __name__ == "__main__":
    sys.exit(main())
