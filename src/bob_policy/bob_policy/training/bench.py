"""`./bob bench train [CONFIG]`: the training loop's throughput beside its bound.

In one run, on the same model and world count:
- bound: physics only, `mujoco.rollout` of all worlds for a whole rollout in one
  call (no Python between steps), in control steps (samples) per second, the median
  of three such calls;
- env: the environment alone (physics per control step, observations, rewards,
  resets) with zero actions;
- loop: full PPO iterations (acting, environment, GAE, updates), with the split of
  its time by phase: physics, the rest of the environment step (observations,
  rewards, resets), acting (policy inference), rollout storage, GAE, the update
  (minibatch gathers, forward, backward, optimizer), the normaliser and logging.
Prints the figures and the loop as a fraction of the bound; writes JSON
(default results/bench_train.json). `--config` benches any training config (the
strike ones too); `--repeats 3` gives the median of three loops in one sitting.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from bob_description.results import write_results

from ..ppo.networks import cpu_has_bfloat16
from .train import TrainConfig, Trainer

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent.parent / "config" / "train" / "walk.yaml"


def physics_bound(world, control_steps: int, repeats: int = 3) -> float:
    """Samples per second of the physics alone: the median of `repeats` timed rollouts
    (one alone swings by 15 % between calls here, more than the loop's own changes)."""
    m, n = world.model, world.num_worlds
    ctrl = np.zeros((n, control_steps * world.substeps, m.nu))
    datas = [mujoco.MjData(m) for _ in range(world.nthread)]
    rates = []
    with rollout.Rollout(nthread=world.nthread) as r:
        r.rollout([m] * n, datas, world.state.copy(), ctrl)
        for _ in range(repeats):
            start = time.perf_counter()
            r.rollout([m] * n, datas, world.state.copy(), ctrl)
            rates.append(n * control_steps / (time.perf_counter() - start))
    return float(np.median(rates))


def bench_once(cfg: TrainConfig, iterations: int) -> dict:
    """One sitting: the bound, the env alone and the loop on the same model and worlds."""
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp))
        env = trainer.env
        steps = cfg.ppo.steps_per_env
        bound = physics_bound(env.world, steps)
        env.reset()
        zeros = np.zeros((env.num_envs, env.num_actions))
        start = time.perf_counter()
        for _ in range(steps * 2):
            env.step(zeros)
        env_rate = env.num_envs * steps * 2 / (time.perf_counter() - start)
        # One warm-up iteration (first passes through torch and the allocator), then the timed loop.
        cfg.run.checkpoint_every = 10 ** 9
        cfg.run.max_samples = steps * env.num_envs
        trainer.train("bench", close=False)
        trainer.clock.reset()
        cfg.run.max_samples = (iterations + 1) * steps * env.num_envs
        start = time.perf_counter()
        trainer.train("bench")
        wall = time.perf_counter() - start
        samples = iterations * steps * env.num_envs
    return {"physics_bound_samples_per_s": bound, "env_samples_per_s": env_rate,
            "loop_samples_per_s": samples / wall, "loop_fraction_of_bound": samples / wall / bound,
            "split": trainer.clock.split(samples, wall)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config_path", type=Path, nargs="?", default=None, metavar="CONFIG")
    parser.add_argument("--config", type=Path, default=None, help="training config (default: the walk's)")
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=1, help="loops in this sitting; the median is reported")
    parser.add_argument("--backward-precision", choices=("float32", "bfloat16", "auto"), default=None,
                        help="override the config's ppo.backward_precision")
    parser.add_argument("--threads", type=int, default=None, help="torch and physics threads (default: the config's)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override one config setting as `bob train --set` does, e.g. --set ppo.epochs=3")
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_train.json")
    args = parser.parse_args(argv)
    path = args.config or args.config_path or DEFAULT_CONFIG
    runs = []
    for i in range(args.repeats):
        try:
            cfg = TrainConfig.load(path, tuple(args.set))
        except (OSError, ValueError, TypeError) as exc:
            print(f"bob bench train: {exc}", file=sys.stderr)
            return 2
        if args.backward_precision:
            cfg.ppo.backward_precision = args.backward_precision
        if args.threads:
            cfg.run.torch_threads = cfg.run.physics_threads = args.threads
        print(f"[bench] {path}: {cfg.env.num_envs} worlds, {cfg.ppo.steps_per_env} steps per iteration, "
              f"{args.iterations} iterations, {cfg.ppo.epochs} epochs, backward {cfg.ppo.backward_precision} (run {i + 1} of {args.repeats})",
              flush=True)
        runs.append(bench_once(cfg, args.iterations))
        r = runs[-1]
        print(f"[bench] bound {r['physics_bound_samples_per_s']:.0f}, env {r['env_samples_per_s']:.0f}, "
              f"loop {r['loop_samples_per_s']:.0f} samples/s: {r['loop_fraction_of_bound']:.3f} of the bound",
              flush=True)
    fractions = [r["loop_fraction_of_bound"] for r in runs]
    median = runs[int(np.argsort(fractions)[len(runs) // 2])]
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "bfloat16_in_hardware": cpu_has_bfloat16()},
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "config": str(path),
               "overrides": list(args.set), "epochs": cfg.ppo.epochs,
               "worlds": cfg.env.num_envs, "backward_precision": cfg.ppo.backward_precision,
               "threads": {"torch": cfg.run.torch_threads, "physics": cfg.run.physics_threads or os.cpu_count()},
               "repeats": args.repeats, **{k: v for k, v in median.items() if k != "split"},
               "loop_fraction_of_bound_all": fractions, "split": median["split"]}
    for k, v in results.items():
        if isinstance(v, float):
            print(f"  {k:32s} {v:10.3f}")
    print("  where the loop's time goes (median run):")
    for phase, v in median["split"].items():
        print(f"    {phase:18s} {v['us_per_sample']:7.1f} us/sample  {100 * v['share']:5.1f} %")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
