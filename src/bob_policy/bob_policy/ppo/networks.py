"""Actor-critic MLPs with a running observation normaliser."""
from __future__ import annotations

import torch
from torch import nn


def mlp(sizes: list[int], activation: type[nn.Module] = nn.ELU) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(activation())
    return nn.Sequential(*layers)


class Normalizer(nn.Module):
    """Running mean and variance of the observations (parallel Welford update)."""

    def __init__(self, size: int, clip: float = 10.0, min_std: float = 1e-2):
        super().__init__()
        self.min_std = min_std
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("var", torch.ones(size))
        self.register_buffer("count", torch.tensor(1e-4))
        self.clip = clip

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x[torch.isfinite(x).all(1)]     # a non-finite row would poison the statistics for good
        if x.shape[0] == 0:
            return
        b_mean, b_var, b_count = x.mean(0), x.var(0, unbiased=False), x.shape[0]
        delta = b_mean - self.mean
        total = self.count + b_count
        self.mean += delta * b_count / total
        m2 = self.var * self.count + b_var * b_count + delta ** 2 * self.count * b_count / total
        self.var = m2 / total
        self.count = total

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # A floor on the spread: features that barely vary (a reference offset that is
        # always ~0) must not be blown up into noise of +-10 that the policy reacts to.
        return torch.clamp((x - self.mean) / torch.sqrt(self.var).clamp_min(self.min_std), -self.clip, self.clip)


class ActorCritic(nn.Module):
    def __init__(self, num_obs: int, num_actions: int, actor_hidden=(512, 256), critic_hidden=(512, 256),
                 init_std: float = 0.3):
        super().__init__()
        self.normalizer = Normalizer(num_obs)
        self.actor = mlp([num_obs, *actor_hidden, num_actions])
        self.critic = mlp([num_obs, *critic_hidden, 1])
        self.log_std = nn.Parameter(torch.full((num_actions,), float(torch.log(torch.tensor(init_std)))))
        # Small last layer: the first actions stay near the reference pose.
        nn.init.uniform_(self.actor[-1].weight, -1e-3, 1e-3)
        nn.init.zeros_(self.actor[-1].bias)

    def distribution(self, obs_n: torch.Tensor) -> torch.distributions.Normal:
        # Unvalidated: a non-finite minibatch is PPO.update's to skip, not an exception mid-run.
        return torch.distributions.Normal(self.actor(obs_n), self.log_std.exp().expand(obs_n.shape[0], -1),
                                          validate_args=False)

    def act(self, obs: torch.Tensor, deterministic: bool = False):
        obs_n = self.normalizer(obs)
        mean = self.actor(obs_n)
        if deterministic:
            return mean
        dist = torch.distributions.Normal(mean, self.log_std.exp())
        action = dist.sample()
        return action, dist.log_prob(action).sum(-1), self.critic(obs_n).squeeze(-1)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.normalizer(obs)).squeeze(-1)
