"""The strike and reach tasks as parts of the environment.

The geometry, hit rule, reward and curriculum are `envs.strike.StrikeTask`'s (the
skill manager in the app uses the same class); this part connects it to the
environment's step: where Bob's root and limbs are, which reference frame it is.
"""
from __future__ import annotations

import numpy as np

from ..strike import StrikeConfig, StrikeTask
from . import TaskReward, task


@task("strike")
@task("reach")
class StrikePart:
    name = "strike"

    @staticmethod
    def parse(kind: str, settings: dict, where: str) -> StrikeConfig:
        return StrikeConfig.from_dict({**settings, "kind": kind})

    def __init__(self, cfg: StrikeConfig, env):
        self.task = StrikeTask(cfg, env.world.model, env.layout, env.num_envs, env.rng, env.ref)
        self.obs_size = self.task.obs_size
        self._hit = np.zeros(env.num_envs, dtype=bool)

    def _root(self, env, idx=slice(None)):
        a = env.layout.root_qpos
        return env.world.qpos[idx, a:a + 3], env.world.qpos[idx, a + 3:a + 7]

    def reset(self, env, idx: np.ndarray, frames: np.ndarray) -> None:
        self.task.reset(idx, frames, *self._root(env, idx))

    def observe(self, env) -> np.ndarray:
        return self.task.observe(*self._root(env))

    def reward(self, env, step) -> TaskReward:
        s = env.world.sensor_layout
        sens = env.world.substep_sensors
        reward, hit = self.task.update(sens[:, :, s.body_pos], sens[:, :, s.body_quat],
                                       sens[:, :, s.body_linvel], sens[:, :, s.body_angvel], env.frame)
        self._hit = hit
        return TaskReward(reward, self.task.weight(env.samples), {"hit": hit})

    def failure(self, env) -> np.ndarray:
        return np.zeros(env.num_envs, dtype=bool)

    def after_step(self, env, done: np.ndarray) -> dict:
        """Replace the targets whose moment is past (missed: replaced unhit) and judge
        the curriculum; `target_open`: an episode ending on a target whose moment came."""
        missed = self.task.advance(env.frame, *self._root(env))
        open_ = done & self.task.pending_missed(env.frame)
        self.task.score(self._hit, missed, open_)
        return {"missed": missed, "target_open": open_}
