"""The discriminator, its loss and the style reward (the same for AMP and APP).

Least squares (the original work's and AMP's LSGAN): dataset samples are pushed
to D = 1, the policy's to D = -1, with a gradient penalty (weight 10) on the
dataset samples, a logit regulariser on the last layer (0.05) and weight decay
(5e-4), DeepMimic's settings. The style reward is max(0, 1 - 0.25 (D - 1)^2): 1
where D takes a sample for the dataset's, 0 where it is sure it is the policy's.
Inputs are normalised with running statistics of the dataset, so a feature's
scale does not decide how much D looks at it.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from ..ppo.networks import Normalizer, mlp


@dataclass
class DiscriminatorConfig:
    hidden: tuple = (1024, 512)           # DeepMimic's; smaller trains faster on a CPU
    learning_rate: float = 1e-4
    gradient_penalty: float = 10.0
    logit_reg: float = 0.05
    weight_decay: float = 5e-4
    updates_per_iteration: int = 2
    minibatch: int = 512


class Discriminator(nn.Module):
    def __init__(self, num_inputs: int, cfg: DiscriminatorConfig):
        super().__init__()
        self.cfg = cfg
        self.normalizer = Normalizer(num_inputs)
        self.net = mlp([num_inputs, *cfg.hidden, 1], activation=nn.ReLU)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(self.normalizer(x)).squeeze(-1)

    @torch.no_grad()
    def style_reward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.clamp(1.0 - 0.25 * (self(x) - 1.0) ** 2, min=0.0)

    def loss(self, expert: torch.Tensor, policy: torch.Tensor) -> tuple[torch.Tensor, dict]:
        """LSGAN loss with the gradient penalty on the dataset samples."""
        expert = expert.detach().requires_grad_(True)
        d_expert = self.net(self.normalizer(expert)).squeeze(-1)
        d_policy = self(policy.detach())
        lsgan = 0.5 * ((d_expert - 1.0) ** 2).mean() + 0.5 * ((d_policy + 1.0) ** 2).mean()
        grad, = torch.autograd.grad(d_expert.sum(), expert, create_graph=True)
        penalty = grad.square().sum(-1).mean()
        last = self.net[-1].weight
        loss = lsgan + self.cfg.gradient_penalty * penalty + self.cfg.logit_reg * last.square().sum()
        accuracy = 0.5 * ((d_expert > 0).float().mean() + (d_policy < 0).float().mean())
        return loss, {"d_loss": float(lsgan.detach()), "d_penalty": float(penalty.detach()),
                      "d_accuracy": float(accuracy), "d_expert": float(d_expert.detach().mean()),
                      "d_policy": float(d_policy.detach().mean())}


class DiscriminatorTrainer:
    """Adam on the discriminator, a few minibatch updates per PPO iteration."""

    def __init__(self, disc: Discriminator):
        self.disc = disc
        cfg = disc.cfg
        self.optimizer = torch.optim.AdamW(disc.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)

    def update(self, expert: torch.Tensor, policy: torch.Tensor) -> dict:
        """One iteration's updates from a dataset batch and a policy batch (rows of features)."""
        cfg = self.disc.cfg
        self.disc.normalizer.update(expert)
        stats: dict = {}
        for _ in range(cfg.updates_per_iteration):
            i = torch.randint(0, len(expert), (cfg.minibatch,))
            j = torch.randint(0, len(policy), (cfg.minibatch,))
            loss, stats = self.disc.loss(expert[i], policy[j])
            self.optimizer.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(self.disc.parameters(), 1.0)
            self.optimizer.step()
        return stats
