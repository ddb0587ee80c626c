"""`./bob bench app`: the strike app's closed loop on this machine.

Runs the strike app twice, headless, with the scripted demo (skill switches and
strike goals, so the policy node does all its work) and without recording:
- real time (`mode:=realtime`): does the loop hold 30 Hz? The period between
  consecutive /bob/state messages as a subscriber in this process sees them
  (mean, p50, p99, max), the share of periods more than 50 % late, and the loop
  latency from a state to the command answering it;
- lock-step: steps per wall second and simulated seconds per wall second
  (`x real time`), after a one-second warm-up.
Both runs have the policy node write its own latency statistics (`stats_file`):
the time from a state's arrival to its command's publication (message to
observation, skill manager, policy inference, PD targets), p50 and p99.
Targets: p99 <= 5 ms, lock-step >= 5 x real time. Prints the figures, the load
average (other work on the machine competes for the cores: say so beside the
numbers) and writes JSON (default results/bench_app.json).

`--viewer` runs both with `viewer:=true` and a page connected to it first (a
websocket client that takes the viewer's stream as a browser would, drawing
nothing: a browser's rendering is not the viewer's cost), then as above, and
prints what the viewer costs the loop: lock-step steps/s and the real-time
state -> command time, with it against without it (target: no more than 10 %).
Both are measured from a second after the page connected (the viewer's start-up
is not the loop's cost), the runs without it from the same simulated time: give
runs long enough (`--realtime-seconds 30 --lockstep-seconds 90`).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import socket
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bob_description.results import write_results

from ..apps.runner import run_app
from .sim import StateWatcher
from .timing import summary

TARGET_P99_MS = 5.0
TARGET_LOCKSTEP_FACTOR = 5.0


def _run(mode: str, seconds: float, policy_set: str, script: str, stats: Path, commands: bool,
         viewer_port: int = 0) -> StateWatcher:
    args = {"mode": mode, "duration": str(seconds), "policy_set": policy_set, "script": script, "stats": str(stats)}
    page = contextlib.nullcontext()
    if viewer_port:
        from bob_viewer.browser import PageReader
        args.update(viewer="true", viewer_port=str(viewer_port))
        page = PageReader(f"http://127.0.0.1:{viewer_port}/")
    # Real time needs each state's arrival (the loop latency); lock-step only the steps.
    with StateWatcher(states=commands, commands=commands) as watch, open(os.devnull, "w") as quiet, page:
        status = run_app("strike", args, log=quiet)
    if status != 0:
        raise RuntimeError(f"the strike app failed in {mode} mode (exit {status})")
    if viewer_port and not page.messages:
        raise RuntimeError(f"the viewer's page got nothing in {mode} mode")
    watch.page_messages = page.messages if viewer_port else 0
    # The simulated time a second after the page connected: measured from there on.
    connected = page.connected_at + 1.0 if viewer_port else None
    watch.page_from_sim_s = next((sim for wall, sim in watch.clock if wall >= connected), None) if connected else 0.0
    if watch.page_from_sim_s is None:
        raise RuntimeError(f"the page connected too late in {mode} mode: run longer")
    if not stats.exists():
        raise RuntimeError(f"the policy node wrote no statistics ({stats})")
    return watch


def realtime(seconds: float, policy_set: str, script: str, tmp: Path, viewer_port: int = 0,
             from_sim_s: float = 0.0) -> dict:
    stats = tmp / f"realtime{viewer_port}.json"
    watch = _run("realtime", seconds, policy_set, script, stats, commands=True, viewer_port=viewer_port)
    first = min((step for step, _ in watch.commands), default=0)
    from_sim_s = max(from_sim_s, watch.page_from_sim_s)
    # A second after the controller's first answer; each step once (a handover sends a state again).
    states, seen = [], set()
    for state in watch.states:
        if state[0] >= first + 30 and state[2] >= from_sim_s and state[0] not in seen:
            seen.add(state[0])
            states.append(state)
    if len(states) < 30:
        raise RuntimeError(f"too few states in real time ({len(watch.states)})")
    periods = np.diff([s[1] for s in states]) * 1e3
    answered = {step: t for step, t in watch.commands}
    loop = [(answered[step] - t) * 1e3 for step, t, _ in states if step in answered]
    nominal = 1e3 / 30.0
    return {"step_period_ms": summary(periods), "rate_hz": 1e3 / float(np.mean(periods)),
            "late_periods_share": float(np.mean(periods > 1.5 * nominal)),
            "state_to_command_ms": summary(loop), "commands_seen_share": len(loop) / len(states),
            "policy_node": json.loads(stats.read_text()), "page_messages": watch.page_messages,
            "from_sim_s": from_sim_s}


def lockstep(seconds: float, policy_set: str, script: str, tmp: Path, viewer_port: int = 0,
             from_sim_s: float = 0.0) -> dict:
    stats = tmp / f"lockstep{viewer_port}.json"
    watch = _run("lockstep", seconds, policy_set, script, stats, commands=False, viewer_port=viewer_port)
    from_sim_s = max(from_sim_s, watch.page_from_sim_s, 1.0)
    return {**watch.lockstep_rate(warmup_s=from_sim_s), "policy_node": json.loads(stats.read_text()),
            "page_messages": watch.page_messages, "from_sim_s": from_sim_s}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def viewer_cost(without: dict, with_viewer: dict) -> list[str]:
    """What the viewer costs the loop, in words: each figure with it against without it."""
    ls0, ls1 = without["lockstep"]["node_lockstep_steps_per_s"], with_viewer["lockstep"]["node_lockstep_steps_per_s"]
    rt0, rt1 = without["realtime"], with_viewer["realtime"]
    lines = [f"viewer: lock-step {ls1:.0f} against {ls0:.0f} steps/s without it ({(1 - ls1 / ls0) * 100:+.1f} % slower)"]
    for q in ("p50", "p99"):
        a, b = rt0["state_to_command_ms"][q], rt1["state_to_command_ms"][q]
        lines.append(f"viewer: real time state -> command {q} {b:.2f} against {a:.2f} ms ({(b / a - 1) * 100:+.1f} %)")
    a, b = rt0["step_period_ms"]["p99"], rt1["step_period_ms"]["p99"]
    lines.append(f"viewer: real time step period p99 {b:.2f} against {a:.2f} ms; page took "
                 f"{rt1['page_messages']} messages in real time, {with_viewer['lockstep']['page_messages']} in lock-step")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench app", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--realtime-seconds", type=float, default=10.0, help="simulated (= wall) seconds in real time")
    parser.add_argument("--lockstep-seconds", type=float, default=20.0, help="simulated seconds in lock-step")
    parser.add_argument("--policy-set", default="strike")
    parser.add_argument("--script", default="strike_demo")
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_app.json")
    parser.add_argument("--viewer", action="store_true", help="also with viewer:=true and a page on it: its cost")
    args = parser.parse_args(argv)
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "python": platform.python_version()},
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "load_average_1min_before": os.getloadavg()[0],
               "policy_set": args.policy_set, "script": args.script}
    with tempfile.TemporaryDirectory(prefix="bob-bench-app-") as tmp:
        skip = {"realtime": 0.0, "lockstep": 0.0}
        if args.viewer:
            port = _free_port()
            print(f"[bench] strike app with viewer:=true and a page on it (port {port}) ...", flush=True)
            results["with_viewer"] = {
                "realtime": realtime(args.realtime_seconds, args.policy_set, args.script, Path(tmp), port),
                "lockstep": lockstep(args.lockstep_seconds, args.policy_set, args.script, Path(tmp), port)}
            skip = {mode: r["from_sim_s"] for mode, r in results["with_viewer"].items()}
        print(f"[bench] strike app in real time for {args.realtime_seconds:g} s ...", flush=True)
        results["realtime"] = realtime(args.realtime_seconds, args.policy_set, args.script, Path(tmp),
                                       from_sim_s=skip["realtime"])
        print(f"[bench] strike app in lock-step for {args.lockstep_seconds:g} simulated s ...", flush=True)
        results["lockstep"] = lockstep(args.lockstep_seconds, args.policy_set, args.script, Path(tmp),
                                       from_sim_s=skip["lockstep"])
    results["load_average_1min_after"] = os.getloadavg()[0]
    rt, ls = results["realtime"], results["lockstep"]
    lat_rt, lat_ls = rt["policy_node"]["latency_ms"], ls["policy_node"]["latency_ms"]
    p = rt["step_period_ms"]
    lines = [
        f"real time: step period mean {p['mean']:.2f} ms, p50 {p['p50']:.2f}, p99 {p['p99']:.2f}, "
        f"max {p['max']:.2f} ({rt['rate_hz']:.2f} Hz; {rt['late_periods_share'] * 100:.1f} % of periods > 50 ms)",
        f"real time: state -> command p50 {rt['state_to_command_ms']['p50']:.2f} ms, "
        f"p99 {rt['state_to_command_ms']['p99']:.2f} ms",
        f"policy node per step (real time): p50 {lat_rt['p50']:.2f} ms, p99 {lat_rt['p99']:.2f} ms "
        f"(target p99 <= {TARGET_P99_MS:g}: {'met' if lat_rt['p99'] <= TARGET_P99_MS else 'NOT met'})",
        f"policy node per step (lock-step): p50 {lat_ls['p50']:.2f} ms, p99 {lat_ls['p99']:.2f} ms",
        f"policy node CPU time per step (its own work, no waiting for a core): p50 "
        f"{rt['policy_node']['cpu_ms']['p50']:.2f} ms, p99 {rt['policy_node']['cpu_ms']['p99']:.2f} ms (real time)",
        f"lock-step: {ls['node_lockstep_steps_per_s']:.0f} steps/s = {ls['node_lockstep_realtime_factor']:.2f} x "
        f"real time (target >= {TARGET_LOCKSTEP_FACTOR:g}: "
        f"{'met' if ls['node_lockstep_realtime_factor'] >= TARGET_LOCKSTEP_FACTOR else 'NOT met'})",
        f"load average (1 min) before/after: {results['load_average_1min_before']:.2f} / "
        f"{results['load_average_1min_after']:.2f} on {os.cpu_count()} cores",
    ]
    if args.viewer:
        lines += viewer_cost(results, results["with_viewer"])
    results["summary"] = lines
    for line in lines:
        print(f"  {line}")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
