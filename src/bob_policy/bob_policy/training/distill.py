"""Distilling specialists into one multi-skill policy (DAgger), before PPO fine-tunes it.

For a multi-clip env (bob_sim.envs.multi_clip), each world's selected skill has an
expert: the specialist trained to imitate that clip. The experts see what they were
trained on, the imitation observation, which is the first part of the multi-skill
policy's own (the one-hot follows it; the observation is heading-invariant and
relative to the placed reference, so a specialist needs no change to read it).
They label the states the student visits with their actions, and the student
learns those by regression (Ross et al. 2011, DAgger). With probability `beta`,
annealed from `beta[0]` to `beta[1]` over the phase, a world executes the expert's
action instead of the student's, so early states are the experts' own. The critic
learns the returns of what was executed at the same time, so that PPO, which takes
over after `samples`, starts from a value function as well as a policy.

A skill may have no expert (`experts: {jump: null}`: no specialist imitates its clip
yet): its worlds act with the student's sample and are left out of the regression,
so it learns by PPO alone, after the phase.

An expert trained with a task sees that task's inputs after the imitation observation
(punch_strike: its target, 4 numbers). The env does not make them, so whoever runs
the distiller supplies them (`task_inputs`: rows -> those numbers for those worlds;
bob_policy.training.prior_distill gives the punch a target in hindsight).

Why: the original work's multi-skill walk took 207 M samples of PPO from scratch;
the specialists already know each skill. Imitation from experts is what the
literature uses to cut that (e.g. policy distillation, Rusu et al. 2016).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import torch

from bob_sim.core.config import from_mapping

from ..checkpoints.checkpoint import read_meta
from ..checkpoints.library import resolve_policy
from ..checkpoints.policy import LoadedPolicy
from ..ppo.clock import PhaseClock


@dataclass
class DistillConfig:
    experts: dict = field(default_factory=dict)   # skill name -> policy (a shipped name or a folder), or null
    samples: float = 4e6                          # the distillation phase; PPO fine-tunes after it
    beta: tuple = (1.0, 0.0)                      # P(execute the expert's action), annealed over ...
    beta_samples: Optional[float] = None        # ... this many samples, then held (None: the whole phase)
    learning_rate: float = 3e-4
    bc_weight: float = 1.0                        # the action regression against the value loss

    @classmethod
    def from_dict(cls, d: dict) -> "DistillConfig":
        cfg = from_mapping(cls, d, "run.distill")
        if not any(cfg.experts.values()):
            raise ValueError("run.distill.experts: name the expert of every skill (null for one without), "
                             "e.g. {walk: walk}")
        if not (len(cfg.beta) == 2 and all(0.0 <= float(b) <= 1.0 for b in cfg.beta)):
            raise ValueError(f"run.distill.beta: {list(cfg.beta)}; expected [start, end] in 0..1")
        if cfg.beta_samples is not None and not 0 < float(cfg.beta_samples) <= float(cfg.samples):
            raise ValueError(f"run.distill.beta_samples: {cfg.beta_samples}; expected 0 < it <= samples "
                             f"({cfg.samples:g}), or null for the whole phase")
        return cfg


class Distiller:
    def __init__(self, cfg: DistillConfig, env, rng: np.random.Generator):
        source = env.reference
        skills = getattr(source, "skill_set", None)
        if skills is None:
            raise ValueError("run.distill needs a multi-clip env (env.selector): experts label its selected skills")
        missing = sorted(set(skills.skills) - set(cfg.experts))
        unknown = sorted(set(cfg.experts) - set(skills.skills))
        if missing or unknown:
            raise ValueError(f"run.distill.experts: {'no expert for ' + str(missing) if missing else ''}"
                             f"{'; ' if missing and unknown else ''}"
                             f"{'not skills of ' + skills.name + ': ' + str(unknown) if unknown else ''}")
        self.cfg, self.env, self.rng = cfg, env, rng
        self.obs_size = env.obs_builder.size          # what a specialist sees: the imitation observation
        joints = list(env.layout.joint_names)
        self.experts = []
        self.task_sizes = []                          # per skill: the expert's task inputs after it (0: none)
        self.task_inputs: Optional[Callable[[int, np.ndarray], np.ndarray]] = None
        for name in skills.skills:
            if cfg.experts[name] is None:
                self.experts.append(None)           # learned by PPO alone
                self.task_sizes.append(0)
                continue
            folder = resolve_policy(str(cfg.experts[name]))
            size = read_meta(folder).get("observation", {}).get("size")
            extra = size - self.obs_size if isinstance(size, int) else 0
            expert = LoadedPolicy(folder, self.obs_size + max(extra, 0), joints)
            self.task_sizes.append(max(extra, 0))
            if abs(expert.action_scale - env.cfg.action_scale) > 1e-9:
                raise ValueError(f"run.distill.experts.{name}: acts at scale {expert.action_scale}, "
                                 f"this env at {env.cfg.action_scale}")
            self.experts.append(expert)
        self.has_expert = np.array([e is not None for e in self.experts])
        self.labels: list[torch.Tensor] = []

    def active(self, samples: int) -> bool:
        return samples < self.cfg.samples

    def beta(self, samples: int) -> float:
        """P(a world executes its expert's action) at `samples`: annealed linearly from
        beta[0] to beta[1] over `beta_samples`, then held. With beta 0 for the rest of
        the phase the student acts everywhere and the experts only label its states:
        DAgger proper, so PPO inherits a student that has learned to recover from its
        own mistakes, not one that only ever followed the experts."""
        a, b = (float(v) for v in self.cfg.beta)
        span = float(self.cfg.samples if self.cfg.beta_samples is None else self.cfg.beta_samples)
        return a + (b - a) * min(1.0, samples / max(span, 1.0))

    @torch.no_grad()
    def label(self, obs: torch.Tensor, skill: Optional[np.ndarray] = None) -> torch.Tensor:
        """Each world's expert action (its mean), by the skill it imitates (default: the
        env's current selection); NaN for a skill with no expert."""
        skill = self.env.reference.skill if skill is None else skill
        out = torch.full((obs.shape[0], self.env.num_actions), float("nan"))
        for c, expert in enumerate(self.experts):
            rows = np.flatnonzero(skill == c)
            if rows.size and expert is not None:
                seen = obs[rows, :self.obs_size].numpy()
                if self.task_sizes[c]:
                    if self.task_inputs is None:
                        raise ValueError(f"run.distill.experts: the expert of skill {c} sees {self.task_sizes[c]} task "
                                         "inputs after the imitation observation, and nothing supplies them")
                    seen = np.concatenate([seen, self.task_inputs(c, rows)], axis=1)
                out[rows] = torch.from_numpy(expert.act(seen))
        return out

    def act(self, obs: torch.Tensor, action: torch.Tensor, samples: int) -> torch.Tensor:
        """Label the step (kept for the update) and choose what is executed: the expert's
        action in a `beta` share of the worlds, the student's sample elsewhere."""
        label = self.label(obs)
        self.labels.append(label)
        use_expert = torch.from_numpy(self.rng.random(obs.shape[0]) < self.beta(samples))
        use_expert &= torch.from_numpy(self.has_expert[self.env.reference.skill])
        return torch.where(use_expert[:, None], label, action)

    def update(self, model, optimizer, storage, epochs: int, num_minibatches: int, value_coef: float,
               clock: Optional[PhaseClock] = None) -> dict:
        """Regress the actor's mean onto the experts' actions and the critic onto the returns."""
        clock = clock or PhaseClock()
        labels = torch.stack(self.labels).reshape(-1, self.env.num_actions)
        self.labels = []
        n = labels.shape[0]
        obs = storage.obs.reshape(n, -1)
        returns = storage.returns.reshape(n)
        for g in optimizer.param_groups:
            g["lr"] = self.cfg.learning_rate
        size = n // num_minibatches
        total = {"bc_loss": 0.0, "value_loss": 0.0}
        count = 0
        clock.mark()
        for _ in range(epochs):
            perm = torch.randperm(n)
            for i in range(num_minibatches):
                idx = perm[i * size:(i + 1) * size]
                obs_n = model.normalizer(obs[idx])
                labelled = ~torch.isnan(labels[idx, 0])     # worlds whose skill has an expert
                diff = (model.actor(obs_n) - labels[idx])[labelled]
                bc = diff.square().mean() if diff.numel() else diff.sum()
                value = (model.critic(obs_n).squeeze(-1) - returns[idx]).square().mean()
                loss = self.cfg.bc_weight * bc + value_coef * value
                clock.lap("update_forward")
                optimizer.zero_grad()
                loss.backward()
                clock.lap("update_backward")
                torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
                optimizer.step()
                clock.lap("update_optimizer")
                total["bc_loss"] += float(bc.detach())
                total["value_loss"] += float(value.detach())
                count += 1
        out = {k: v / max(count, 1) for k, v in total.items()}
        out.update(policy_loss=0.0, kl=0.0, clip_fraction=0.0, skipped_minibatches=0,
                   learning_rate=self.cfg.learning_rate, action_std=model.log_std.detach().exp().mean().item())
        return out
