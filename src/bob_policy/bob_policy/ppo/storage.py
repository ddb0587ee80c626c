"""Rollout storage with generalised advantage estimation."""
from __future__ import annotations

import torch


class RolloutStorage:
    def __init__(self, steps: int, num_envs: int, num_obs: int, num_actions: int):
        self.steps, self.num_envs = steps, num_envs
        self.obs = torch.zeros(steps, num_envs, num_obs)
        self.actions = torch.zeros(steps, num_envs, num_actions)
        self.log_probs = torch.zeros(steps, num_envs)
        self.values = torch.zeros(steps, num_envs)
        self.rewards = torch.zeros(steps, num_envs)
        self.dones = torch.zeros(steps, num_envs)
        self.advantages = torch.zeros(steps, num_envs)
        self.returns = torch.zeros(steps, num_envs)
        self.time_up = torch.zeros(steps, num_envs)
        self.t = 0

    def add(self, obs, actions, log_probs, values, rewards, dones, time_up=None) -> None:
        """One step of every world. `values` may be None, to be filled for the whole
        rollout at once (`set_values`); `time_up`: the worlds whose episode ended on
        its time limit, not a failure, bootstrapped with their value in
        `compute_returns`."""
        t = self.t
        self.obs[t], self.actions[t], self.log_probs[t] = obs, actions, log_probs
        self.rewards[t], self.dones[t] = rewards, dones
        self.time_up[t] = 0.0 if time_up is None else time_up
        if values is not None:
            self.values[t] = values
        self.t += 1

    def set_values(self, values: torch.Tensor) -> None:
        """The critic's values of the whole rollout's observations, (steps, worlds)."""
        self.values.copy_(values.reshape(self.steps, self.num_envs))

    def compute_returns(self, last_values: torch.Tensor, gamma: float, lam: float) -> None:
        # Time limits are not failures: such a step is paid its own value once more.
        rewards = self.rewards + gamma * self.values * self.time_up
        gae = torch.zeros(self.num_envs)
        for t in reversed(range(self.steps)):
            next_values = last_values if t == self.steps - 1 else self.values[t + 1]
            not_done = 1.0 - self.dones[t]
            delta = rewards[t] + gamma * next_values * not_done - self.values[t]
            gae = delta + gamma * lam * not_done * gae
            self.advantages[t] = gae
        self.returns = self.advantages + self.values
        adv = self.advantages
        self.advantages = (adv - adv.mean()) / (adv.std() + 1e-8)
        self.t = 0

    def minibatches(self, num_minibatches: int, epochs: int):
        n = self.steps * self.num_envs
        flat = [x.reshape(n, *x.shape[2:]) for x in (self.obs, self.actions, self.log_probs, self.values,
                                                     self.advantages, self.returns)]
        size = n // num_minibatches
        for _ in range(epochs):
            perm = torch.randperm(n)
            for i in range(num_minibatches):
                idx = perm[i * size:(i + 1) * size]
                yield [x[idx] for x in flat]
