"""A standing clip from a pose of another: one frame held still, as a loop.

The acrobatics skill set needs something for Bob to do between flips: to land in and
wait in until the next one is selected. No shipped capture stands still in the
flips' own stance (FAIR's idle take waves and shifts its weight; the walk cannot be
flipped from). The flips' cycles start and end in one upright stance, so that
stance, held, is the one standing clip every flip can be entered from and landed in
with no pose to bridge. What holding does not model: the sway of a standing person
(the specialist's physics supplies some).
"""
from __future__ import annotations

import numpy as np

from .clip import Clip


def hold(clip: Clip, frame: int, seconds: float, name: str | None = None) -> Clip:
    """`clip`'s frame `frame` held for `seconds`, as a loop (no cycle offset), with the
    root where that frame has it, so the held pose joins the clip there exactly."""
    if not 0 <= frame < clip.num_frames:
        raise ValueError(f"clip {clip.name!r} has frames 0-{clip.num_frames - 1}, not {frame}")
    if not (np.isfinite(seconds) and seconds * clip.fps >= 2):
        raise ValueError(f"seconds {seconds!r}: a held pose needs at least 2 frames at {clip.fps:g} fps")
    count = int(round(seconds * clip.fps)) + 1        # a loop's last frame is the next cycle's first
    rep = lambda x: np.repeat(x[frame:frame + 1], count, axis=0).copy()   # noqa: E731
    out = Clip(name=name or f"{clip.name}_hold", fps=clip.fps, loop=True, joint_names=list(clip.joint_names),
               root_pos=rep(clip.root_pos), root_quat=rep(clip.root_quat), joint_pos=rep(clip.joint_pos),
               provenance={**clip.provenance, "held": {"from": clip.name, "frame": int(frame),
                                                       "seconds": float(seconds)}})
    return out.finalize()
