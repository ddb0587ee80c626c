"""The source file's axes and units, from the animated skeleton over the take.

BVH says nothing about which way is up or what a unit is, and a file's zero
pose (every channel 0) need not be a T-pose: a rig whose bones lie along their
parent's local X axis stands as a straight line at zero. So nothing here looks
at the zero pose; everything is read off the motion, once the mapping has named
the joints:

- up: the axis from the feet to the head, on average over the take (a
  backflip's or a cartwheel's upside-down frames are outvoted by the rest);
- forward: the way the character faces at the start of the take (left hip
  minus right hip, crossed with up; the first frame whose hips are within 45
  deg of level), snapped to the file's nearest axis, so Bob's clip starts
  facing his +X. left = up x forward (Bob's Y = Z x X);
- a check that left and right are not swapped: knees flex backward, so the
  knee's flexion axis (thigh bone x shin bone) points to the character's left
  on average; with the sides swapped it points right;
- units: the unit that gives the source an adult leg (hip to ankle, 0.65-1.05
  m), from bone lengths as the motion has them (translation channels where a
  joint has them, else OFFSETs).

A mapping may state `up`, `forward` and `units`; stated values win (up is
checked against the head-over-feet direction). Units do not change the
retargeting: everything is scaled by the ratio of Bob's leg to the source's,
both in their own units; they are reported, in metres, in the clip's provenance.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .bvh import BvhMotion, BvhPose
from .skeletons import SIDES, UNIT_NAMES, Mapping, MappingError

# Hip to ankle of adults (5th female to 95th male percentile, roughly).
ADULT_LEG_M = (0.65, 1.05)
TYPICAL_LEG_M = 0.85
# Below this mean cosine between the feet->head line and the up axis, up is too
# ambiguous to detect (a take spent mostly on the hands or lying down).
MIN_UP_AGREEMENT = 0.25


@dataclass(frozen=True)
class SourceFrame:
    C: np.ndarray                 # (3, 3) source vectors -> Bob's axes (rows: forward, left, up)
    up: str                       # source axis names, e.g. "y", "-y"
    forward: str
    metres_per_unit: float        # best estimate (detected or stated)
    units: str                    # name of the unit, or "unknown (assumed adult)"
    units_detected: bool
    leg_length: float             # source hip->knee->ankle, file units (mean of both legs)

    def to_dict(self) -> dict:
        return {"up": self.up, "forward": self.forward, "units": self.units,
                "metres_per_unit": round(self.metres_per_unit, 6), "units_detected": self.units_detected,
                "leg_length_units": round(self.leg_length, 4),
                "leg_length_m": round(self.leg_length * self.metres_per_unit, 4)}


def _axis_vec(name: str) -> np.ndarray:
    v = np.zeros(3)
    v["xyz".index(name[-1])] = -1.0 if name.startswith("-") else 1.0
    return v


def _snap(v: np.ndarray, exclude: Optional[np.ndarray] = None) -> str:
    """The signed coordinate axis closest to v (optionally not along `exclude`)."""
    a = v.copy()
    if exclude is not None:
        a[np.argmax(np.abs(exclude))] = 0.0
    k = int(np.argmax(np.abs(a)))
    return ("-" if a[k] < 0 else "") + "xyz"[k]


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def leg_length(motion: BvhMotion, mapping: Mapping) -> float:
    """Mean hip->knee->ankle length of the mapped legs, file units, from the bone
    lengths the motion has (translation channels replace OFFSETs)."""
    lengths = motion.bone_lengths()
    out = []
    for s in SIDES:
        if f"{s}_foot" not in mapping.links:
            continue
        hip, knee, ankle = (motion.joint_index(mapping.links[f"{s}_{p}"]) for p in ("thigh", "shin", "foot"))
        out.append(_chain_length(motion, lengths, hip, knee) + _chain_length(motion, lengths, knee, ankle))
    if not out:
        raise MappingError("a leg length needs thigh, shin and foot mapped on at least one side")
    return float(np.mean(out))


def _chain_length(motion: BvhMotion, lengths: np.ndarray, top: int, bottom: int) -> float:
    """Length of the straight line top -> bottom when the joints between add no
    bend: the sum of bone lengths along the path (CMU's hip sits under a
    zero-length LHipJoint; a knee is one bone below its hip)."""
    total, j = 0.0, bottom
    while j != top:
        if j < 0:
            raise MappingError(f"joint {motion.joint_names[bottom]!r} is not below {motion.joint_names[top]!r}")
        total += float(lengths[j])
        j = int(motion.parents[j])
    return total


def detect_frame(motion: BvhMotion, mapping: Mapping, pose: Optional[BvhPose] = None) -> SourceFrame:
    """Up, forward and units of the source, from its animated skeleton (see the module doc)."""
    P = (pose or motion.forward_kinematics()).positions
    idx = {k: motion.joint_index(v) for k, v in mapping.links.items()}
    low = [idx[f"{s}_foot"] for s in SIDES if f"{s}_foot" in idx] or [idx[f"{s}_shin"] for s in SIDES]
    feet = P[:, low].mean(axis=1)
    top = P[:, idx["head"] if "head" in idx else idx.get("torso", idx["pelvis"])]
    up_vec = _unit_rows(top - feet).mean(axis=0)
    left_vec = P[:, idx["left_thigh"]] - P[:, idx["right_thigh"]]
    if np.linalg.norm(left_vec, axis=1).max() < 1e-9:        # hips at one point: use the knees
        left_vec = P[:, idx["left_shin"]] - P[:, idx["right_shin"]]
    if mapping.up != "auto":
        up = mapping.up
    else:
        up = _snap(up_vec)
        if abs(up_vec @ _axis_vec(up)) < MIN_UP_AGREEMENT:
            raise MappingError(f"{motion.source}: cannot tell which way is up (the head is over the feet "
                               f"{abs(up_vec @ _axis_vec(up)):.2f} of the time along the best axis {up}); "
                               f"state up: in a mapping file")
    u = _axis_vec(up)
    if up_vec @ u <= 0:
        raise MappingError(f"{motion.source}: up axis {up} puts the head below the feet over the take")
    if mapping.forward != "auto":
        forward = mapping.forward
        if forward.lstrip("-") == up.lstrip("-"):
            raise MappingError(f"mapping {mapping.name!r}: forward {forward} and up {up} are the same axis")
    else:
        level = np.abs(_unit_rows(left_vec) @ u) < np.sin(np.radians(45.0))
        t0 = int(np.argmax(level)) if level.any() else 0
        forward = _snap(np.cross(left_vec[t0], u), exclude=u)
    left_axis = np.cross(u, _axis_vec(forward))
    C = np.stack([_axis_vec(forward), left_axis, u])
    _check_sides(motion, idx, P)
    leg = leg_length(motion, mapping)
    if mapping.units != "auto":
        mpu = float(UNIT_NAMES.get(mapping.units, mapping.units))
        name = mapping.units if isinstance(mapping.units, str) else f"{mpu} m"
        detected = False
    else:
        fits = {n: leg * m for n, m in UNIT_NAMES.items() if ADULT_LEG_M[0] <= leg * m <= ADULT_LEG_M[1]}
        if fits:
            name = min(fits, key=lambda n: abs(np.log(fits[n] / TYPICAL_LEG_M)))
            mpu, detected = UNIT_NAMES[name], True
        else:
            mpu, name, detected = TYPICAL_LEG_M / leg, "unknown (assumed adult leg of 0.85 m)", False
    return SourceFrame(C=C, up=up, forward=forward, metres_per_unit=mpu, units=name,
                       units_detected=detected, leg_length=leg)


def _check_sides(motion: BvhMotion, idx: dict, P: np.ndarray) -> None:
    """Knees flex backward: over the frames a knee is bent 30 deg or more (no knee
    hyperextends that far), its flexion axis points to the character's left."""
    left = _unit_rows(P[:, idx["left_thigh"]] - P[:, idx["right_thigh"]])
    votes = []
    for s in SIDES:
        if f"{s}_foot" not in idx:
            continue
        a = P[:, idx[f"{s}_shin"]] - P[:, idx[f"{s}_thigh"]]
        b = P[:, idx[f"{s}_foot"]] - P[:, idx[f"{s}_shin"]]
        flex = np.cross(_unit_rows(a), _unit_rows(b))                # |flex| = sin(knee bend)
        bent = np.linalg.norm(flex, axis=1) > np.sin(np.radians(30.0))
        votes.extend(np.sum(flex[bent] * left[bent], axis=1) / np.linalg.norm(flex[bent], axis=1))
    if len(votes) >= 3 and np.mean(votes) < 0:
        raise MappingError(f"{motion.source}: the knees bend forward of the hips (bent knees' flexion axis "
                           f"{np.mean(votes):+.2f} toward the left): left and right are swapped in the mapping, or "
                           f"the legs are turned backward in the data")
