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
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bob_description.results import write_results

from .bench import StateWatcher
from .runner import run_app
from .timing import summary

TARGET_P99_MS = 5.0
TARGET_LOCKSTEP_FACTOR = 5.0


def _run(mode: str, seconds: float, policy_set: str, script: str, stats: Path, commands: bool) -> StateWatcher:
    # Real time needs each state's arrival (the loop latency); lock-step only the steps.
    with StateWatcher(states=commands, commands=commands) as watch, open(os.devnull, "w") as quiet:
        status = run_app("strike", {"mode": mode, "duration": str(seconds), "policy_set": policy_set,
                                    "script": script, "stats": str(stats)}, log=quiet)
    if status != 0:
        raise RuntimeError(f"the strike app failed in {mode} mode (exit {status})")
    if not stats.exists():
        raise RuntimeError(f"the policy node wrote no statistics ({stats})")
    return watch


def realtime(seconds: float, policy_set: str, script: str, tmp: Path) -> dict:
    stats = tmp / "realtime.json"
    watch = _run("realtime", seconds, policy_set, script, stats, commands=True)
    first = min((step for step, _ in watch.commands), default=0)
    # A second after the controller's first answer; each step once (a handover sends a state again).
    states, seen = [], set()
    for state in watch.states:
        if state[0] >= first + 30 and state[0] not in seen:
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
            "policy_node": json.loads(stats.read_text())}


def lockstep(seconds: float, policy_set: str, script: str, tmp: Path) -> dict:
    stats = tmp / "lockstep.json"
    watch = _run("lockstep", seconds, policy_set, script, stats, commands=False)
    return {**watch.lockstep_rate(), "policy_node": json.loads(stats.read_text())}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench app", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--realtime-seconds", type=float, default=10.0, help="simulated (= wall) seconds in real time")
    parser.add_argument("--lockstep-seconds", type=float, default=20.0, help="simulated seconds in lock-step")
    parser.add_argument("--policy-set", default="strike")
    parser.add_argument("--script", default="strike_demo")
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_app.json")
    args = parser.parse_args(argv)
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "python": platform.python_version()},
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "load_average_1min_before": os.getloadavg()[0],
               "policy_set": args.policy_set, "script": args.script}
    with tempfile.TemporaryDirectory(prefix="bob-bench-app-") as tmp:
        print(f"[bench] strike app in real time for {args.realtime_seconds:g} s ...", flush=True)
        results["realtime"] = realtime(args.realtime_seconds, args.policy_set, args.script, Path(tmp))
        print(f"[bench] strike app in lock-step for {args.lockstep_seconds:g} simulated s ...", flush=True)
        results["lockstep"] = lockstep(args.lockstep_seconds, args.policy_set, args.script, Path(tmp))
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
    results["summary"] = lines
    for line in lines:
        print(f"  {line}")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
