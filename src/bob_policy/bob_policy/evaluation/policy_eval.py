"""`./bob eval POLICY`: deterministic episodes, measured the way DESIGN.md defines.

Episode k starts on reference frame round(k * F / N) (evenly spread phases, so the
N episodes differ but every run is the same), the policy acts with its mean,
and each episode runs `--seconds` or until Bob falls. Reported: tracking error
in cm (root-relative and global, mean over frames and bodies while alive),
survival (episodes without a fall), cycles completed, and for a strike policy
the hit rate over every target whose strike moment came (a looping clip gets a
new target each cycle; a target left by a fall counts as missed). A strike policy's
episodes start on the frames at least 0.5 s before its strike (F: those frames), so
that every target is shown at least that early, the first as each later one
(a kick's next target appears 0.67 s before its strike): a target that appears as
the kick is already under way says nothing about the policy; `--all-phases`
spreads a looping strike clip's starts over its whole cycle, as for imitation.
Written as JSON (and into the checkpoint's metadata with --record), optionally a
video of episode 0.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional

import numpy as np

from bob_sim.envs.imitation import ImitationEnv

from ..checkpoints.checkpoint import CheckpointError, read_meta, save_checkpoint
from ..checkpoints.policy import LoadedPolicy, policy_env_config


def evaluate(folder: Path, episodes: int = 20, seconds: float = 20.0, video: Optional[Path] = None,
             sheet: Optional[Path] = None, all_phases: bool = False) -> dict:
    meta = read_meta(folder)
    env = ImitationEnv(policy_env_config(meta, num_envs=episodes, episode_start_s=seconds + 1,
                                         episode_end_s=seconds + 1))
    policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names))
    span = env.ref.num_frames
    if env.strike is not None and not (env.ref.loop and all_phases):
        span = env.strike.latest_start() + 1     # every episode's first target shown >= 0.5 s ahead
    frames = np.round(np.arange(episodes) * span / episodes).astype(int) % max(env.ref.num_frames - 1, 1)
    obs = env.reset_at(frames)
    steps = int(round(seconds / env.world.control_dt))
    alive = np.ones(episodes, dtype=bool)
    fell_at = np.full(episodes, np.nan)
    err_local, err_global, count = np.zeros(episodes), np.zeros(episodes), np.zeros(episodes)
    hits, misses = np.zeros(episodes, dtype=int), np.zeros(episodes, dtype=int)   # per target, see StrikeTask
    # Per target: (its drawn distance, "hit" or the miss's kind, m outside the sphere,
    # m/s inside), the last three as StrikeTask.miss_kinds gives them.
    judged = []
    images = []
    renderer = _renderer(env) if video or sheet else None
    for t in range(steps):
        obs, _, done, info = env.step(policy.act(obs), auto_reset=False)
        e = info["tracking_error"]
        err_local += np.where(alive, e["root_relative"], 0.0)
        err_global += np.where(alive, e["global"], 0.0)
        count += alive
        newly = alive & (info["fell"] | info["nan"])
        if env.strike is not None:
            st = env.strike
            hits += alive & info["hit"]
            # A target replaced unhit is a miss, and so is the one a fall leaves.
            replaced, left = alive & info["missed"], alive & newly & ~st.hit & ~info["missed"]
            misses += replaced | left
            judged += [(d, "hit", 0.0, float("nan")) for d in st.drawn[alive & info["hit"]]]
            # A fall's target: missed already if its moment had come (or a torso touched it).
            came = left & st.pending_missed(env.frame)
            for miss, drawn in ((st.miss_kinds(np.flatnonzero(replaced), previous=True), st.previous["drawn"][replaced]),
                                (st.miss_kinds(np.flatnonzero(came)), st.drawn[came]),
                                ([("fell", float("nan"), float("nan"))] * int((left & ~came).sum()),
                                 st.drawn[left & ~came])):
                judged += [(d, *m) for d, m in zip(drawn, miss)]
        fell_at[newly] = (t + 1) * env.world.control_dt
        alive &= ~newly
        if not env.ref.loop and (env.frame >= env.ref.num_frames - 1).all():
            break       # a one-shot clip ends; its end is not a fall
        if renderer is not None:
            images.append(_frame(env, renderer))
    if env.strike is not None:
        pending = alive & env.strike.pending_missed(env.frame)   # its moment came, no hit yet
        misses += pending
        judged += [(d, *m) for d, m in zip(env.strike.drawn[pending], env.strike.miss_kinds(np.flatnonzero(pending)))]
    env.close()
    n_cycles = (steps * env.world.control_dt) / (env.ref.num_frames * env.world.control_dt)
    survived = int(np.sum(np.isnan(fell_at)))
    result = {
        "policy": str(folder), "clip": meta["clip"]["name"], "episodes": episodes, "seconds": seconds,
        "tracking_error_cm": {"root_relative": float((err_local / np.maximum(count, 1)).mean() * 100),
                              "global": float((err_global / np.maximum(count, 1)).mean() * 100)},
        "survival": {"episodes_without_fall": survived, "rate": survived / episodes,
                     "fall_times_s": [None if np.isnan(f) else round(float(f), 2) for f in fell_at]},
        "cycles_per_episode": round(float(n_cycles), 2),
        "start_frames": [int(f) for f in frames],
    }
    if env.strike is not None:
        c = env.strike.cfg
        targets = int(hits.sum() + misses.sum())
        result["strike"] = {"hit_rate": float(hits.sum() / max(targets, 1)), "hits": int(hits.sum()),
                            "targets": targets,
                            "limb": c.limb, "distance_m": list(c.distance), "angle_rad": c.angle,
                            "height_m": list(c.height), "radius_m": c.radius, "min_speed_m_s": c.min_speed,
                            "misses": _miss_summary([j[1:] for j in judged if j[1] != "hit"]),
                            "by_distance": by_distance([j[:2] for j in judged], c.distance)}
    if images:
        import imageio.v2 as imageio
        for path in (video, sheet):
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
        if video:
            imageio.mimwrite(video, images, fps=30, macro_block_size=1)
            result["video"] = str(video)
        if sheet:
            from bob_sim.bags.bag_view import contact_sheet
            imageio.imwrite(sheet, contact_sheet(images))
            result["sheet"] = str(sheet)
    return result


def _miss_summary(why: list) -> dict:
    """Misses by kind, so a hit rate says what would raise it: `wide` (no limb point
    inside the sphere; by how far, median cm), `slow` (inside, never at the speed
    rule; the median best speed), `touched` (a forbidden body first), `fell`."""
    kinds = [k for k, _, _ in why]
    out = {k: kinds.count(k) for k in ("wide", "slow", "touched", "fell")}
    wide = [d for k, d, _ in why if k == "wide"]
    slow = [v for k, _, v in why if k == "slow"]
    out["wide_by_cm_median"] = round(float(np.median(wide)) * 100, 1) if wide else None
    out["slow_speed_m_s_median"] = round(float(np.median(slow)), 2) if slow else None
    return out


def by_distance(judged: list, span, bins: int = 3) -> list[dict]:
    """Hits and misses (by kind) per band of the targets' drawn distance, near to far:
    where a strike policy still misses, and what a target curriculum has to move."""
    edges = np.linspace(span[0], span[1], bins + 1)
    band = np.clip(np.searchsorted(edges, [d for d, _ in judged], "right") - 1, 0, bins - 1)
    out = []
    for b, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        inside = [k for (_, k), at in zip(judged, band) if at == b]
        out.append({"distance_m": [round(float(lo), 3), round(float(hi), 3)], "targets": len(inside),
                    "hits": inside.count("hit"), **{k: inside.count(k) for k in ("wide", "slow", "touched", "fell")}})
    return out


def _renderer(env):
    import mujoco
    return mujoco.Renderer(env.world.model, 360, 480), mujoco.MjData(env.world.model)


def _frame(env, renderer_and_data):
    import mujoco
    renderer, data = renderer_and_data
    mujoco.mj_setState(env.world.model, data, env.world.state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if env.strike is not None:          # the target sphere where episode 0's target is
        data.mocap_pos[0] = env.strike.target[0]
    mujoco.mj_forward(env.world.model, data)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 4.0, 135.0, -15.0
    cam.lookat[:] = (data.qpos[0], data.qpos[1], 0.9)
    if env.strike is not None:          # side on to the line from Bob to his target, both in view
        to_target = env.strike.target[0, :2] - data.qpos[:2]
        cam.azimuth = float(np.degrees(np.arctan2(to_target[1], to_target[0]))) + 90.0
        cam.lookat[:2] = data.qpos[:2] + 0.5 * to_target
    renderer.update_scene(data, cam)
    return renderer.render().copy()


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob eval", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", type=Path, help="checkpoint folder (policy.json + policy.safetensors)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--video", type=Path, default=None, help="episode 0 as a video (mp4)")
    parser.add_argument("--sheet", type=Path, default=None, help="six frames of episode 0 as one picture (png)")
    parser.add_argument("--all-phases", action="store_true",
                        help="a looping strike clip: start episodes over its whole cycle, not only >= 0.5 s "
                             "before a strike (its first target may then come too late to strike)")
    parser.add_argument("--json", type=Path, default=None, help="write the metrics here too")
    parser.add_argument("--record", action="store_true", help="store the metrics in the checkpoint's policy.json")
    args = parser.parse_args(argv)
    try:
        result = evaluate(args.policy, args.episodes, args.seconds, args.video, args.sheet, args.all_phases)
    except (CheckpointError, ValueError) as exc:
        print(f"bob eval: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    if args.record:
        meta_path = args.policy / "policy.json"
        meta = json.loads(meta_path.read_text())
        meta.setdefault("metrics", {})["eval"] = result
        meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
