"""Where and when a placed reference motion strikes. ROS-free.

The strike frame is the training task's (bob_sim.envs.strike): the frame of the
cycle where the striking limb moves fastest. Knowing it, the skill manager can
start a one-shot strike skill before its strike, and a script can put a target
where the reference's limb will pass (what a clip-tracking stand-in can hit).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..envs.reference import ReferenceTrack
from .placement import Placement


def strike_frame(track: ReferenceTrack, body: int) -> int:
    """The frame of the cycle where body `body` (canonical index) moves fastest."""
    speed = np.linalg.norm(np.diff(track.body_pos[:, body], axis=0), axis=1)
    return int(np.argmax(speed[:track.num_frames]))


def next_strike_cycle(track: ReferenceTrack, placement: Placement, body: int, now: float,
                      lead: float = 0.0) -> Optional[tuple[float, int]]:
    """(simulation time, cycle of the clip) of the reference's next strike at least
    `lead` s after `now`; None when a one-shot clip has no strike left."""
    k = strike_frame(track, body)
    frame = int(np.ceil((placement.clip_time_at(now + lead) - 1e-9) / track.dt))
    if track.loop:
        cycle = max(int(np.ceil((frame - k) / track.num_frames)), 0)
    elif frame > k:
        return None
    else:
        cycle = 0
    absolute = k + cycle * track.num_frames
    return placement.start + (absolute * track.dt - placement.clip_time), cycle


def next_strike(track: ReferenceTrack, placement: Placement, body: int, now: float,
                lead: float = 0.0) -> Optional[tuple[float, np.ndarray]]:
    """(simulation time, world position) of the limb at the reference's next strike at
    least `lead` s after `now`; None when a one-shot clip has no strike left."""
    found = next_strike_cycle(track, placement, body, now, lead)
    if found is None:
        return None
    when, cycle = found
    local = track.body_pos[strike_frame(track, body), body] + cycle * track.cycle_offset
    return when, placement.point_to_world(local)


def drift(track: ReferenceTrack, placement: Placement, now: float, root_pos) -> np.ndarray:
    """How far (horizontally, world frame) Bob's pelvis is from the placed reference's at
    `now`. A trained policy's path drifts from its clip's (a kick's by most of a metre
    within seconds of a switch; only the imitation's root term pulls it back), and its
    targets were drawn around *Bob* in training: a target on the reference's path moved
    by this is where training would have put it. A carried stand-in's is about zero."""
    frame = int(round(placement.clip_time_at(now) / track.dt))
    i, _ = track.index(np.array([frame]))
    ref = placement.point_to_world(track.root_pos[i[0]] + track.offset(np.array([frame]))[0])
    out = np.asarray(root_pos, float) - ref
    out[2] = 0.0
    return out
