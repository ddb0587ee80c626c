"""No reference to follow: episodes start in states of a motion dataset, and that is all.

The source for a policy that picks its own motion (an adversarial prior, AMP or
APP): reference state initialisation from the dataset's clips (a clip and a
frame at random, as DeepMimic's AMP scenes start), then nothing to imitate: no
reference state, no phase, no next pose. Its actions are absolute PD targets
(`env.action_mode: absolute`), the form the simulator receives and an APP
discriminator judges.
"""
from __future__ import annotations

import numpy as np

from .multi_clip import MultiClipReference, SelectorConfig


class DatasetStarts:
    obs_size = 0

    def __init__(self, skill_set: str, model, layout, control_dt: float, num_envs: int):
        # The multi-clip source's clips and sampling; its selection is never used.
        self._clips = MultiClipReference(SelectorConfig(skill_set=skill_set, hold_s=(1e9, 1e9)), model, layout,
                                         control_dt, num_envs)
        self.skill_set = self._clips.skill_set
        self.tracks = self._clips.tracks
        self.frame = np.zeros(num_envs, dtype=np.int64)     # steps since the episode began

    def sample(self, rng: np.random.Generator, n: int) -> dict:
        return self._clips.sample(rng, n)

    def start_state(self, start: dict) -> dict:
        return self._clips.start_state(start)

    def begin(self, idx: np.ndarray, start: dict, rng: np.random.Generator) -> None:
        self.frame[idx] = 0

    def next_joint_pos(self):
        return None

    def state(self):
        return None

    def next_targets(self):
        return None

    def ended(self) -> np.ndarray:
        return np.zeros(self.frame.shape, dtype=bool)

    def after_step(self, rng: np.random.Generator, bob: dict) -> np.ndarray:
        return np.zeros(0, dtype=np.int64)

    def observe(self) -> np.ndarray:
        return np.zeros((len(self.frame), 0))
