"""`./bob bench sim`: how fast Bob simulates on this machine.

Prints, and writes as JSON (default results/bench_sim.json):
- physics: control steps/s of one Bob world with a plain mj_step loop (1 thread),
  and the batched bound with mujoco.rollout over many worlds (all cores);
- core: BobSimulator.step + state() per second (what the sim node does per step
  before ROS);
- node: the simulation node's lock-step rate with a controller answering every
  state (the playback app without recording), as a multiple of real time,
  measured from the states a subscriber receives after a warm-up.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import threading
import time
from pathlib import Path

import mujoco
import numpy as np

from bob_description.results import write_results
from bob_description.ros.node import make_executor

from ..core.simulator import BobSimulator


def bench_physics(seconds: float) -> dict:
    sim = BobSimulator()
    m, d = sim.model, sim.data
    n = sim.substeps
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        mujoco.mj_step(m, d, nstep=n)
        steps += 1
    loop_rate = steps / (time.perf_counter() - start)

    from mujoco import rollout
    worlds, control_steps = 64, 30
    state0 = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    initial = np.tile(state0, (worlds, 1))
    ctrl = np.zeros((worlds, control_steps * n, m.nu))
    threads = os.cpu_count() or 1
    datas = [mujoco.MjData(m) for _ in range(threads)]
    with rollout.Rollout(nthread=threads) as r:
        r.rollout(m, datas, initial, ctrl)            # warm-up
        start = time.perf_counter()
        r.rollout(m, datas, initial, ctrl)
        elapsed = time.perf_counter() - start
    return {"mj_step_loop_control_steps_per_s": loop_rate,
            "mj_step_loop_physics_steps_per_s": loop_rate * n,
            "rollout_control_steps_per_s": worlds * control_steps / elapsed,
            "rollout_worlds": worlds, "rollout_threads": threads, "substeps": n}


def bench_core(seconds: float) -> dict:
    sim = BobSimulator()
    rest = np.zeros(sim.num_joints)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        sim.step(rest)
        sim.state()
        steps += 1
        if steps % 300 == 0:
            sim.reset()
    return {"core_control_steps_per_s": steps / (time.perf_counter() - start)}


class StateWatcher:
    """An rclpy node in this process that notes when each simulated step's /clock
    arrives and, if asked, each /bob/state and /bob/command, spun on a thread while
    an app runs. Throughput comes from /clock (one small message a step): on a
    2-core machine a watcher that takes every full state adds its own cost to the
    loop it measures."""

    def __init__(self, states: bool = False, commands: bool = False):
        import rclpy
        from bob_interfaces.msg import BobState, JointCommand
        from rosgraph_msgs.msg import Clock

        from ..nodes import topics

        self.clock: list[tuple[float, float]] = []            # (wall s, simulated s)
        self.states: list[tuple[int, float, float]] = []     # (step, wall s, simulated s)
        self.commands: list[tuple[int, float]] = []           # (step, wall s)
        rclpy.init()
        self.node = rclpy.create_node("bob_bench")
        self.node.create_subscription(
            Clock, topics.CLOCK.name,
            lambda m: self.clock.append((time.perf_counter(), m.clock.sec + m.clock.nanosec * 1e-9)),
            topics.qos(topics.CLOCK))
        if states:
            self.node.create_subscription(
                BobState, topics.STATE.name,
                lambda m: self.states.append((m.step, time.perf_counter(),
                                              m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)),
                topics.qos(topics.STATE))
        if commands:
            self.node.create_subscription(JointCommand, topics.COMMAND.name,
                                          lambda m: self.commands.append((m.step, time.perf_counter())),
                                          topics.qos(topics.COMMAND))
        # The nodes' own executor (bob_description.ros.node), for the same reason.
        self.executor = make_executor()
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def __enter__(self) -> "StateWatcher":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        import rclpy
        self._stop.set()
        self._thread.join()
        self.executor.remove_node(self.node)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown()

    def lockstep_rate(self, warmup_s: float = 1.0) -> dict:
        """Steps per wall second and simulated seconds per wall second after a warm-up."""
        warm = [c for c in self.clock if c[1] >= warmup_s]
        if len(warm) < 30:
            raise RuntimeError(f"too few steps after the warm-up ({len(warm)} of {len(self.clock)})")
        wall = warm[-1][0] - warm[0][0]
        return {"node_lockstep_steps_per_s": (len(warm) - 1) / wall,
                "node_lockstep_realtime_factor": (warm[-1][1] - warm[0][1]) / wall,
                "node_steps_seen": len(self.clock)}


def bench_node(sim_seconds: float) -> dict:
    from ..apps.runner import run_app

    with StateWatcher() as watch, open(os.devnull, "w") as quiet:
        status = run_app("playback", {"duration": str(sim_seconds), "mode": "lockstep"}, log=quiet)
    if status != 0:
        raise RuntimeError(f"node benchmark failed (exit {status}, {len(watch.clock)} steps)")
    return watch.lockstep_rate()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench sim", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0, help="wall seconds per in-process measure")
    parser.add_argument("--sim-seconds", type=float, default=20.0, help="simulated seconds for the node measure")
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_sim.json")
    args = parser.parse_args(argv)
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "python": platform.python_version(), "mujoco": mujoco.__version__},
               "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    for name, fn, arg in (("physics", bench_physics, args.seconds), ("core", bench_core, args.seconds),
                          ("node", bench_node, args.sim_seconds)):
        print(f"[bench] {name} ...", flush=True)
        results[name] = fn(arg)
        for k, v in results[name].items():
            print(f"  {k:40s} {v:12.1f}" if isinstance(v, float) else f"  {k:40s} {v:12d}")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
