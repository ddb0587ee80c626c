"""How long a prior policy keeps Bob up in its own env, from dataset starts.

`python -m bob_policy.evaluation.prior_survival --prior CONFIG [--policy FOLDER]`: the prior's env
(its config's, e.g. navigate_amp.yaml: dataset starts, goals drawn as in its training),
`--episodes` worlds for `--seconds` each, no resets; per world the time of its first
fall (censored at the end). Without `--policy`, an untrained prior as its PPO run
begins (the config's network and init_std, the normaliser set on the first
observations). `--sample` acts with the policy's noise, as PPO's rollouts do; the
default is its mean. What a warm start (bob_policy.training.prior_distill) is measured by.
"""
from __future__ import annotations

import argparse
import copy
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np
import torch

from bob_sim.envs.imitation import ImitationEnv

from ..checkpoints.checkpoint import check_compatible, load_into
from ..ppo.networks import ActorCritic


def prior_model(prior, folder: Optional[Path], env: ImitationEnv) -> ActorCritic:
    """The prior's network: from a checkpoint folder, or untrained (normaliser unset)."""
    p = prior.ppo
    model = ActorCritic(env.num_obs, env.num_actions, p.actor_hidden, p.critic_hidden, p.init_std)
    if folder is not None:
        from ..checkpoints.checkpoint import read_meta
        check_compatible(read_meta(folder), env.num_obs, list(env.layout.joint_names), str(folder))
        load_into(model, folder)
    return model


def _start_skills(env: ImitationEnv) -> dict:
    """The starts (clip and frame) the env's next reset draws: its first draw, on a copy of its rng."""
    return env.reference.sample(copy.deepcopy(env.rng), env.num_envs)


@torch.no_grad()
def survival(prior, folder: Optional[Path] = None, episodes: int = 64, seconds: float = 10.0, seed: int = 0,
             sample: bool = False, nthread: Optional[int] = 1) -> dict:
    env_cfg = replace(prior.env, num_envs=episodes, seed=seed, episode_start_s=seconds, episode_end_s=seconds)
    env = ImitationEnv(env_cfg, nthread=nthread)
    torch.manual_seed(seed)
    try:
        model = prior_model(prior, folder, env)
        start_skill = _start_skills(env)
        obs = torch.as_tensor(env.reset(), dtype=torch.float32)
        if not np.allclose(env.world.qpos[:, env.layout.qpos_idx],
                           env.reference.start_state(start_skill)["joint_pos"]):
            raise RuntimeError("prior_survival: the env's starts are not the ones predicted")
        start_skill = start_skill["skill"]
        if folder is None:
            model.normalizer.update(obs)
        steps = int(round(seconds / env.world.control_dt))
        fall_step = np.full(episodes, steps)
        alive = np.ones(episodes, dtype=bool)
        reached = np.zeros(episodes, dtype=int)
        for k in range(steps):
            action = model.act(obs)[0] if sample else model.act(obs, deterministic=True)
            next_obs, _, done, info = env.step(action.numpy(), auto_reset=False)
            reached += (info.get("reached", np.zeros(episodes, dtype=bool)) & alive).astype(int)
            ended = alive & (info["fell"] | info["nan"] | info["task_failed"])
            fall_step[ended] = k + 1
            alive &= ~ended
            obs = torch.as_tensor(next_obs, dtype=torch.float32)
        dt = env.world.control_dt
        t = fall_step * dt
        skills = env.reference.skill_set.skills
        return {"policy": str(folder) if folder else "untrained", "episodes": episodes, "seconds": seconds,
                "seed": seed, "acting": "sample" if sample else "mean",
                "mean_survival_s": round(float(t.mean()), 3), "median_survival_s": round(float(np.median(t)), 3),
                "fell": int((~alive).sum()), "fall_rate": round(float((~alive).mean()), 3),
                "goals_reached": int(reached.sum()),
                "mean_survival_s_by_start": {s: round(float(t[start_skill == i].mean()), 3)
                                             for i, s in enumerate(skills) if (start_skill == i).any()}}
    finally:
        env.close()


def main(argv: Optional[list[str]] = None) -> int:
    from ..training.train import TrainConfig
    parser = argparse.ArgumentParser(prog="python -m bob_policy.evaluation.prior_survival", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--prior", type=Path, required=True, help="the prior's train config (navigate_amp.yaml)")
    parser.add_argument("--policy", type=Path, default=None, help="a checkpoint folder (default: untrained)")
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sample", action="store_true", help="act with the policy's noise (PPO's rollouts)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    try:
        prior = TrainConfig.load(args.prior)
        report = survival(prior, args.policy, args.episodes, args.seconds, args.seed, args.sample)
    except (OSError, ValueError) as exc:
        print(f"prior_survival: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
