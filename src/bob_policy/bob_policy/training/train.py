"""Train a policy: `./bob train CONFIG [--out DIR] [--resume]`.

A config (YAML) has three sections: `env` (bob_sim.envs ImitationConfig), `ppo`
(PPOConfig) and `run` (budget, seed, checkpointing). Progress goes to the
screen and to TensorBoard (`<out>/tb`); a checkpoint is written every
`checkpoint_every` iterations and at the end, and `--resume` continues from
the last one (samples, wall-clock, learning rate and the curriculum carry on).
`--resume-from FOLDER` does the same from another checkpoint folder, such as a
shipped policy (`src/bob_policy/policies/NAME`, which keeps its optimizer
state for this): run folders are scratch, shipped policies are what a fresh
checkout has.
`--init POLICY` starts a new run from another policy's weights instead of from
random ones: a strike policy from the imitation policy of its clip, whose
observations are a prefix of its own (training a strike from scratch lets the
policy trade tracking for the task early and never recover it).
A config with `run.prior_distill` is not PPO: it distils the specialists into an
adversarial prior's form, the prior's warm start (bob_policy.training.prior_distill).
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import torch
import yaml

from bob_sim.core.config import from_mapping
from bob_sim.envs.imitation import ImitationConfig, ImitationEnv

from ..checkpoints.checkpoint import (DISCRIMINATOR, OPTIMIZER, CheckpointError, check_compatible, load_into, load_module,
                         load_optimizer, read_meta, save_checkpoint, save_module, warm_start)
from ..adversarial.style import AdversarialConfig, StyleReward
from ..ppo.algorithm import PPO, PPOConfig
from ..ppo.clock import PhaseClock
from ..ppo.networks import ActorCritic
from ..ppo.storage import RolloutStorage
from .distill import DistillConfig, Distiller
from .handover import record_handover_states
from .prior_distill import KIND as PRIOR_DISTILL, PriorDistillConfig, PriorDistillRun


@dataclass
class RunConfig:
    max_samples: float = 30e6
    max_wall_s: float = 7200.0
    seed: int = 0
    checkpoint_every: int = 20       # iterations
    torch_threads: int = 2
    # Torch threads while acting (one small forward pass a step, between physics calls):
    # 1 leaves both cores to the physics; a second torch thread spinning after each pass
    # took 10 % from the physics in the loop (./bob bench train, docs/benchmarks.md).
    act_threads: int = 1
    physics_threads: int = 0         # 0: one per core; 1 each when two runs share the machine
    snapshot_every_samples: float = 0.0   # a copy of the checkpoint this often (0: never; checkpoint.keep_snapshot)

    # A multi-skill run may begin by distilling its skills' specialists (bob_policy.training.distill).
    distill: Optional[DistillConfig] = None
    # An adversarial prior (AMP or APP): a discriminator's style reward (bob_policy.adversarial).
    adversarial: Optional[AdversarialConfig] = None
    # Not PPO: the specialists distilled into a prior policy's form, its warm start (bob_policy.training.prior_distill).
    prior_distill: Optional[PriorDistillConfig] = None

    @classmethod
    def from_dict(cls, d: dict) -> "RunConfig":
        d = dict(d)
        distill = d.pop("distill", None)
        adversarial = d.pop("adversarial", None)
        prior_distill = d.pop("prior_distill", None)
        return from_mapping(cls, d, "run", distill=DistillConfig.from_dict(distill) if distill is not None else None,
                            adversarial=AdversarialConfig.from_dict(adversarial) if adversarial is not None else None,
                            prior_distill=(PriorDistillConfig.from_dict(prior_distill) if prior_distill is not None
                                           else None))


@dataclass
class TrainConfig:
    name: str
    env: ImitationConfig
    ppo: PPOConfig
    run: RunConfig
    source: str = ""
    overridden: tuple = ()      # the SECTION.KEY paths a --set gave: on a resume they win over the run's state

    @classmethod
    def load(cls, path: Path, overrides: tuple[str, ...] = ()) -> "TrainConfig":
        """A config file, with `SECTION.KEY=VALUE` overrides (values in YAML) on top."""
        data = yaml.safe_load(Path(path).read_text()) or {}
        for item in overrides:
            apply_override(data, item)
        unknown = set(data) - {"name", "env", "ppo", "run"}
        if unknown:
            raise ValueError(f"{path}: unknown sections {sorted(unknown)}")
        run = RunConfig.from_dict(data.get("run", {}))
        env = ImitationConfig.from_dict({**data.get("env", {}), "seed": run.seed})
        return cls(name=data.get("name", Path(path).stem), env=env, ppo=PPOConfig.from_dict(data.get("ppo", {})),
                   run=run, source=str(path),
                   overridden=tuple(item.partition("=")[0].strip() for item in overrides))


def apply_override(data: dict, item: str) -> None:
    """`ppo.epochs=3` or `env.transitions=null`: set one nested key of a config's data
    (the value read as YAML), refusing a key path through something that is not a section."""
    key, sep, value = item.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"--set {item!r}: expected SECTION.KEY=VALUE")
    *sections, last = key.strip().split(".")
    node = data
    for name in sections:
        node = node.setdefault(name, {})
        if not isinstance(node, dict):
            raise ValueError(f"--set {item!r}: {name!r} is not a section")
    node[last] = yaml.safe_load(value)


def policy_metadata(cfg: TrainConfig, env: ImitationEnv) -> dict:
    return {
        "kind": "ppo_imitation",
        "name": cfg.name,
        "observation": {"size": env.num_obs, "builder": "bob_sim.envs.observations.ObservationBuilder"},
        "action": {"joint_names": list(env.layout.joint_names), "mode": cfg.env.action_mode,
                   "action_scale": cfg.env.action_scale},
        "clip": {"name": env.clip.name, "sha256": env.clip.provenance.get("sha256", ""),
                 "source": env.clip.provenance.get("source", ""), "fps": env.clip.fps, "loop": env.clip.loop},
        # The env's tasks by kind ("+"-joined if several), or "imitation" where there is none.
        "task": "+".join(kind for kind, _ in cfg.env.task_entries()) or "imitation",
        "target": asdict(cfg.env.strike) if cfg.env.strike else None,
        "skill_set": ({"name": env.reference.skill_set.name, "skills": list(env.reference.skill_set.skills),
                       "clips": list(env.reference.skill_set.clips), "one_hot_offset": env.obs_builder.size}
                      if cfg.env.selector is not None else None),
        "network": {"actor_hidden": list(cfg.ppo.actor_hidden), "critic_hidden": list(cfg.ppo.critic_hidden)},
        "config": {"env": asdict(cfg.env), "ppo": asdict(cfg.ppo), "run": asdict(cfg.run)},
    }


class Trainer:
    def __init__(self, cfg: TrainConfig, out: Path, resume: bool | Path = False, init: Optional[Path] = None):
        """resume: True continues from <out>/latest, a path from that checkpoint folder."""
        self.cfg, self.out = cfg, Path(out)
        torch.manual_seed(cfg.run.seed)
        np.random.seed(cfg.run.seed)
        torch.set_num_threads(cfg.run.torch_threads)
        nthread = cfg.run.physics_threads or None
        self.env = ImitationEnv(cfg.env, nthread=nthread, record_policy=lambda source: self._record(source, nthread))
        p = cfg.ppo
        self.model = ActorCritic(self.env.num_obs, self.env.num_actions, p.actor_hidden, p.critic_hidden, p.init_std)
        self.ppo = PPO(self.model, p)
        self.storage = RolloutStorage(p.steps_per_env, self.env.num_envs, self.env.num_obs, self.env.num_actions)
        self.samples, self.iterations, self.wall = 0, 0, 0.0
        self.history: list[dict] = []
        self.clock = PhaseClock()       # where the time goes (./bob bench train prints it)
        self.distiller = (Distiller(cfg.run.distill, self.env, np.random.default_rng(cfg.run.seed + 1))
                          if cfg.run.distill is not None else None)
        self.style = (StyleReward(cfg.run.adversarial, self.env, cfg.run.seed, nthread)
                      if cfg.run.adversarial is not None else None)
        self.init = str(init) if init else None
        if resume:
            self._resume(self.out / "latest" if resume is True else Path(resume))
        elif init is not None:
            n = warm_start(self.model, init, self.env.num_obs, list(self.env.layout.joint_names),
                           {"mode": cfg.env.action_mode, "action_scale": cfg.env.action_scale})
            print(f"[train] warm start from {init} ({n} of {self.env.num_obs} observations)", flush=True)
        from torch.utils.tensorboard import SummaryWriter
        self.tb = SummaryWriter(str(self.out / "tb"))

    def _record(self, source, nthread):
        states = record_handover_states(source, seed=self.cfg.run.seed, nthread=nthread)
        print(f"[train] handover states from policy {source.policy} on frames {source.frames}: {len(states)}",
              flush=True)
        return states

    def _resume(self, folder: Path) -> None:
        meta = read_meta(folder)
        if meta.get("kind") == PRIOR_DISTILL:
            raise CheckpointError(f"{folder}: a prior distillation's student, a warm start: pass it as --init")
        trained_on = meta.get("config", {}).get("env", {}).get("clip")
        if trained_on != self.cfg.env.clip:
            raise CheckpointError(f"{folder}: trained on clip {trained_on!r}, this config is for {self.cfg.env.clip!r}")
        if not (folder / OPTIMIZER).exists():
            raise CheckpointError(f"{folder}: no {OPTIMIZER}, so training cannot go on from it "
                                  "(use --init to start a new run from its weights)")
        check_compatible(meta, self.env.num_obs, list(self.env.layout.joint_names), str(folder))
        load_into(self.model, folder)
        load_optimizer(self.ppo.optimizer, folder)
        t = meta["training"]
        self.samples, self.iterations, self.wall = int(t["samples"]), int(t["iterations"]), float(t["wall_s"])
        self.init = t.get("init")
        # A resumed run goes on at the rate the KL schedule had adapted to, unless told
        # otherwise: `--set ppo.learning_rate=...` restarts the schedule from that rate.
        if "ppo.learning_rate" in self.cfg.overridden:
            print(f"[train] learning rate {self.ppo.learning_rate:.1e} (--set), not the run's adapted "
                  f"{float(t.get('learning_rate', self.ppo.learning_rate)):.1e}", flush=True)
        else:
            self.ppo.learning_rate = float(t.get("learning_rate", self.ppo.learning_rate))
        self.ppo.apply_learning_rates()
        self.env.samples = self.samples
        if self.env.strike is not None and self.cfg.env.strike.curriculum is not None:
            # A run that had no curriculum (e.g. a shipped policy) starts the curriculum at 0.
            level = t.get("curriculum_level")
            self.env.strike.level = 0.0 if level is None else float(level)
        from ..checkpoints.checkpoint import read_history       # history.json beside policy.json (older: inside it)
        self.history = read_history(folder)
        if self.style is not None:
            load_module(self.style.disc, folder, DISCRIMINATOR)
        print(f"[train] resumed {folder}: {self.samples / 1e6:.2f} M samples, {self.wall / 60:.1f} min", flush=True)

    def save(self, command: str) -> Path:
        meta = policy_metadata(self.cfg, self.env)
        meta["training"] = {"samples": self.samples, "iterations": self.iterations, "wall_s": round(self.wall, 1),
                            "seed": self.cfg.run.seed, "command": command, "learning_rate": self.ppo.learning_rate,
                            "init": self.init, "curriculum_level": self._level(),
                            "machine": f"{torch.get_num_threads()} torch threads, {self.env.world.nthread} physics threads",
                            "history": self.history[-200:]}
        meta["metrics"] = {"training": self.history[-1] if self.history else {}}
        if self.style is not None:
            meta["adversarial"] = {"kind": self.cfg.run.adversarial.kind, "dataset": self.cfg.run.adversarial.dataset,
                                   "discriminator": DISCRIMINATOR}
            (self.out / "latest").mkdir(parents=True, exist_ok=True)
            save_module(self.out / "latest", DISCRIMINATOR, self.style.disc)
        path = save_checkpoint(self.out / "latest", self.model, meta, self.ppo.optimizer)
        from ..checkpoints.checkpoint import keep_snapshot     # OUT/snapshots/samples_N: learning curves (bench priors)
        keep_snapshot(self.out, self.samples, self.cfg.run.snapshot_every_samples)
        return path

    def _level(self) -> Optional[float]:
        """The strike curriculum's level (None: no curriculum)."""
        strike = self.env.strike
        return strike.level if strike is not None and strike.cfg.curriculum is not None else None

    def train(self, command: str, close: bool = True) -> Path:
        cfg, env, model = self.cfg, self.env, self.model
        obs = torch.as_tensor(env.reset(), dtype=torch.float32)
        if self.style is not None:
            self.style.start()
        if self.samples == 0 and self.init is None:
            model.normalizer.update(obs)
        ep_len = np.zeros(env.num_envs)
        start = time.monotonic() - self.wall
        last_print = 0.0
        while self.samples < cfg.run.max_samples and self.wall < cfg.run.max_wall_s:
            t0 = time.monotonic()
            rewards, track, falls, ended_len, terms = [], [], 0, [], {}
            hits = misses = 0
            clock = self.clock
            distilling = self.distiller is not None and self.distiller.active(self.samples)
            torch.set_num_threads(max(1, min(cfg.run.act_threads, cfg.run.torch_threads)))
            with torch.no_grad():
                for _ in range(cfg.ppo.steps_per_env):
                    with clock("act"):
                        action, log_prob, _ = model.act(obs, value=False)
                        if distilling:
                            action = self.distiller.act(obs, action, self.samples)
                    physics = env.world.physics_seconds
                    with clock("env"):
                        next_obs, reward, done, info = env.step(action.numpy())
                    if self.style is not None:
                        with clock("style"):
                            info["terms"]["style"] = style = self.style.step(info)
                            info["terms"]["task"] = reward
                            reward = self.style.blend(reward, style)
                    clock.add("physics", env.world.physics_seconds - physics)
                    clock.add("env", physics - env.world.physics_seconds)   # "env": all of the step but physics
                    with clock("storage"):
                        self.storage.add(obs, action, log_prob, None, torch.as_tensor(reward, dtype=torch.float32),
                                         torch.as_tensor(done, dtype=torch.float32),
                                         torch.as_tensor(info["time_up"], dtype=torch.float32))
                        obs = torch.as_tensor(next_obs, dtype=torch.float32)
                    with clock("logging"):
                        rewards.append(reward.mean())
                        track.append(info["tracking_error"]["root_relative"].mean())
                        falls += int(info["fell"].sum())
                        hits += int(info["hit"].sum())
                        misses += int(info["missed"].sum() + info["target_open"].sum())
                        ep_len += 1
                        ended_len += ep_len[done].tolist()
                        ep_len[done] = 0
                        for k, v in info["terms"].items():
                            terms[k] = terms.get(k, 0.0) + float(v.mean()) / cfg.ppo.steps_per_env
                # The critic values the whole rollout in one pass, on every torch thread while
                # the physics rests: about half of what 32 small passes beside it cost (benchmarks.md).
                with clock("values"):
                    torch.set_num_threads(cfg.run.torch_threads)
                    values = model.value(torch.cat([self.storage.obs.reshape(-1, env.num_obs), obs]))
                    self.storage.set_values(values[:-env.num_envs])
                    last_values = values[-env.num_envs:]
            with clock("gae"):
                self.storage.compute_returns(last_values, cfg.ppo.gamma, cfg.ppo.lam)
            collect = time.monotonic() - t0
            if distilling:
                stats = self.distiller.update(model, self.ppo.optimizer, self.storage, cfg.ppo.epochs,
                                              cfg.ppo.num_minibatches, cfg.ppo.value_coef, clock)
            else:
                self.ppo.apply_learning_rates()     # the KL-adapted rate (a distillation phase set its own)
                ppo_from = self.distiller.cfg.samples if self.distiller is not None else 0.0
                stats = self.ppo.update(self.storage, clock,
                                        critic_only=self.samples < ppo_from + cfg.ppo.critic_warmup_samples)
            if self.style is not None:
                with clock("discriminator"):
                    stats.update(self.style.update())
            # The normaliser moves only between iterations: were it updated while acting,
            # the stored log-probabilities would not match the policy being updated, and
            # the KL schedule would read that mismatch as a too-large step.
            with clock("normalizer"):
                model.normalizer.update(self.storage.obs.reshape(-1, env.num_obs))
            self.iterations += 1
            n = cfg.ppo.steps_per_env * env.num_envs
            self.samples += n
            self.wall = time.monotonic() - start
            row = {"iteration": self.iterations, "samples": self.samples, "wall_s": round(self.wall, 1),
                   "samples_per_s": round(n / (time.monotonic() - t0), 1),
                   "reward": round(float(np.mean(rewards)), 4),
                   "episode_len_s": round(float(np.mean(ended_len)) * env.world.control_dt, 3) if ended_len else None,
                   "falls": falls, "tracking_error_cm": round(float(np.mean(track)) * 100, 2),
                   "max_episode_s": round(env.max_episode_steps() * env.world.control_dt, 2),
                   "nan_resets": env.nan_resets,
                   "hit_rate": round(hits / (hits + misses), 3) if hits + misses else None,
                   "curriculum_level": self._level(),
                   "collect_s": round(collect, 2), "distilling": distilling,
                   **{k: round(v, 4) for k, v in stats.items()}}
            focus = getattr(env.reference, "focus", None)
            if focus is not None:                # the changes' fall rates (bob_sim.envs.switch_focus)
                row.update(focus.summary())
            self.history.append(row)
            log_start = time.perf_counter()
            for k, v in row.items():
                if isinstance(v, (int, float)) and k != "iteration":
                    self.tb.add_scalar(f"train/{k}", v, self.samples)
            for k, v in terms.items():
                self.tb.add_scalar(f"reward/{k}", v, self.samples)
            if time.monotonic() - last_print > 10 or self.iterations == 1:
                last_print = time.monotonic()
                frac = max(self.samples / cfg.run.max_samples, self.wall / cfg.run.max_wall_s)
                print(f"[train {cfg.name}] it {self.iterations:5d}  {self.samples / 1e6:7.2f} M  "
                      f"{frac * 100:5.1f} %  {row['samples_per_s']:7.0f} samples/s  reward {row['reward']:.3f}  "
                      f"track {row['tracking_error_cm']:5.2f} cm  falls {falls:4d}  "
                      f"ep {row['episode_len_s'] or 0:5.2f}/{row['max_episode_s']:5.2f} s  "
                      f"lr {stats['learning_rate']:.1e}  std {stats['action_std']:.3f}"
                      + (f"  hits {row['hit_rate']:.2f}" if row["hit_rate"] is not None else "")
                      + (f"  level {row['curriculum_level']:.1f}" if row["curriculum_level"] is not None else "")
                      + (f"  changes fell {row['change_fall_rate']:.2f} (worst {row['change_fall_worst']:.2f})"
                         if "change_fall_rate" in row else ""),
                      flush=True)
            if self.iterations % cfg.run.checkpoint_every == 0:
                self.save(command)
            clock.add("logging", time.perf_counter() - log_start)
        path = self.save(command)
        if close:
            self.tb.close()
            env.close()
        print(f"[train {cfg.name}] done: {self.samples / 1e6:.2f} M samples in {self.wall / 60:.1f} min -> {path}",
              flush=True)
        return path


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="run folder (default: runs/train/<name>)")
    parser.add_argument("--resume", action="store_true", help="continue from <out>/latest")
    parser.add_argument("--resume-from", type=Path, default=None, metavar="FOLDER",
                        help="continue from this checkpoint folder (e.g. a shipped policy) into <out>")
    parser.add_argument("--init", type=Path, default=None,
                        help="start from this policy's weights (its observations a prefix of this run's)")
    parser.add_argument("--max-samples", type=float, default=None)
    parser.add_argument("--max-wall-s", type=float, default=None)
    parser.add_argument("--num-envs", type=int, default=None)
    parser.add_argument("--threads", type=int, default=None,
                        help="torch and physics threads (default: the config's; 1 when two runs share 2 cores)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override one config setting, e.g. --set ppo.epochs=3 (repeatable; kept in the "
                             "policy's metadata with the rest of the config)")
    args = parser.parse_args(argv)
    try:
        cfg = TrainConfig.load(args.config, tuple(args.set))
    except (OSError, ValueError, TypeError) as exc:
        print(f"bob train: {exc}", file=sys.stderr)
        return 2
    if args.max_samples is not None:
        cfg.run.max_samples = args.max_samples
    if args.max_wall_s is not None:
        cfg.run.max_wall_s = args.max_wall_s
    if args.num_envs is not None:
        cfg.env.num_envs = args.num_envs
    if args.threads is not None:
        cfg.run.torch_threads = cfg.run.physics_threads = args.threads
    out = args.out or Path("runs") / "train" / cfg.name
    if args.resume and args.resume_from:
        print("bob train: --resume or --resume-from, not both", file=sys.stderr)
        return 2
    if (out / "latest").exists() and not args.resume:
        print(f"bob train: {out} already has a checkpoint; pass --resume or choose --out", file=sys.stderr)
        return 2
    command = "./bob train " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    import signal
    signal.signal(signal.SIGTERM, _interrupt)     # a session or job manager stopping us: save, then exit
    try:
        resume = args.resume_from or args.resume
        runner = PriorDistillRun if cfg.run.prior_distill is not None else Trainer
        trainer = runner(cfg, out, resume=resume, init=None if resume else args.init)
    except ValueError as exc:         # a CheckpointError, or a config its parts refuse
        print(f"bob train: {exc}", file=sys.stderr)
        return 2
    try:
        trainer.train(command)
    except KeyboardInterrupt:
        path = trainer.save(command)
        print(f"[train {cfg.name}] interrupted: saved {path} at {trainer.samples / 1e6:.2f} M samples", flush=True)
        return 130
    return 0


def _interrupt(*_) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.exit(main())
