"""BVH motion capture -> a clean Bob clip.

    >>> result = retarget_bvh("cmu_walk_02_01.bvh")
    >>> result.clip.save("walk.clip.npz"); print(result.clip.quality["summary"])

Stages (each its own module):
1. read (`bvh`), pick or recognize the skeleton mapping (`skeletons`);
2. clean (`cleaning`): drop an added T-pose frame, repair single-frame glitches;
3. read the file's axes and units off the animated skeleton (`units`) and how
   each of Bob's links sits on its source bone (`rest`), both from the motion,
   never from the zero pose (which need not be a T-pose);
4. sample the source at the clip rate: global rotations and joint positions of
   the mapped joints, in Bob's axes (rotations as quaternions, normalised lerp
   between neighbouring capture frames);
5. rotation transfer: Bob's link L gets the source bone's global rotation times
   the rest alignment O_L (`rest`). Whole rotations carry over, so twist is kept
   and knees bend the way the source's do. Local rotations are decomposed into
   Bob's hinges (`joints.decompose`);
6. targets for the IK: those rotations, the root path scaled by the ratio of leg
   lengths, knees/ankles placed from Bob's own hips and elbows/wrists from his
   own shoulders with the source's limb vectors scaled per chain (so they are
   reachable), the floor found under the transfer, and stance (`contacts`):
   sole edges that are down and slow get pinned on the floor;
7. IK (`ik`): all frames at once, within Bob's joint limits, above the floor;
   frames where a 3-hinge joint flipped branch are re-solved from their
   neighbour; any penetration left lifts the root;
8. a clip (`clip.Clip`: velocities, body poses and contacts by MuJoCo FK) with
   provenance, the quality report (`quality`) and the quality gate's verdict
   on it (`gate`: the report's numbers against config thresholds).
"""
from __future__ import annotations

import copy
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Union

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from bob_description.geometry import rest_link_positions
from bob_description.model import load_bob
from bob_description.paths import share_path

from ..clip import Clip, ClipError, file_sha256
from ..joints import actuated_links, clamp_to_limits, decompose, flip_frames
from . import contacts as contacts_mod
from .bvh import BvhError, BvhMotion, BvhPose, read_bvh
from .cleaning import clean
from .gate import verdict
from .ik import BobIK, OrientTask, PointTask, Pose, Problem, matrix_to_quat
from .quality import quality_report
from .rest import RestRules, end_points, end_positions, local_bone, rest_alignment
from .skeletons import SIDES, Mapping, MappingError, resolve_mapping
from .units import SourceFrame, detect_frame, leg_length

RETARGETER_VERSION = "2"


class RetargetError(ValueError):
    """Bad input or a skeleton that cannot be retargeted; the message names the line or joint."""


# -- options ----------------------------------------------------------------------------
def default_options_path() -> Path:
    return share_path("bob_retarget", "config", "retarget.yaml", source_root=Path(__file__).resolve().parent.parent.parent)


def load_options(path: Optional[Path] = None, overrides: Optional[dict] = None) -> dict:
    """The options table (config/retarget.yaml) with dotted overrides {"ik.iterations": 12}."""
    opts = yaml.safe_load(Path(path or default_options_path()).read_text())
    for key, value in (overrides or {}).items():
        node = opts
        parts = key.split(".")
        for p in parts[:-1]:
            if p not in node or not isinstance(node[p], dict):
                raise RetargetError(f"unknown option {key!r}")
            node = node[p]
        if parts[-1] not in node:
            raise RetargetError(f"unknown option {key!r}")
        node[parts[-1]] = value
    return opts


# -- source sampling ----------------------------------------------------------------------
@dataclass
class SourceSamples:
    """The mapped joints of the source at the clip's frame times, in Bob's axes, file units."""
    joints: dict[str, int]            # Bob link -> column in rot/pos
    rot: np.ndarray                   # (N, K, 3, 3) global rotations
    pos: np.ndarray                   # (N, K, 3) joint positions
    end_pos: np.ndarray               # (N, K, 3) where each link's bone ends (for plots)
    times: np.ndarray                 # (N,) s


def sample_source(motion: BvhMotion, mapping: Mapping, frame: SourceFrame, fps: float,
                  pose: BvhPose, ends: dict) -> SourceSamples:
    """The mapped joints at the clip's frame times, from the motion's global `pose`."""
    links = list(mapping.links)
    cols = [motion.joint_index(mapping.links[k]) for k in links]
    C = frame.C
    n_src = motion.num_frames
    duration = (n_src - 1) / motion.fps
    # + 1% of a frame: 'Frame Time: 0.0333333' is 30 fps, not one frame short.
    n_out = int(np.floor(duration * fps + 0.01)) + 1
    times = np.arange(n_out) / fps
    x = np.minimum(times * motion.fps, n_src - 1)
    i0 = np.minimum(np.floor(x).astype(int), max(n_src - 2, 0))
    i1 = np.minimum(i0 + 1, n_src - 1)
    a = (x - i0)[:, None]
    # Positions: linear. Rotations: normalised lerp of neighbouring capture frames
    # (at 60-120 fps they are a few degrees apart, where nlerp equals slerp).
    pos = pose.positions[:, cols]
    pos = (1 - a[..., None]) * pos[i0] + a[..., None] * pos[i1]
    q = Rotation.from_matrix(pose.rotations[:, cols].reshape(-1, 3, 3)).as_quat().reshape(n_src, len(cols), 4)
    q0, q1 = q[i0], q[i1]
    q1 = np.where(np.sum(q0 * q1, -1, keepdims=True) < 0, -q1, q1)
    qm = (1 - a[..., None]) * q0 + a[..., None] * q1
    rot = Rotation.from_quat(qm.reshape(-1, 4)).as_matrix().reshape(n_out, len(cols), 3, 3)
    end_pos = np.empty_like(pos)
    for c, link in enumerate(links):
        if ends.get(link) is None:
            end_pos[:, c] = pos[:, c]
            continue
        ep = end_positions(pose, ends[link])
        end_pos[:, c] = (1 - a) * ep[i0] + a * ep[i1]
    rot = C @ rot @ C.T
    return SourceSamples(joints={k: c for c, k in enumerate(links)}, rot=rot, pos=pos @ C.T,
                         end_pos=end_pos @ C.T, times=times)


# -- the pipeline -----------------------------------------------------------------------------
@dataclass
class RetargetResult:
    clip: Clip
    report: dict
    source: SourceSamples
    targets: dict = field(default_factory=dict)      # name -> (N, 3) world targets after the floor shift
    timings: dict = field(default_factory=dict)


def _link_rotations(src: SourceSamples, align: dict, mapping: Mapping, n: int) -> dict[str, np.ndarray]:
    """World rotation target of every Bob link, estimating the ones the source lacks."""
    R = {link: src.rot[:, c] @ align[link] for link, c in src.joints.items()}
    R.setdefault("torso", R["pelvis"])
    R.setdefault("head", R["torso"])
    for s in SIDES:
        R.setdefault(f"{s}_foot", R[f"{s}_shin"])
        R.setdefault(f"{s}_upper_arm", R["torso"])
        R.setdefault(f"{s}_forearm", R[f"{s}_upper_arm"])
        R.setdefault(f"{s}_hand", R[f"{s}_forearm"])
    return R


def _decompose_pose(R: dict, spec) -> np.ndarray:
    parents = {link.name: link.parent for link in spec.links}
    tracks = []
    for link in actuated_links(spec):
        local = np.swapaxes(R[parents[link.name]], -1, -2) @ R[link.name]
        tracks.append(decompose(link, local))
    return np.concatenate(tracks, axis=1)


def _chain_scale(src: SourceSamples, spec, parts: tuple[str, str]) -> Optional[float]:
    pos0 = rest_link_positions(spec)
    ratios = []
    for s in SIDES:
        a, b, c = (f"{s}_{parts[0]}", f"{s}_{parts[1]}", {"thigh": f"{s}_foot", "upper_arm": f"{s}_hand"}[parts[0]])
        if not all(k in src.joints for k in (a, b, c)):
            continue
        p = src.pos[0]
        # Bone lengths are constant in a BVH; frame 0 is as good as any.
        src_len = np.linalg.norm(p[src.joints[b]] - p[src.joints[a]]) + np.linalg.norm(p[src.joints[c]] - p[src.joints[b]])
        bob_len = np.linalg.norm(pos0[b] - pos0[a]) + np.linalg.norm(pos0[c] - pos0[b])
        ratios.append(bob_len / src_len)
    return float(np.mean(ratios)) if ratios else None


def retarget_motion(motion: BvhMotion, mapping: Union[None, str, Path, Mapping] = None,
                    options: Optional[dict] = None, name: Optional[str] = None,
                    source_path: Optional[Path] = None,
                    progress: Optional[Callable[[str], None]] = None) -> RetargetResult:
    opts = copy.deepcopy(options) if options is not None else load_options()
    say = progress or (lambda msg: None)
    timings, t0 = {}, time.perf_counter()

    def lap(key):
        nonlocal t0
        now = time.perf_counter()
        timings[key] = round(now - t0, 4)
        t0 = now

    model, layout, spec = load_bob()
    file_frames = motion.num_frames
    mapping = resolve_mapping(motion, mapping)
    mapped_joints = [motion.joint_index(j) for j in mapping.links.values()]
    # Where bones end (a foot's toe, a hand's finger tip), from a sample of the take;
    # the cleaning's half-turn flips are about those bones.
    sample = motion.forward_kinematics(frames=np.unique(np.linspace(0, motion.num_frames - 1, 120).astype(int)))
    ends = end_points(motion, mapping, leg_length(motion, mapping), sample)
    twist_axes = {motion.joint_index(mapping.links[link]): local_bone(sample, motion.joint_index(mapping.links[link]), end)
                  for link, end in ends.items() if link.endswith(("_foot", "_hand")) and end is not None}
    motion, cleaning = clean(motion, tpose=mapping.tpose_frame, joints=mapped_joints, twist_axes=twist_axes,
                             glitches=bool(opts["clean"]["glitches"]), min_deg=float(opts["clean"]["glitch_min_deg"]))
    if motion.num_frames < 2:
        raise RetargetError(f"{motion.source}: needs at least 2 motion frames, has {motion.num_frames}")
    pose = motion.forward_kinematics()
    frame = detect_frame(motion, mapping, pose)
    say(f"mapping {mapping.name}, up {frame.up}, forward {frame.forward}, units {frame.units}; "
        f"T-pose {'dropped' if cleaning.tpose_dropped else 'none'}, {len(cleaning.glitches)} glitches repaired")
    lap("read_clean")

    fps = float(opts["fps"])
    src = sample_source(motion, mapping, frame, fps, pose, ends)
    n = len(src.times)
    if n < 2:
        raise RetargetError(f"{motion.source}: {motion.duration:.3f} s of motion is under two frames at {fps} fps")
    s_leg = _chain_scale(src, spec, ("thigh", "shin"))
    s_arm = _chain_scale(src, spec, ("upper_arm", "forearm")) or s_leg
    if s_leg is None:
        raise RetargetError(f"mapping {mapping.name!r}: no leg with thigh, shin and foot mapped")
    rest = rest_alignment(motion, mapping, pose, frame.C, s_leg, ends, spec, RestRules(**opts["rest"]))
    R = _link_rotations(src, rest.align, mapping, n)
    J = src.joints
    pos0 = rest_link_positions(spec)
    hip_off = {s: pos0[f"{s}_thigh"] - pos0["pelvis"] for s in SIDES}
    chest_off = pos0["torso"] - pos0["pelvis"]
    shoulder_off = {s: pos0[f"{s}_upper_arm"] - pos0["torso"] for s in SIDES}
    # Root: Bob's pelvis origin is the midpoint of his hips; so is the source's.
    root = s_leg * 0.5 * (src.pos[:, J["left_thigh"]] + src.pos[:, J["right_thigh"]])
    Rp, Rt = R["pelvis"], R["torso"]
    targets = {"pelvis": root}
    for s in SIDES:
        hip = root + Rp @ hip_off[s]
        for part, key in (("shin", "knee"), ("foot", "ankle")):
            if f"{s}_{part}" in J:
                targets[f"{s}_{key}"] = hip + s_leg * (src.pos[:, J[f"{s}_{part}"]] - src.pos[:, J[f"{s}_thigh"]])
        if f"{s}_upper_arm" in J:
            shoulder = root + Rp @ chest_off + Rt @ shoulder_off[s]
            for part, key in (("forearm", "elbow"), ("hand", "wrist")):
                if f"{s}_{part}" in J:
                    targets[f"{s}_{key}"] = shoulder + s_arm * (src.pos[:, J[f"{s}_{part}"]] - src.pos[:, J[f"{s}_upper_arm"]])

    # Rotation transfer: the IK's start and prior.
    q_transfer = _decompose_pose(R, spec)
    _, requested_excess = clamp_to_limits(spec, q_transfer)
    init = Pose(root_pos=root.copy(), root_quat=matrix_to_quat(Rp), joint_pos=np.clip(q_transfer, *layout.joint_range.T))
    ik = BobIK(model, layout, spec)
    kin = ik.kinematics(init)
    floor = estimate_floor(ik, kin, float(opts["floor"]["percentile"]))
    for k in targets:
        targets[k] = targets[k] - np.array([0.0, 0.0, floor])
    init.root_pos[:, 2] -= floor
    kin.low[..., 2] -= floor
    kin.xpos[..., 2] -= floor
    lap("transfer")

    # Stance from the transfer: sole edges down and slow.
    rules = contacts_mod.ContactRules(**opts["contacts"])
    corners = {s: contacts_mod.sole_corners(spec, s) for s in SIDES}
    corner_pos = np.stack([ik.points(kin, f"{s}_foot", c) for s in SIDES for c in corners[s]], axis=1)  # (N, 8, 3)
    edge_centres = corner_pos.reshape(n, 4, 2, 3).mean(axis=2)                             # (N, 4, 3)
    edge_contact = contacts_mod.detect(edge_centres, fps, rules)                           # (N, 4)
    corner_contact = np.repeat(edge_contact, 2, axis=1)                                    # (N, 8)
    pin_target, pin_weight = contacts_mod.pins(corner_pos, corner_contact, rules)
    lap("contacts")

    W = opts["weights"]
    problem = Problem(prior=q_transfer, prior_weight=float(opts["ik"]["prior_weight"]),
                      floor_weight=float(opts["ik"]["floor_weight"]), damping=float(opts["ik"]["damping"]))
    for link in layout.body_names:
        part = link.split("_", 1)[1] if link.startswith(SIDES) else link
        w = float(W["orient"][part])
        if link not in mapping.links:
            w *= 0.2                      # an estimated link only weakly held
        problem.orient.append(OrientTask(link, R[link], w))
    body_of = {"pelvis": "pelvis", "knee": "shin", "ankle": "foot", "elbow": "forearm", "wrist": "hand"}
    for key, tgt in targets.items():
        part = key.split("_", 1)[1] if key.startswith(SIDES) else key
        body = body_of[part] if part == "pelvis" else f"{key.split('_')[0]}_{body_of[part]}"
        problem.points.append(PointTask(body, np.zeros(3), tgt, float(W["position"][part])))
    wc = float(W["contact"])
    for i, (s, c) in enumerate([(s, c) for s in SIDES for c in range(4)]):
        problem.points.append(PointTask(f"{s}_foot", corners[s][c], pin_target[:, i], wc * pin_weight[:, i]))

    if opts["ik"]["enabled"]:
        pose = ik.solve(problem, init, iterations=int(opts["ik"]["iterations"]))
        flips = repair_flips(ik, problem, pose, spec, float(opts["flip_step_rad"]), float(opts["flip_prior_weight"]))
        # The floor is a one-sided penalty, so Gauss-Newton can stop part-way
        # through it where a target pulls down hard (a landing); those frames are
        # solved again with a floor ten times stiffer.
        low = ik.kinematics(pose).low[..., 2].min(axis=1)
        deep = [int(t) for t in np.nonzero(low < -0.005)[0]]
        if deep:
            sub = _slice_problem(problem, deep)
            sub.floor_weight *= 10.0
            fixed = ik.solve(sub, Pose(pose.root_pos[deep], pose.root_quat[deep], pose.joint_pos[deep]), iterations=20,
                             keep_best=True)
            pose.root_pos[deep], pose.root_quat[deep], pose.joint_pos[deep] = fixed.root_pos, fixed.root_quat, fixed.joint_pos
    else:
        pose, flips = init, 0
    lap("ik")

    loop = opts["loop"]
    if loop == "auto":
        # A captured cycle whose seam is already nearly closed: closing a larger
        # residual (MASS's walk: 0.35 rad at a hip) would drag the pinned feet,
        # so such takes stay one-shot unless loop: true is asked for.
        seam = np.abs(pose.joint_pos[-1] - pose.joint_pos[0])
        loop = bool(n > 10 and src.times[-1] <= 4.0 and seam.mean() < 0.05 and seam.max() < 0.2
                    and abs(pose.root_pos[-1, 2] - pose.root_pos[0, 2]) < 0.02)
    clip_name = name or (Path(source_path).name.rsplit(".", 1)[0] if source_path else Path(motion.source).stem)
    clip = Clip(name=clip_name, fps=fps, loop=bool(loop), joint_names=list(layout.joint_names),
                root_pos=pose.root_pos, root_quat=pose.root_quat, joint_pos=pose.joint_pos)
    loop_residual = clip.close_loop() if clip.loop else {}
    clip.joint_pos, _ = clamp_to_limits(spec, clip.joint_pos)
    # Whatever still penetrates lifts the root, smoothly: a lift of d at frame t
    # falls off as d (1 - |dt| / 4) around it, so velocities stay sane.
    kin = ik.kinematics(Pose(clip.root_pos, clip.root_quat, clip.joint_pos))
    pen = np.clip(-kin.low[..., 2].min(axis=1), 0.0, None)
    if pen.max() > 0:
        fall = 1.0 - np.abs(np.arange(-3, 4)) / 4.0
        lift = np.zeros(n)
        for t in np.nonzero(pen > 0)[0]:
            lo, hi = max(0, t - 3), min(n, t + 4)
            lift[lo:hi] = np.maximum(lift[lo:hi], pen[t] * fall[lo - t + 3:hi - t + 3])
        clip.root_pos[:, 2] += lift
    lap("floor")
    clip.finalize(model, layout)
    src_file = Path(source_path) if source_path else Path(motion.source)
    clip.provenance = {
        "source": src_file.name, "sha256": file_sha256(src_file) if src_file.exists() else "",
        "importer": f"bvh-retarget/{RETARGETER_VERSION}", "mapping": mapping.name,
        "mapping_links": mapping.links, "estimated_links": mapping.estimated(),
        "options": opts, "source_frame": frame.to_dict(), "rest_alignment": rest.to_dict(),
        "scale": {"leg": round(s_leg, 6), "arm": round(s_arm, 6), "floor_shift_m": round(floor, 4)},
        "source_fps": round(motion.fps, 4), "source_frames": file_frames}
    lap("clip")
    report = quality_report(clip, ik=ik, problem=problem, targets=targets, corner_contact=corner_contact,
                            corners=corners, cleaning=cleaning, requested_excess=requested_excess,
                            flips_repaired=flips, loop_residual=loop_residual)
    report["gate"] = verdict(report["summary"], opts["gate"])
    clip.quality = report
    lap("quality")
    return RetargetResult(clip=clip, report=report, source=src, targets=targets, timings=timings)


def estimate_floor(ik: BobIK, kin, percentile: float) -> float:
    """Height of the floor under the rotation transfer: where flat feet stand.

    The lowest point over the clip would be wrong: Bob's rigid foot, pitched like
    the source's bending one at toe-off, digs its toe far below where the foot
    stands, and the stance foot would float. So: the given percentile of the
    lowest sole corner over the frames where a foot is within 10 deg of flat; if
    no foot is ever flat, the same percentile of Bob's lowest point.
    """
    lows = []
    for side in SIDES:
        b = ik.body_index[f"{side}_foot"]
        corners = contacts_mod.sole_corners(ik.spec, side)
        z = np.stack([ik.points(kin, f"{side}_foot", c)[:, 2] for c in corners], axis=1).min(axis=1)
        flat = kin.xmat[:, b, 2, 2] > np.cos(np.radians(10.0))
        lows.append(z[flat])
    lows = np.concatenate(lows)
    if lows.size >= 3:
        return float(np.percentile(lows, percentile))
    return float(np.percentile(kin.low[..., 2].min(axis=1), percentile))


def repair_flips(ik: BobIK, problem: Problem, pose: Pose, spec, max_step: float, prior_weight: float,
                 passes: int = 3) -> int:
    """Re-solve frames where a 3-hinge joint jumped (big angle step, small rotation
    step: an Euler branch flip, or a near-gimbal-lock swing of the outer hinges),
    warm-started from the frame before and pulled toward it with `prior_weight`
    (the clip's own prior is too weak to hold the outer hinges where the middle one
    is near 90 deg). A re-solved frame can flag the next, so up to `passes`
    rounds. Returns frames re-solved."""
    total = 0
    for _ in range(passes):
        flagged = flip_frames(pose.joint_pos, spec, max_step)
        if not flagged:
            break
        for t in flagged:
            sub = _slice_problem(problem, [t])
            start = Pose(pose.root_pos[t:t + 1].copy(), pose.root_quat[t:t + 1].copy(), pose.joint_pos[t - 1:t].copy())
            sub.prior, sub.prior_weight = pose.joint_pos[t - 1:t].copy(), prior_weight
            solved = ik.solve(sub, start, iterations=12)
            pose.root_pos[t], pose.root_quat[t], pose.joint_pos[t] = solved.root_pos[0], solved.root_quat[0], solved.joint_pos[0]
        total += len(flagged)
    return total


def _slice_problem(problem: Problem, frames: list[int]) -> Problem:
    def take(w):
        w = np.asarray(w)
        return w if w.ndim == 0 else w[frames]
    return Problem(orient=[OrientTask(t.body, t.target[frames], take(t.weight)) for t in problem.orient],
                   points=[PointTask(t.body, t.local, t.target[frames], take(t.weight)) for t in problem.points],
                   prior=None if problem.prior is None else problem.prior[frames],
                   prior_weight=problem.prior_weight, floor_weight=problem.floor_weight, damping=problem.damping)


def retarget_bvh(path: Union[str, Path], mapping=None, options: Optional[dict] = None, name: Optional[str] = None,
                 progress=None) -> RetargetResult:
    """Read a BVH file and retarget it; every failure is a RetargetError naming the
    file and the line or joint (nothing is written here)."""
    path = Path(path)
    try:
        motion = read_bvh(path)
    except FileNotFoundError:
        raise RetargetError(f"BVH file not found: {path}") from None
    except (BvhError, OSError) as exc:
        raise RetargetError(str(exc)) from None
    try:
        return retarget_motion(motion, mapping=mapping, options=options, name=name, source_path=path,
                               progress=progress)
    except (MappingError, ClipError) as exc:
        raise RetargetError(f"{path}: {exc}") from None
