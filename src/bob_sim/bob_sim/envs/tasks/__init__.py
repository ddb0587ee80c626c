"""Tasks layered on the imitation: what Bob is asked to do besides following his clip.

A task is a class registered with `@task("kind")` in a module of this package and
named in the env config (`env.tasks: [{kind: strike, ...}]`; `env.strike:` is the
older spelling of one strike or reach task). It owns its goals and answers five
questions for the environment, all in bulk over the worlds:

    reset(env, idx, frames)   new goals for worlds `idx` that restart on reference `frames`
    observe(env) -> (N, obs_size)   the task's inputs, appended to the imitation observation
    reward(env, step) -> TaskReward  its reward (blended with the imitation reward by its
                                     weight) and its successes this step (e.g. "hit")
    failure(env) -> (N,) bool        worlds whose episode the task ends as failed
    after_step(env, done) -> dict    goals replaced or judged once the step's ends are known

Its settings are read by its `parse(kind, settings, where)` (a dataclass through
`from_mapping`), so a misspelt setting is refused by name when the config loads.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..registry import Registry

TASKS: Registry = Registry("task", __name__)
task = TASKS.register


@dataclass
class TaskReward:
    reward: np.ndarray                       # (N,) in [0, 1]
    weight: float                            # the task's share; the imitation keeps 1 - weight
    events: dict = field(default_factory=dict)   # (N,) bool arrays by name, e.g. {"hit": ...}


class Task(Protocol):
    name: str          # its reward's name among the step's terms
    obs_size: int

    def reset(self, env, idx: np.ndarray, frames: np.ndarray) -> None: ...

    def observe(self, env) -> np.ndarray: ...

    def reward(self, env, step) -> TaskReward: ...

    def failure(self, env) -> np.ndarray: ...

    def after_step(self, env, done: np.ndarray) -> dict: ...


def parse_task(entry: dict, where: str):
    """A config entry {kind: NAME, ...settings} as (kind, its parsed settings)."""
    if not isinstance(entry, dict) or "kind" not in entry:
        raise ValueError(f"{where}: each task needs a kind, e.g. {{kind: strike, ...}}; got {entry!r}")
    settings = dict(entry)
    kind = settings.pop("kind")
    return kind, TASKS.get(kind).parse(kind, settings, where)


def build_task(kind: str, settings, env) -> Task:
    return TASKS.get(kind)(settings, env)
