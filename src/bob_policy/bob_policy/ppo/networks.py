"""Actor-critic MLPs with a running observation normaliser."""
from __future__ import annotations

import math
from typing import Optional

import torch
import torch.nn.functional as F
from torch import nn

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)


class _LowPrecisionGrad(torch.autograd.Function):
    """y = x W^T + b in float32; the backward's two matrix products in `dtype`.

    Why not autocast: PPO divides the new policy's probabilities by the acting
    policy's, so the forward pass must be the acting pass to the last bit. Under
    bfloat16 autocast a walk policy's log-probabilities move by 0.04 on average (0.2
    at most) at an action noise of 0.2, as much as the clip range allows a whole
    update. The gradients, which are noisy minibatch estimates anyway, lose about 1 %
    of their norm to bfloat16 here; the backward is two thirds of the update's
    products and runs on the CPU's bfloat16 units (AMX/AVX512-BF16) several times faster.
    """

    @staticmethod
    def forward(ctx, x, weight, bias, dtype):
        ctx.save_for_backward(x, weight)
        ctx.dtype = dtype
        return F.linear(x, weight, bias)

    @staticmethod
    def backward(ctx, grad):
        x, weight = ctx.saved_tensors
        g = grad.to(ctx.dtype)
        grad_x = (g @ weight.to(ctx.dtype)).float() if ctx.needs_input_grad[0] else None
        grad_w = (g.t() @ x.to(ctx.dtype)).float()
        return grad_x, grad_w, grad.sum(0), None


def cpu_has_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 matrices in hardware (AMX or AVX512-BF16);
    elsewhere bfloat16 is emulated and slower than float32."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line for line in f if line.startswith("flags")), "").split()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


def grad_dtype(precision: str) -> Optional[torch.dtype]:
    """A config's backward precision as a dtype: "float32", "bfloat16", or "auto"
    (bfloat16 where the CPU has it in hardware)."""
    if precision not in ("float32", "bfloat16", "auto"):
        raise ValueError(f"backward precision {precision!r}: use float32, bfloat16 or auto")
    if precision == "auto":
        precision = "bfloat16" if cpu_has_bfloat16() else "float32"
    return torch.bfloat16 if precision == "bfloat16" else None


class Linear(nn.Linear):
    """nn.Linear (same parameters, same state-dict keys) whose backward can run in a
    lower precision (`grad_dtype`); inference and no-grad passes are plain float32."""

    grad_dtype: Optional[torch.dtype] = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.grad_dtype is None or not torch.is_grad_enabled():
            return F.linear(x, self.weight, self.bias)
        return _LowPrecisionGrad.apply(x, self.weight, self.bias, self.grad_dtype)


def mlp(sizes: list[int], activation: type[nn.Module] = nn.ELU) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(Linear(sizes[i], sizes[i + 1]))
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

    def set_grad_dtype(self, dtype: Optional[torch.dtype]) -> None:
        """The precision of the backward's matrix products (None: float32)."""
        for layer in self.modules():
            if isinstance(layer, Linear):
                layer.grad_dtype = dtype

    # The Gaussian policy written out (torch.distributions builds an object, checks and
    # broadcasts on every call: a fifth of acting at 128 worlds). Unvalidated: a
    # non-finite minibatch is PPO.update's to skip, not an exception mid-run.
    def log_prob(self, obs_n: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Summed log-density of `actions` under the policy at normalised observations."""
        z = (actions - self.actor(obs_n)) * torch.exp(-self.log_std)
        return -0.5 * z.square().sum(-1) - (self.log_std.sum() + LOG_SQRT_2PI * z.shape[-1])

    def entropy(self) -> torch.Tensor:
        return self.log_std.sum() + (0.5 + LOG_SQRT_2PI) * self.log_std.numel()

    def act(self, obs: torch.Tensor, deterministic: bool = False, value: bool = True):
        """The mean action (`deterministic`), or a sampled action, its log-probability and
        the critic's value (None with `value=False`: the trainer values a whole rollout
        in one pass after it, `RolloutStorage.set_values`)."""
        obs_n = self.normalizer(obs)
        mean = self.actor(obs_n)
        if deterministic:
            return mean
        noise = torch.randn_like(mean)
        action = mean + self.log_std.exp() * noise
        log_prob = -0.5 * noise.square().sum(-1) - (self.log_std.sum() + LOG_SQRT_2PI * mean.shape[-1])
        return action, log_prob, self.critic(obs_n).squeeze(-1) if value else None

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.normalizer(obs)).squeeze(-1)
