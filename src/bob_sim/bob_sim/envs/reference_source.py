"""The reference source: which clip frame each world imitates.

One clip (`ClipReference`, here) or several chosen by a one-hot (`multi_clip.
MultiClipReference`). Both answer the same questions per world:
    sample(rng, n) -> start          where episodes may start (reference state
                                     initialisation): {"frame": ...} and what else
                                     the source needs to place it
    start_state(start) -> dict       Bob's state there
    begin(idx, start, rng)           worlds `idx` start their episodes there
    next_joint_pos() -> (N, J)       what the residual actions are added to
    state() -> dict                  the reference now (what the reward terms compare with)
    next_targets() -> dict           what the observation shows of the next frame
    ended() -> (N,) bool             a one-shot clip that has ended the episode
    after_step(rng, bob) -> worlds   selection changes, where the source makes them
    observe() -> (N, k)              inputs the source adds (the one-hot), k = obs_size
"""
from __future__ import annotations

import numpy as np

from .observations import next_targets
from .reference import ReferenceTrack
from .rotations import quat_conj, quat_rotate


class ClipReference:
    obs_size = 0

    def __init__(self, track: ReferenceTrack, num_envs: int):
        self.track = track
        self.frame = np.zeros(num_envs, dtype=np.int64)     # absolute reference frame per world

    def sample(self, rng: np.random.Generator, n: int) -> dict:
        """Start frames for reference state initialisation: uniform over the clip (a
        one-shot clip's last frame excluded: it would end at once)."""
        r = self.track
        return {"frame": rng.integers(0, r.num_frames if r.loop else r.num_frames - 1, size=n)}

    def start_state(self, start: dict) -> dict:
        """Bob in the reference's state at the start's frames (root angular velocity in
        the body frame, as MuJoCo's qvel has it)."""
        frames = start["frame"]
        r = self.track
        return {"root_pos": r.root_pos[frames], "root_quat": r.root_quat[frames], "joint_pos": r.joint_pos[frames],
                "root_lin_vel": r.root_lin_vel[frames],
                "root_ang_vel": quat_rotate(quat_conj(r.root_quat[frames]), r.root_ang_vel[frames]),
                "joint_vel": r.joint_vel[frames]}

    def begin(self, idx: np.ndarray, start: dict, rng: np.random.Generator) -> None:
        self.frame[idx] = start["frame"]

    def next_targets(self) -> dict:
        return next_targets(self.track, self.frame)

    def after_step(self, rng: np.random.Generator, bob: dict) -> np.ndarray:
        return np.zeros(0, dtype=np.int64)

    def observe(self) -> np.ndarray:
        return np.zeros((len(self.frame), 0))

    def next_joint_pos(self) -> np.ndarray:
        """(N, J): the pose the reference reaches on the coming step."""
        i_next, _ = self.track.index(self.frame + 1)
        return self.track.joint_pos[i_next]

    def state(self) -> dict:
        """The reference's state at each world's current frame (world frame, the
        looping clip's root carried on by its cycles)."""
        r = self.track
        i, _ = r.index(self.frame)
        off = r.offset(self.frame)
        return dict(root_pos=r.root_pos[i] + off, root_quat=r.root_quat[i], root_lin_vel=r.root_lin_vel[i],
                    root_ang_vel=r.root_ang_vel[i], joint_pos=r.joint_pos[i], joint_vel=r.joint_vel[i],
                    body_pos=r.body_pos[i] + off[:, None, :], com_vel=r.com_vel[i])

    def ended(self) -> np.ndarray:
        """Worlds whose one-shot clip has reached its last frame."""
        if self.track.loop:
            return np.zeros(self.frame.shape, dtype=bool)
        return self.frame >= self.track.num_frames - 1
