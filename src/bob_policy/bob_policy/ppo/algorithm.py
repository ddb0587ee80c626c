"""The PPO update: clipped surrogate, clipped value loss, adaptive learning rate by KL."""
from __future__ import annotations

from dataclasses import dataclass
from itertools import groupby
from typing import Optional

import torch
from torch import nn

from bob_sim.core.config import from_mapping

from .clock import PhaseClock
from .networks import ActorCritic, grad_dtype
from .storage import RolloutStorage


@dataclass
class PPOConfig:
    steps_per_env: int = 64
    epochs: int = 5
    num_minibatches: int = 4
    gamma: float = 0.95             # DeepMimic: 0.95 imitation, 0.99 tasks
    lam: float = 0.95
    clip: float = 0.2
    learning_rate: float = 3e-4
    desired_kl: float = 0.01        # the learning rate adapts to keep KL near this (rsl_rl's schedule)
    # None: the critic steps at the actor's KL-adapted rate (rsl_rl's way, and how every shipped
    # policy was trained). A number: the critic's own fixed rate. The KL schedule is about the
    # policy; late in a run it holds the rate near its 1e-5 floor, where the value function
    # barely follows a changing task (DeepMimic steps its critic separately for this reason).
    critic_learning_rate: Optional[float] = None
    value_coef: float = 1.0
    entropy_coef: float = 0.0
    max_grad_norm: float = 1.0
    actor_hidden: tuple = (512, 256)
    critic_hidden: tuple = (512, 256)
    init_std: float = 0.3
    # The precision of the update's backward products: "auto" (bfloat16 where the CPU has
    # it in hardware, else float32), "bfloat16" or "float32" (how the policies shipped
    # before 2026-12-18 trained). The forward pass, and so the PPO ratio, stays float32
    # (networks._LowPrecisionGrad). Samples are worth as much: the walk from scratch
    # with it, 3.56 M samples, tracks 1.86 cm with no fall in 20 x 20 s (float32: 2.1 cm).
    backward_precision: str = "auto"
    # Samples at the start of a run (`--init` warm starts) in which only the critic learns:
    # a policy distilled without a critic (the priors' warm start) would otherwise be
    # pushed around by the advantages of a value function that knows nothing yet. The
    # actor, its noise and the KL schedule stand still meanwhile (the discriminator trains).
    # Counted from where PPO takes over: after a distillation phase (run.distill), whose
    # critic learned the returns of what the experts and the student did together.
    critic_warmup_samples: float = 0.0

    @classmethod
    def from_dict(cls, d: dict) -> "PPOConfig":
        return from_mapping(cls, d, "ppo")


def parameter_groups(model: nn.Module) -> list[dict]:
    """The model's parameters as optimizer groups by role ("critic" or "actor", the
    exploration noise included), each a run of consecutive parameters, so the groups
    keep the order of model.parameters(): an optimizer state saved as one group (before
    the critic had a rate of its own) maps onto them index for index."""
    role = lambda item: "critic" if item[0].startswith("critic.") else "actor"  # noqa: E731
    return [{"params": [p for _, p in run], "role": key} for key, run in groupby(model.named_parameters(), key=role)]


class PPO:
    def __init__(self, model: ActorCritic, cfg: PPOConfig):
        self.model, self.cfg = model, cfg
        model.set_grad_dtype(grad_dtype(cfg.backward_precision))
        self.optimizer = torch.optim.Adam(parameter_groups(model), lr=cfg.learning_rate)
        self.learning_rate = cfg.learning_rate
        self.apply_learning_rates()

    def apply_learning_rates(self) -> None:
        for g in self.optimizer.param_groups:
            critic_own = g.get("role") == "critic" and self.cfg.critic_learning_rate is not None
            g["lr"] = self.cfg.critic_learning_rate if critic_own else self.learning_rate

    def _adapt_learning_rate(self, kl: float) -> None:
        """rsl_rl's KL schedule, applied once per epoch on the epoch's mean KL.

        Adapting after every minibatch (as rsl_rl does) reads the KL accumulated
        since the iteration began, so late minibatches always look too far and the
        rate ratchets down; measured here, it settled 4x below what the KL target
        allows (2.6e-5 against about 1e-4).
        """
        cfg = self.cfg
        if cfg.desired_kl <= 0:
            return
        if kl > 2.0 * cfg.desired_kl:
            self.learning_rate = max(1e-5, self.learning_rate / 1.5)
        elif kl < 0.5 * cfg.desired_kl:
            self.learning_rate = min(1e-3, self.learning_rate * 1.5)
        self.apply_learning_rates()

    def update(self, storage: RolloutStorage, clock: Optional[PhaseClock] = None,
               critic_only: bool = False) -> dict[str, float]:
        """One PPO update on `storage`; `critic_only`: the value loss alone (see
        PPOConfig.critic_warmup_samples)."""
        cfg, model = self.cfg, self.model
        clock = clock or PhaseClock()
        stats = {"policy_loss": 0.0, "value_loss": 0.0, "kl": 0.0, "clip_fraction": 0.0}
        skipped = 0
        count = 0
        epoch_kl: list[float] = []
        clock.mark()
        for obs, actions, old_log_probs, old_values, adv, returns in storage.minibatches(cfg.num_minibatches,
                                                                                           cfg.epochs):
            clock.lap("update_gather")
            obs_n = model.normalizer(obs)
            log_probs = model.log_prob(obs_n, actions)
            values = model.critic(obs_n).squeeze(-1)
            with torch.no_grad():
                ratio_log = log_probs - old_log_probs
                kl = ((ratio_log.exp() - 1) - ratio_log).mean()     # an unbiased, low-variance KL estimate
            ratio = torch.exp(log_probs - old_log_probs)
            surrogate = torch.min(ratio * adv, torch.clamp(ratio, 1 - cfg.clip, 1 + cfg.clip) * adv)
            policy_loss = -surrogate.mean()
            clipped = old_values + torch.clamp(values - old_values, -cfg.clip, cfg.clip)
            value_loss = torch.max((values - returns) ** 2, (clipped - returns) ** 2).mean()
            loss = policy_loss + cfg.value_coef * value_loss
            if critic_only:
                loss = cfg.value_coef * value_loss
            elif cfg.entropy_coef:
                loss = loss - cfg.entropy_coef * model.entropy()
            clock.lap("update_forward")
            self.optimizer.zero_grad()
            loss.backward()
            clock.lap("update_backward")
            grad_norm = nn.utils.clip_grad_norm_(model.parameters(), cfg.max_grad_norm)
            if not (torch.isfinite(loss) and torch.isfinite(grad_norm)):
                # One bad sample (an overflowing ratio, a non-finite input) would make
                # every weight NaN for good: skip this minibatch's step and count it.
                skipped += 1
                clock.lap("update_optimizer")
                continue
            # The KL schedule reads only minibatches that were learned from.
            epoch_kl.append(float(kl))
            if len(epoch_kl) == cfg.num_minibatches and not critic_only:
                self._adapt_learning_rate(sum(epoch_kl) / len(epoch_kl))
                epoch_kl = []
            self.optimizer.step()
            stats["policy_loss"] += policy_loss.item()
            stats["value_loss"] += value_loss.item()
            stats["kl"] += float(kl)
            stats["clip_fraction"] += float(((ratio - 1).abs() > cfg.clip).float().mean())
            count += 1
            clock.lap("update_optimizer")
        out = {k: v / max(count, 1) for k, v in stats.items()}
        out["skipped_minibatches"] = skipped
        out["learning_rate"] = self.learning_rate
        out["action_std"] = model.log_std.detach().exp().mean().item()
        return out
