"""How each of Bob's links sits on the source bone that drives it, from the motion.

Bob's link L takes the source joint's global rotation G(t) times a constant
alignment: R_L(t) = C G(t) N_L, where N_L holds Bob's link axes written in the
source joint's own frame and C turns source axes into Bob's (`units`). A
joint's frame is whatever its rig chose: a T-pose rig has every frame along
the world axes at zero, a rig whose bones lie along local X has them turned
every which way. So N_L is built only from things the motion says in the
joint's own frame, which turn with the frame whatever the rig: directions to
other joints (G^T (p_k - p_j)), the world's up (G^T u) and other joints'
frames (G_j^T G_k). Re-expressing a take in another rig (any rest rotation per
joint, other channel orders, translation channels, other units or up axis)
then changes nothing downstream. What each link's N_L is made of:

- pelvis, torso: left from the hips' line (the torso: the shoulders'), both
  fixed in the joint's frame; up along the trunk's line (hips to head) over the
  take's most upright frames (that line within `upright_tolerance_deg` of its
  most upright): the take's own upright posture is the rest pose, as a rig's
  calibration T-pose is, and a take that leans throughout (a run-up to a dive)
  is measured along its lean, not against the vertical. A posture held all
  take long (a boxer's hunch) cannot be told from a rig's convention this way;
  it is lost, within the IK's reach of the positions.
- head: up along its bone (to the head's End Site, the top of the head), else
  with no neck bend from the torso on average; facing the way the torso faces,
  on average over the take. Nothing in a skeleton says where a head faces: a
  head held turned all take long is turned back to the chest's facing.
- thigh and shin, upper arm and forearm: the bone's direction, and the knee's
  (elbow's) hinge axis, found from the motion (`hinge_axis`): the normal of the
  plane the shin sweeps in the thigh's frame over the take, signed the way the
  bones flex. Bob's knee (elbow) hinge goes there, so his knee bends in the
  plane the source's does. It counts as found when the sweep is at least
  `hinge_min_range_deg` and `hinge_min_sweep` times the wobble out of the plane,
  and the axis stands 60 deg or more off the bone (a twist about the bone moves
  no shin, so MASS's kick's twisting standing knee still shows its hinge). A straight limb's
  twist is not fixed by joint positions; without a hinge, a leg's knee axis is
  taken square to the shin and the foot (the knee points over the toes), an
  arm's from the torso over the upright frames (no shoulder twist when
  standing).
- foot: up from the foot's frames in flat stance (ankle and toe both within
  `stance_height_m` of their lowest and slower than `stance_speed_m_s`): a foot
  flat on the floor in the source is flat in Bob; forward along the foot's bone
  (ankle to toe). Without stance the foot follows the shin, zero ankle on
  average. A foot's roll is not fixed by joint positions either: this is how.
- hand: along its bone, twisted as the forearm on average (Bob's wrist is fixed).

Each link records how it was resolved (`RestAlignment.resolved`), in the clip's
provenance. Within a frame, every joint still rotates as the source's does,
twist included (`R_L(t)` is the source's whole rotation): only the constant
N_L is settled here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from scipy.spatial.transform import Rotation

from bob_description.geometry import rest_link_positions

from .bvh import BvhMotion, BvhPose
from .cleaning import mean_rotation
from .skeletons import _BOB_PARENTS, SIDES, Mapping, MappingError, _path


@dataclass(frozen=True)
class RestRules:
    """The thresholds above (config/retarget.yaml, `rest`)."""
    upright_tolerance_deg: float = 5.0
    hinge_min_range_deg: float = 1.0
    hinge_min_sweep: float = 4.0
    stance_height_m: float = 0.03
    stance_speed_m_s: float = 0.3
    min_frames: int = 3


@dataclass
class RestAlignment:
    align: dict[str, np.ndarray]                  # Bob link -> O_L = C N_L (Bob axes), R_L = (C G C^T) O_L
    resolved: dict[str, str] = field(default_factory=dict)
    details: dict[str, dict] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"resolved": dict(self.resolved), "details": self.details}


# -- small geometry ---------------------------------------------------------------------
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal columns (a, b', a x b') with b' the part of b square to a."""
    a = _unit(a)
    b = _unit(b - a * np.dot(a, b))
    return np.stack([a, b, np.cross(a, b)], axis=1)


def _align(src_a, src_b, bob_a, bob_b) -> np.ndarray:
    """N taking Bob's (bob_a, bob_b) to the source's (src_a, src_b), a first."""
    return _frame(src_a, src_b) @ _frame(bob_a, bob_b).T


def _local(G: np.ndarray, v: np.ndarray) -> np.ndarray:
    """World vectors v ((T, 3) or (3,)) in the frames G (T, 3, 3): G^T v."""
    return np.einsum("tji,tj->ti", G, np.broadcast_to(v, G.shape[:-1]))


def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a to unit vector b."""
    a, b = _unit(a), _unit(b)
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.dot(a, b))
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    return Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix()


# -- Bob's side -----------------------------------------------------------------------------
def bob_rest_directions(spec) -> dict[str, np.ndarray]:
    """Bob's bone directions at zero angles (his link frames are the world's there)."""
    pos = rest_link_positions(spec)
    out = {}
    for side in SIDES:
        for part, child in (("thigh", "shin"), ("shin", "foot"), ("upper_arm", "forearm"), ("forearm", "hand")):
            d = pos[f"{side}_{child}"] - pos[f"{side}_{part}"]
            out[f"{side}_{part}"] = d / np.linalg.norm(d)
        hand = next(s for s in spec.link(f"{side}_hand").shapes if s.type == "capsule")
        d = np.asarray(hand.to) - np.asarray(hand.frm)
        out[f"{side}_hand"] = d / np.linalg.norm(d)
        out[f"{side}_foot"] = np.array([1.0, 0.0, 0.0])
    return out


def bob_flexion_axis(spec, side: str, hinge_link: str) -> np.ndarray:
    """Axis (link frame) about which Bob's one-hinge knee or elbow flexes (positive angles)."""
    h = spec.link(f"{side}_{hinge_link}").hinges[0]
    v = np.zeros(3)
    v["xyz".index(h.axis_name[-1])] = -1.0 if h.axis_name.startswith("-") else 1.0
    return v


# -- where bones end ------------------------------------------------------------------------
def end_points(motion: BvhMotion, mapping: Mapping, leg: float, pose: BvhPose) -> dict:
    """Link -> (joint index, offset in that joint's frame) of the point where the
    link's bone ends: a named end, the next mapped joint down, or the farthest
    point of the joint's subtree (3 levels); None when the bone has no length
    (MASS's left hand End Site is 0.0004 cm) or is longer than half a leg (its
    right one is 162 cm). Distances are the motion's (median over `pose`'s
    frames), not the zero pose's, so a rig's rest rotations do not matter."""
    P, G = pose.positions, pose.rotations
    tiny, huge = 0.02 * leg, 0.5 * leg

    def dist(j, k, off):
        return float(np.median(np.linalg.norm(P[:, k] + G[:, k] @ off - P[:, j], axis=1)))

    out = {}
    child = {"thigh": "shin", "shin": "foot", "upper_arm": "forearm", "forearm": "hand"}
    for link in mapping.links:
        j = motion.joint_index(mapping.links[link])
        spec_end = mapping.ends.get(link)
        side, _, part = link.partition("_")
        if spec_end:
            if spec_end.endswith("/end"):
                k = motion.joint_index(spec_end[:-4])
                es = motion.joints[k].end_site
                if es is None:
                    raise MappingError(f"mapping {mapping.name!r}: ends.{link} is {spec_end!r} but joint "
                                       f"{spec_end[:-4]!r} has no End Site")
                cand = (k, np.asarray(es))
            else:
                cand = (motion.joint_index(spec_end), np.zeros(3))
            out[link] = cand if tiny < dist(j, *cand) < huge else None
            continue
        if part in child and f"{side}_{child[part]}" in mapping.links:
            out[link] = (motion.joint_index(mapping.links[f"{side}_{child[part]}"]), np.zeros(3))
            continue
        best, best_d = None, tiny
        frontier = [(j, 0)]
        while frontier:
            k, depth = frontier.pop()
            es = motion.joints[k].end_site
            for cand in ([(k, np.zeros(3))] if k != j else []) + ([(k, np.asarray(es))] if es is not None else []):
                d = dist(j, *cand)
                if best_d < d < huge:
                    best, best_d = cand, d
            if depth < 3:
                # Helper joints (MASS's *_RIGMESH) are no bones.
                frontier.extend((c, depth + 1) for c in motion.children(k)
                                if "rigmesh" not in motion.joint_names[c].lower())
        out[link] = best
    return out


def end_positions(pose: BvhPose, end: tuple[int, np.ndarray]) -> np.ndarray:
    k, off = end
    return pose.positions[:, k] + pose.rotations[:, k] @ off


def local_bone(pose: BvhPose, j: int, end: tuple[int, np.ndarray]) -> np.ndarray:
    """The bone j -> end in j's own frame, mean over the frames (a mean of vectors
    turns with the frame; a per-component median would not)."""
    return _local(pose.rotations[:, j], end_positions(pose, end) - pose.positions[:, j]).mean(axis=0)


# -- frames that say something ---------------------------------------------------------------
def upright_frames(P: np.ndarray, idx: dict, u: np.ndarray, rules: RestRules):
    """The trunk line (hips -> head, else -> torso; unit, world, per frame), the
    frames where it stands within the tolerance of the take's most upright (at
    least `min_frames`), and that most upright tilt (deg)."""
    top = idx["head"] if "head" in idx else idx.get("torso")
    if top is None:
        return np.broadcast_to(u, P.shape[:1] + (3,)), np.ones(len(P), bool), float("nan")
    line = _unit(P[:, top] - 0.5 * (P[:, idx["left_thigh"]] + P[:, idx["right_thigh"]]))
    tilt = np.degrees(np.arccos(np.clip(line @ u, -1.0, 1.0)))
    best = float(tilt.min())
    sel = tilt <= best + rules.upright_tolerance_deg
    if sel.sum() < rules.min_frames:
        sel = np.zeros(len(P), bool)
        sel[np.argsort(tilt)[:rules.min_frames]] = True
    return line, sel, best


def stance_frames(ankle: np.ndarray, toe: np.ndarray, u: np.ndarray, scale: float, fps: float,
                  rules: RestRules) -> np.ndarray:
    """Frames where a foot stands flat: ankle and toe both low (each within the
    height of its own lowest over the take) and slow; positions in file units,
    `scale` metres per file unit."""
    ok = np.ones(len(ankle), bool)
    for p in (ankle, toe):
        h = scale * (p @ u)
        speed = scale * np.linalg.norm(np.gradient(p, axis=0), axis=1) * fps if len(p) > 1 else np.zeros(len(p))
        ok &= (h < np.percentile(h, 2) + rules.stance_height_m) & (speed < rules.stance_speed_m_s)
    return ok


# A bend no knee or elbow reaches by hyperextending: frames bent this far tell
# which way a hinge flexes.
FLEXED_DEG = 20.0


def hinge_axis(G_a: np.ndarray, child: np.ndarray, flex: np.ndarray) -> tuple[np.ndarray, Optional[bool], dict]:
    """The knee's (elbow's) hinge in the thigh's (upper arm's) frame, from the motion.

    The shin's direction (`child`, world, per frame) seen from the thigh's frame
    sweeps a plane for a hinge; its normal (least squares) is the hinge axis,
    the one about which Bob's knee puts his shin where the source's is. `flex`
    (thigh bone x shin bone, world, per frame) signs it: it turns the way the
    bones flex over the frames bent FLEXED_DEG or more. Returns the axis, whether
    it could be signed (False: never bent that far, e.g. a standing idle's
    knees), and its fit: the range swept in the plane and the wobble out of it
    (rms), in degrees."""
    d = _unit(_local(G_a, child))
    w, V = np.linalg.eigh(d.T @ d / len(d))
    k = V[:, 0]
    bent = np.linalg.norm(flex, axis=1) >= np.sin(np.radians(FLEXED_DEG))
    signed = bool(bent.sum() >= 3)
    if signed and np.sum(_local(G_a[bent], flex[bent]) @ k) < 0:
        k = -k
    inplane = _unit(d - np.outer(d @ k, k))
    m = _unit(inplane.mean(axis=0))
    theta = np.degrees(np.arctan2(np.cross(m, inplane) @ k, inplane @ m))
    return k, signed, {"hinge_range_deg": round(float(np.percentile(theta, 95) - np.percentile(theta, 5)), 2),
                       "hinge_wobble_deg": round(float(np.degrees(np.arcsin(np.sqrt(max(w[0], 0.0))))), 2),
                       "flexed_frames": int(bent.sum())}


# -- the alignment -------------------------------------------------------------------------
@dataclass
class _Take:
    """The take as rest_alignment reads it, and the alignments found so far (N)."""
    motion: BvhMotion
    pose: BvhPose
    idx: dict[str, int]                  # Bob link -> source joint
    ends: dict
    u: np.ndarray                        # world up, source axes
    scale: float                         # metres per file unit
    rules: RestRules
    N: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def P(self) -> np.ndarray:
        return self.pose.positions

    @property
    def G(self) -> np.ndarray:
        return self.pose.rotations

    def relative(self, a: str, b: str, frames=slice(None)) -> np.ndarray:
        """Mean rotation from b's frame to a's (G_a^T G_b) over `frames`."""
        G = self.G[frames]
        return mean_rotation(np.swapaxes(G[:, self.idx[a]], -1, -2) @ G[:, self.idx[b]])

    def bone(self, link: str) -> Optional[np.ndarray]:
        end = self.ends.get(link)
        return None if end is None else local_bone(self.pose, self.idx[link], end)

    def carry(self, link: str, parent: str, frames, bob: dict) -> np.ndarray:
        """N of `link` with its joint at the parent's orientation on average over
        `frames` (zero Bob angles there), then swung onto its own bone."""
        n = self.relative(link, parent, frames) @ self.N[parent]
        bone = self.bone(link)
        if bone is not None and link in bob:
            n = _swing(n @ bob[link], bone) @ n
        return n

    def side_line(self, link: str, left: str, right: str) -> Optional[np.ndarray]:
        """Left minus right point of two chains leaving `link`'s joint, in its frame:
        walked down both paths together to the first joints a tenth of a leg apart
        (CMU's clavicles start at one point, its hips under a zero-length joint)."""
        if left not in self.idx or right not in self.idx:
            return None
        j, P, G, idx = self.idx[link], self.P, self.G, self.idx
        leg = np.mean([np.linalg.norm(P[:, idx[f"{s}_shin"]] - P[:, idx[f"{s}_thigh"]], axis=1).mean()
                       + np.linalg.norm(P[:, idx[f"{s}_foot"]] - P[:, idx[f"{s}_shin"]], axis=1).mean()
                       for s in SIDES if f"{s}_foot" in idx] or
                      [2 * np.linalg.norm(P[:, idx[f"{s}_shin"]] - P[:, idx[f"{s}_thigh"]], axis=1).mean()
                       for s in SIDES])
        pl, pr = _path(self.motion, j, idx[left])[1:], _path(self.motion, j, idx[right])[1:]
        for a, b in zip(pl, pr):
            v = _local(G[:, j], P[:, a] - P[:, b]).mean(axis=0)
            if np.linalg.norm(v) > 0.1 * leg:
                return v
        return _local(G[:, j], P[:, self.idx[left]] - P[:, self.idx[right]]).mean(axis=0)


def rest_alignment(motion: BvhMotion, mapping: Mapping, pose: BvhPose, C: np.ndarray, scale: float,
                   ends: dict, spec, rules: Optional[RestRules] = None) -> RestAlignment:
    """O_L for every mapped link (see the module doc). `pose`: the motion's global
    pose over the take (source axes, file units), `scale`: metres per file unit."""
    take = _Take(motion, pose, {k: motion.joint_index(v) for k, v in mapping.links.items()}, ends,
                 C.T @ np.array([0.0, 0.0, 1.0]), scale, rules or RestRules())
    bob = bob_rest_directions(spec)
    out = RestAlignment(align={})
    line, upright, tilt = upright_frames(take.P, take.idx, take.u, take.rules)
    _trunk(take, line, upright, {"frames": int(upright.sum()), "most_upright_tilt_deg": round(tilt, 1)}, out)
    _limbs(take, upright, bob, spec, out)
    _feet_and_hands(take, bob, out)
    # Whatever is left (a mapping that names an arm without its forearm): its parent's, carried.
    for link in mapping.links:
        if link not in take.N:
            parent = _BOB_PARENTS[link]
            while parent not in take.N:
                parent = _BOB_PARENTS[parent]
            take.N[link] = take.carry(link, parent, upright, bob)
            out.resolved[link] = f"no twist from the {parent} when upright"
    out.align = {link: C @ n for link, n in take.N.items()}
    return out


def _trunk(take: _Take, line: np.ndarray, upright: np.ndarray, detail: dict, out: RestAlignment) -> None:
    """Pelvis and torso: the side line fixed in the joint, up along the trunk line
    over the upright frames; the head: up its bone, facing as the torso on average."""
    X, Y, Z = np.eye(3)
    G, N = take.G, take.N
    for link, (left, right) in (("pelvis", ("left_thigh", "right_thigh")),
                                ("torso", ("left_upper_arm", "right_upper_arm"))):
        if link not in take.idx:
            continue
        sides, how = take.side_line(link, left, right), "side line"
        if sides is None:                        # no arms: the pelvis's side line, carried over
            sides, how = take.relative(link, "pelvis", upright) @ N["pelvis"][:, 1], "pelvis's side line"
        up_local = _local(G[upright, take.idx[link]], line[upright]).mean(axis=0)
        N[link] = _align(sides, up_local, Y, Z)
        out.resolved[link] = f"{how}; up along the hips-head line over the {detail['frames']} most upright frames"
        out.details[link] = dict(detail)
    if "head" in take.idx:
        j = take.idx["head"]
        parent = "torso" if "torso" in N else "pelvis"
        up_local = take.bone("head")
        if up_local is not None:
            how = "up along its bone (to the top of the head)"
        else:
            up_local = take.relative("head", parent) @ N[parent][:, 2]
            how = f"no bone: no neck bend from the {parent} on average"
        face = _local(G[:, j], G[:, take.idx[parent]] @ N[parent][:, 0]).mean(axis=0)
        N["head"] = _align(up_local, face, Z, X)
        out.resolved["head"] = f"{how}, facing as the {parent} on average over the take"


def _limbs(take: _Take, upright: np.ndarray, bob: dict, spec, out: RestAlignment) -> None:
    """Thigh and shin, upper arm and forearm: along the bone, the hinge on the
    source's knee (elbow) axis; without one, a knee points over its toes and an
    arm hangs untwisted from the torso."""
    P, G, N, idx, rules = take.P, take.G, take.N, take.idx, take.rules
    for s in SIDES:
        for a, b, c, hinge in (("thigh", "shin", "foot", "shin"), ("upper_arm", "forearm", "hand", "forearm")):
            la, lb, lc = f"{s}_{a}", f"{s}_{b}", f"{s}_{c}"
            if la not in idx or lb not in idx or take.ends.get(la) is None:
                continue
            ja, jb = idx[la], idx[lb]
            bob_axis = bob_flexion_axis(spec, s, hinge)
            e_a, e_b = take.bone(la), take.bone(lb)
            joint = "knee" if a == "thigh" else "elbow"
            L_mean = take.relative(la, lb)
            if a == "thigh" and take.ends.get(lc) and e_b is not None:
                toe = _local(G[:, jb], end_positions(take.pose, take.ends[lc]) - P[:, idx[lc]]).mean(axis=0)
                k_fallback, fallback = L_mean @ np.cross(toe, e_b), "knee axis square to the shin and the foot"
            else:
                parent = "torso" if "torso" in N else "pelvis"
                k_fallback = take.carry(la, parent, upright, bob) @ bob_axis
                fallback = f"no twist from the {parent} when upright"
            k_a, fit, how = k_fallback, {}, f"no {joint} hinge in the take: {fallback}"
            if lc in idx:
                flex = np.cross(_unit(P[:, jb] - P[:, ja]), _unit(P[:, idx[lc]] - P[:, jb]))
                k, signed, fit = hinge_axis(G[:, ja], P[:, idx[lc]] - P[:, jb], flex)
                fit["hinge_to_bone_deg"] = round(float(np.degrees(np.arccos(min(1.0, abs(_unit(e_a) @ k))))), 1)
                sweep = max(rules.hinge_min_range_deg, rules.hinge_min_sweep * fit["hinge_wobble_deg"])
                if fit["hinge_range_deg"] >= sweep and fit["hinge_to_bone_deg"] >= 60.0:
                    if signed:
                        k_a, how = k, f"{joint} hinge axis over the take"
                    else:
                        k_a = k if k @ k_fallback >= 0 else -k
                        how = f"{joint} hinge axis over the take, never bent {FLEXED_DEG:.0f} deg: flexing as {fallback}"
            N[la] = _align(e_a, k_a, bob[la], bob_axis)
            N[lb] = _align(e_b, L_mean.T @ k_a, bob[lb], bob_axis) if e_b is not None else L_mean.T @ N[la]
            for link in (la, lb):
                out.resolved[link] = how
                out.details[link] = dict(fit)


def _feet_and_hands(take: _Take, bob: dict, out: RestAlignment) -> None:
    """Feet flat where they stand flat (else following the shin); hands along
    their bone, twisted as the forearm on average."""
    X, _, Z = np.eye(3)
    N, idx = take.N, take.idx
    for s in SIDES:
        lf, ls = f"{s}_foot", f"{s}_shin"
        if lf in idx and ls in N:
            j, end = idx[lf], take.ends.get(lf)
            stance = stance_frames(take.P[:, j], end_positions(take.pose, end), take.u, take.scale,
                                   take.motion.fps, take.rules) if end else np.zeros(len(take.P), bool)
            ankle = take.relative(lf, ls)
            if stance.sum() >= take.rules.min_frames:
                up_local = _local(take.G[stance, j], take.u).mean(axis=0)
                out.resolved[lf] = f"flat on the floor over {int(stance.sum())} stance frames"
            else:
                up_local = ankle @ N[ls][:, 2]
                out.resolved[lf] = "no flat stance: follows the shin (zero ankle on average)"
            bone = take.bone(lf)
            N[lf] = _align(up_local, bone if bone is not None else ankle @ N[ls][:, 0], Z, X)
            out.details[lf] = {"stance_frames": int(stance.sum())}
        lh, lfa = f"{s}_hand", f"{s}_forearm"
        if lh in idx and lfa in N:
            N[lh] = take.carry(lh, lfa, slice(None), bob)
            out.resolved[lh] = ("along its bone, " if take.ends.get(lh) else "no bone: ") + \
                "twisted as the forearm on average"
