"""The source file's axes and units, from its rest pose.

BVH says nothing about which way is up or what a unit is. Both are read off the
rest pose (the skeleton at zero channels, from its OFFSETs) once the mapping has
named the joints: up is the axis from the feet to the head, left the axis from
the right hip to the left one, forward = left x up (Bob's X = Y x Z). A mapping
may state any of them; stated values win and are checked against the skeleton.

Units do not change the retargeting: everything is scaled by the ratio of Bob's
leg to the source's leg, both in their own units. They are detected (the unit
that gives the source an adult leg, hip to ankle 0.65-1.05 m) only to report the
source in metres and to convert its floor and speeds for contact detection.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .bvh import BvhMotion
from .skeletons import SIDES, UNIT_NAMES, Mapping, MappingError

# Hip to ankle of adults (5th female to 95th male percentile, roughly).
ADULT_LEG_M = (0.65, 1.05)
TYPICAL_LEG_M = 0.85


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


def leg_length(motion: BvhMotion, mapping: Mapping, rest: Optional[np.ndarray] = None) -> float:
    rest = motion.rest_pose_positions() if rest is None else rest
    out = []
    for s in SIDES:
        if f"{s}_foot" not in mapping.links:
            continue
        hip, knee, ankle = (motion.joint_index(mapping.links[f"{s}_{p}"]) for p in ("thigh", "shin", "foot"))
        out.append(np.linalg.norm(rest[knee] - rest[hip]) + np.linalg.norm(rest[ankle] - rest[knee]))
    if not out:
        raise MappingError("a leg length needs thigh, shin and foot mapped on at least one side")
    return float(np.mean(out))


def detect_frame(motion: BvhMotion, mapping: Mapping) -> SourceFrame:
    rest = motion.rest_pose_positions()
    idx = {k: motion.joint_index(v) for k, v in mapping.links.items()}
    feet = np.mean([rest[idx[f"{s}_foot"]] for s in SIDES if f"{s}_foot" in idx] or
                   [rest[idx[f"{s}_shin"]] for s in SIDES], axis=0)
    top = rest[idx["head"]] if "head" in idx else rest[idx.get("torso", idx["pelvis"])]
    up_vec = top - feet
    left_vec = rest[idx["left_thigh"]] - rest[idx["right_thigh"]]
    if np.linalg.norm(left_vec) < 1e-9:        # hips at one point: use the knees
        left_vec = rest[idx["left_shin"]] - rest[idx["right_shin"]]
    up = mapping.up if mapping.up != "auto" else _snap(up_vec)
    if mapping.forward != "auto":
        forward = mapping.forward
        if forward.lstrip("-") == up.lstrip("-"):
            raise MappingError(f"mapping {mapping.name!r}: forward {forward} and up {up} are the same axis")
        left_axis = np.cross(_axis_vec(up), _axis_vec(forward))
    else:
        left_name = _snap(left_vec, exclude=_axis_vec(up))
        left_axis = _axis_vec(left_name)
        forward = _snap(np.cross(left_axis, _axis_vec(up)))
    C = np.stack([_axis_vec(forward), left_axis, _axis_vec(up)])
    # The skeleton must agree: head above the feet, left hip on the left.
    if (C @ up_vec)[2] <= 0:
        raise MappingError(f"{motion.source}: up axis {up} puts the head below the feet")
    if (C @ left_vec)[1] <= 0:
        raise MappingError(f"{motion.source}: with up {up} and forward {forward} the left hip is on the "
                           f"right; left and right are swapped in the mapping or the axes are wrong")
    leg = leg_length(motion, mapping, rest)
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

