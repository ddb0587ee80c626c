"""`./bob bench train [CONFIG]`: the training loop's throughput beside its bound.

In one run, on the same model and world count:
- bound: physics only, `mujoco.rollout` of all worlds for a whole rollout in one
  call (no Python between steps), in control steps (samples) per second;
- env: the environment alone (physics per control step, observations, rewards,
  resets) with zero actions;
- loop: full PPO iterations (acting, environment, GAE, updates).
Prints the figures and the loop as a fraction of the bound; writes JSON
(default results/bench_train.json).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from bob_description.results import write_results

from .training import TrainConfig, Trainer

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config" / "train" / "walk.yaml"


def physics_bound(world, control_steps: int) -> float:
    m, n = world.model, world.num_worlds
    ctrl = np.zeros((n, control_steps * world.substeps, m.nu))
    datas = [mujoco.MjData(m) for _ in range(world.nthread)]
    with rollout.Rollout(nthread=world.nthread) as r:
        r.rollout([m] * n, datas, world.state.copy(), ctrl)
        start = time.perf_counter()
        r.rollout([m] * n, datas, world.state.copy(), ctrl)
        return n * control_steps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", type=Path, nargs="?", default=DEFAULT_CONFIG)
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_train.json")
    args = parser.parse_args(argv)
    cfg = TrainConfig.load(args.config)
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp))
        env = trainer.env
        steps = cfg.ppo.steps_per_env
        print(f"[bench] {env.num_envs} worlds, {steps} steps per iteration, {env.world.nthread} threads", flush=True)
        bound = physics_bound(env.world, steps)
        env.reset()
        zeros = np.zeros((env.num_envs, env.num_actions))
        start = time.perf_counter()
        for _ in range(steps * 2):
            env.step(zeros)
        env_rate = env.num_envs * steps * 2 / (time.perf_counter() - start)
        cfg.run.max_samples = args.iterations * steps * env.num_envs
        cfg.run.checkpoint_every = 10 ** 9
        start = time.perf_counter()
        trainer.train("bench")
        loop_rate = cfg.run.max_samples / (time.perf_counter() - start)
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine()},
               "date": time.strftime("%Y-%m-%d %H:%M:%S"), "config": str(args.config),
               "worlds": cfg.env.num_envs, "physics_bound_samples_per_s": bound,
               "env_samples_per_s": env_rate, "loop_samples_per_s": loop_rate,
               "loop_fraction_of_bound": loop_rate / bound}
    for k, v in results.items():
        if isinstance(v, float):
            print(f"  {k:32s} {v:10.2f}")
    write_results(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
