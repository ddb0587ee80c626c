"""Which clip of a set Bob's motion is nearest: how `./bob eval-styles` tells whether Bob
performs the selected skill. ROS-free.

A stretch of Bob's motion (a window of control steps) is compared with each clip at
every phase it could start on: the phase-matched error is the mean, over the window's
frames and Bob's bodies, of the distance between his and the clip's body positions,
each pose root-relative in its own pelvis heading frame (the tracking error's
root-relative measure, so where Bob is and which way he faces do not matter), at the
clip's phase that makes it smallest. The clip nearest his motion is the one whose
error is smallest.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from bob_sim.envs.matching import local_bodies
from bob_sim.envs.reference import ReferenceTrack


class ClipRecognizer:
    def __init__(self, tracks: Sequence[ReferenceTrack]):
        self.frames = [int(t.num_frames) for t in tracks]
        self.loop = [bool(t.loop) for t in tracks]
        self.poses = [local_bodies(t.body_pos[:n], t.root_pos[:n], t.root_quat[:n])
                      for t, n in zip(tracks, self.frames)]

    def errors(self, bodies: np.ndarray) -> np.ndarray:
        """(clips,) phase-matched errors (m) of a window of Bob's local body positions
        (K, B, 3) (`local_bodies` of his poses, one a control step)."""
        k = np.arange(len(bodies))
        out = np.empty(len(self.poses))
        for c, (ref, n, loop) in enumerate(zip(self.poses, self.frames, self.loop)):
            # dist[i, j]: Bob's frame i against the clip's frame j.
            dist = np.linalg.norm(bodies[:, None] - ref[None], axis=-1).mean(-1)
            start = np.arange(n)[:, None] + k[None, :]
            cols = start % n if loop else np.minimum(start, n - 1)
            out[c] = dist[k[None, :], cols].mean(1).min()
        return out

    def nearest(self, bodies: np.ndarray) -> int:
        """The index of the clip nearest the window."""
        return int(np.argmin(self.errors(bodies)))
