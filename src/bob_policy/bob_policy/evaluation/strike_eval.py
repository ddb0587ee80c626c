"""`./bob eval-strike POLICY`: a walk-and-strike prior (AMP or APP, issue 19) on a fixed set of targets.

Deterministic and ROS-free, as `./bob eval-navigate` (bob_policy.evaluation.navigate_eval):
the policy's own training env core (bob_sim.envs.imitation, built from its config by
bob_policy.checkpoints.policy.policy_env_config) runs many Bobs at once in full
physics, the policy acting with its mean. The walk_strike task holds each world's
target (`WalkStrikePart.hold_targets`: not replaced after a hit, a failure or the time
limit, as training replaces it) and the env has no episode limit of its own: the rules
below end each target.

The evaluation set (`TargetSet`) is drawn from its seed alone, so every policy and every
checkpoint of the same dataset is judged on the same targets: N targets (200), spheres
of the task's radius (0.2 m) at horizontal distances U[a, b] from Bob's pelvis (close:
1-15 m, training's; far: 25-30 m; issue 19's), at bearings U[-180, 180) degrees from
his heading, U[1.2, 1.4] m above the floor, each one episode from a dataset start (a
clip of the policy's dataset and a frame in it, uniformly, as training's starts are
drawn). The distances, bearings and heights are `./bob eval-approach`'s for the same
seed, count and distances (drawn first, in its order).

Each target ends at the first of (the simulator's and the task's rules):
- hit: the right hand or forearm reaches the sphere at 1.5 m/s or more toward its
  centre (`bob_sim.envs.strike.StrikeRule`, every physics step) within the time limit,
  d / 0.7 m/s + 5 s (d: its distance when set; the task's rule);
- failed: the pelvis, torso or head touched it first (or in the hit's physics step);
- fall: the env's fall rule (a body but the feet on the floor); a fall in the step of a
  hit or a failure is a fall; a non-finite state is `nan`;
- timeout: none of these within the time limit.
Reported: hit and fall rates with 95 % Wilson intervals, failures (a forbidden body
first), timeouts, time to hit (median, p90), hit and fall rates per distance band (the
bands of eval-approach), falls in the `--after` (1) s after a hit, the closest the
pelvis came to a target not hit (horizontally); per target its draw, outcome and
time. Writes OUT/strike_eval.json and OUT/strike_eval.png (each target's outcome by
distance and bearing; hit and fall rate against distance). Progress on stderr.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ..checkpoints.checkpoint import CheckpointError
from .navigate_eval import LONG, quantiles, run_name, save_figure, set_parser, wilson, write_report

SETS = {"close": (1.0, 15.0), "far": (25.0, 30.0)}     # m: issue 19's targets (training's are within 15 m)
HEIGHT = (1.2, 1.4)                                    # m above the floor
OUTCOMES = ("hit", "failed", "fall", "timeout", "nan")
EDGES = (0.0, 1.0, 3.0, 6.0, 10.0, 15.0, 25.0, 30.0, math.inf)   # m: eval-approach's bands, and beyond
TRAIN_CONFIGS = "src/bob_policy/config/train/strike_amp.yaml (or strike_app.yaml)"
COLOR = {"hit": "tab:green", "failed": "tab:orange", "fall": "tab:red", "timeout": "tab:gray", "nan": "tab:purple"}


class StrikeEvalError(ValueError):
    """A folder eval-strike cannot judge: the message says why."""


def _strike_prior_kind():
    from ..skills.priors import PriorKind

    # The task's observation: the target as a navigate goal (3), its height, the hit flag.
    return PriorKind("walk_strike", 5, "walk-and-strike prior", (), TRAIN_CONFIGS, StrikeEvalError,
                     "a checkpoint folder")


@dataclass(frozen=True)
class TargetSet:
    """The fixed evaluation set: what is drawn from `seed` (see the module's docstring)."""
    name: str = "close"
    targets: int = 200
    distance: tuple = SETS["close"]      # m, U[a, b], horizontal from the pelvis
    height: tuple = HEIGHT               # m, U[a, b], above the floor
    seed: int = 0

    def __post_init__(self):
        lo, hi = (float(v) for v in self.distance)
        h0, h1 = (float(v) for v in self.height)
        if not (self.targets >= 1 and 0 <= lo <= hi and math.isfinite(hi) and 0 <= h0 <= h1 and math.isfinite(h1)):
            raise ValueError(f"eval-strike: targets >= 1, distances and heights 0 <= a <= b; got {self.targets} "
                             f"targets at {list(self.distance)} m, {list(self.height)} m high")

    @classmethod
    def named(cls, name: str, targets: int = 200, seed: int = 0) -> "TargetSet":
        if name not in SETS:
            raise ValueError(f"eval-strike: target set {name!r} is not one of {sorted(SETS)}")
        return cls(name, targets, SETS[name], HEIGHT, seed)

    def draw(self, tracks) -> dict:
        """Per target: distance, bearing from Bob's heading, height (eval-approach's draw),
        then the dataset start (the clip's index in the dataset and a frame of it, as
        eval-navigate's: uniformly, a looping clip's every frame, a one-shot's all but its
        last), for the dataset clips `tracks`."""
        rng = np.random.default_rng(self.seed)
        n = self.targets
        distance = rng.uniform(float(self.distance[0]), float(self.distance[1]), n)
        bearing = rng.uniform(-np.pi, np.pi, n)
        height = rng.uniform(float(self.height[0]), float(self.height[1]), n)
        skill = rng.integers(0, len(tracks), n)
        last = np.array([t.num_frames if t.loop else t.num_frames - 1 for t in tracks])[skill]
        frame = (rng.random(n) * last).astype(np.int64)
        return {"distance": distance, "bearing": bearing, "height": height, "skill": skill, "frame": frame}


def check_strike_prior(folder: Path):
    """What eval-strike needs of a folder (bob_policy.skills.priors.check_prior, the
    apps' checks, for the task walk_strike; the priors' distilled warm start accepted
    too), each refused with the reason (a StrikeEvalError): its policy.json trained with
    dataset starts, absolute actions and the one task walk_strike, and an adversarial
    prior (amp or app, its dataset the env's, its discriminator there and fitting); its
    dataset's clips load. A checked PriorPolicy (its `kind`: amp, app or prior_distill)."""
    from ..skills.priors import check_prior

    try:
        return check_prior(folder, _strike_prior_kind(), warm_start=True)
    except StrikeEvalError as exc:
        if "tasks ['navigate']" in str(exc):
            raise StrikeEvalError(f"{exc}; for a navigate prior: ./bob eval-navigate") from None
        raise


def eval_env_config(meta: dict, worlds: int, seed: int):
    """The policy's training env for evaluation: its own config, no episode limit (the
    target rules end each target; the walk_strike task has no failure of its own)."""
    from ..checkpoints.policy import policy_env_config

    return policy_env_config(meta, num_envs=worlds, seed=seed, episode_start_s=LONG, episode_end_s=LONG)


class Outcomes:
    """Per world, one held target each: how it ended (OUTCOMES, the first of them; see
    the module's docstring), when, the closest the pelvis came to it (horizontally)
    until then, and whether Bob fell within `after_s` of a hit."""

    def __init__(self, limit: np.ndarray, after_s: float = 1.0):
        n = len(limit)
        self.limit, self.after_s = np.asarray(limit, dtype=float), float(after_s)
        self.outcome = np.full(n, "", dtype="<U7")
        self.t_end = np.full(n, np.nan)
        self.closest = np.full(n, np.inf)
        self.fell_after = np.zeros(n, dtype=bool)

    def step(self, t: float, info: dict, pelvis_distance: Optional[np.ndarray] = None) -> None:
        """After the control step ending at `t` s: the env's info (fell, nan, hit, failed)."""
        open_ = self.outcome == ""
        if pelvis_distance is not None:
            self.closest[open_] = np.minimum(self.closest[open_], pelvis_distance[open_])
        for mask, name in ((info["nan"], "nan"), (info["fell"], "fall"), (info["failed"], "failed"),
                           (info["hit"] & (t <= self.limit + 1e-9), "hit"), (t >= self.limit - 1e-9, "timeout")):
            ended = open_ & mask
            self.outcome[ended], self.t_end[ended] = name, t
            open_ &= ~ended
        after = (self.outcome == "hit") & (t > self.t_end) & (t <= self.t_end + self.after_s + 1e-9)
        self.fell_after |= after & (info["fell"] | info["nan"])

    def finished(self, t: float) -> bool:
        waited = (self.outcome != "hit") | (t >= self.t_end + self.after_s - 1e-9)
        return bool(np.all((self.outcome != "") & waited))


def play(env, act: Callable[[np.ndarray], np.ndarray], outcomes: Outcomes, target: np.ndarray,
         progress: Optional[Callable[[int], None]] = None) -> int:
    """Step `env` (its worlds' targets held) with `act` until every world's target has
    ended (and a hit's `after_s` passed); the control steps taken."""
    dt = env.world.control_dt
    obs, k = env.observe(), 0
    while not outcomes.finished(k * dt):
        obs = np.where(np.isfinite(obs).all(axis=1, keepdims=True), obs, 0.0)      # an ended world's
        obs, _, _, info = env.step(act(obs), auto_reset=False)
        k += 1
        pelvis = env.bob_state()["root_pos"]
        outcomes.step(k * dt, info, np.linalg.norm(pelvis[:, :2] - target[:, :2], axis=1))
        if progress is not None:
            progress(k)
    return k


def evaluate_strike(folder: Path, target_set: TargetSet = TargetSet(), worlds: int = 200, threads: int = 0,
                    after_s: float = 1.0, log: Callable[[str], None] = print) -> dict:
    """The prior in `folder` on `target_set`: the result's summary and per target (see
    the module's docstring)."""
    from bob_sim.envs.imitation import ImitationEnv
    from bob_sim.envs.rotations import heading

    from ..checkpoints.policy import LoadedPolicy

    prior = check_strike_prior(folder)          # a StrikeEvalError (a ValueError) says why not
    meta = prior.meta
    worlds = max(1, min(int(worlds), target_set.targets))
    env = ImitationEnv(eval_env_config(meta, worlds, target_set.seed), nthread=threads or None)
    try:
        task = next(t for t in env.tasks if t.name == "walk_strike")
        cfg = task.cfg
        drawn = target_set.draw(env.reference.tracks)
        policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names), threads=threads)
        dt = env.world.control_dt
        n = target_set.targets
        rows: list[dict] = []
        started = time.monotonic()
        for b0 in range(0, n, worlds):
            ids = np.arange(b0, min(n, b0 + worlds))
            pad = np.concatenate([ids, np.full(worlds - len(ids), ids[-1])])     # spare worlds repeat the last
            env.reset_on({"frame": drawn["frame"][pad], "skill": drawn["skill"][pad]})
            bob = env.bob_state()
            pelvis = np.array(bob["root_pos"])
            heading0 = heading(bob["root_quat"])
            yaw = heading0 + drawn["bearing"][pad]
            d = drawn["distance"][pad]
            target = np.stack([pelvis[:, 0] + d * np.cos(yaw), pelvis[:, 1] + d * np.sin(yaw),
                               drawn["height"][pad]], axis=1)
            limit = task.hold_targets(env, np.arange(worlds), target)
            outcomes = Outcomes(limit, after_s)
            last_log = [time.monotonic()]

            def progress(k, ids=ids, b0=b0, outcomes=outcomes, last_log=last_log):
                if time.monotonic() - last_log[0] > 10:
                    last_log[0] = time.monotonic()
                    o = outcomes.outcome[:len(ids)]
                    log(f"[eval-strike] targets {b0 + 1}-{b0 + len(ids)} of {n}: {k * dt:.1f} simulated s, "
                        f"{int((o != '').sum())} decided ({int((o == 'hit').sum())} hits, "
                        f"{int((o == 'fall').sum())} falls), {time.monotonic() - started:.0f} s")

            k = play(env, policy.act, outcomes, target, progress)
            for j, i in enumerate(ids):
                rows.append(_row(int(i), j, drawn, target, pelvis, heading0, outcomes,
                                 env.reference.skill_set.skills))
            log(f"[eval-strike] targets {b0 + 1}-{b0 + len(ids)} of {n} done: {k * dt:.1f} simulated s, "
                f"{time.monotonic() - started:.0f} s")
    finally:
        env.close()
    training = meta.get("training", {})
    return {"policy": str(folder), "name": meta.get("name"), "kind": prior.kind, "dataset": prior.dataset,
            "seed": training.get("seed"), "samples": training.get("samples"),
            "iterations": training.get("iterations"),
            "set": {**asdict(target_set), "distance": [float(v) for v in target_set.distance],
                    "height": [float(v) for v in target_set.height],
                    "bearing": "U[-180, 180) deg from Bob's heading",
                    "starts": "the dataset's clips and frames, uniformly", "radius_m": float(cfg.radius),
                    "bodies": list(cfg.bodies), "forbidden": list(cfg.forbidden), "min_speed_m_s": cfg.min_speed,
                    "time_limit": f"d / {cfg.time_limit_speed:g} m/s + {cfg.time_limit_s:g} s"},
            "after_s": after_s, "worlds": worlds, "wall_s": round(time.monotonic() - started, 1),
            "summary": summarise(rows), "targets": rows}


def _row(i: int, j: int, drawn: dict, target, pelvis, heading0, outcomes: Outcomes, skills) -> dict:
    hit = outcomes.outcome[j] == "hit"
    return {"target": i, "distance_m": round(float(drawn["distance"][i]), 3),
            "bearing_deg": round(math.degrees(float(drawn["bearing"][i])), 2),
            "height_m": round(float(drawn["height"][i]), 3),
            "start": {"skill": skills[int(drawn["skill"][i])], "frame": int(drawn["frame"][i])},
            "start_xy": np.round(pelvis[j, :2], 3).tolist(),
            "start_heading_deg": round(math.degrees(float(heading0[j])), 2),
            "target_xyz": np.round(target[j], 3).tolist(), "time_limit_s": round(float(outcomes.limit[j]), 3),
            "outcome": str(outcomes.outcome[j]), "time_s": round(float(outcomes.t_end[j]), 3),
            "closest_m": round(float(outcomes.closest[j]), 3),
            "fell_after": bool(outcomes.fell_after[j]) if hit else None}


def _band(lo: float, hi: float) -> str:
    return f"{lo:g}-{hi:g} m" if math.isfinite(hi) else f"{lo:g}+ m"


def summarise(rows: list[dict]) -> dict:
    n = len(rows)
    count = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    hits = [r for r in rows if r["outcome"] == "hit"]
    bands = {}
    for lo, hi in zip(EDGES[:-1], EDGES[1:]):
        b = [r for r in rows if lo <= r["distance_m"] < hi]
        if b:
            k, f = sum(r["outcome"] == "hit" for r in b), sum(r["outcome"] == "fall" for r in b)
            bands[_band(lo, hi)] = {"targets": len(b), "hits": k, "hit_rate": round(k / len(b), 4),
                                    "hit_wilson95": wilson(k, len(b)), "falls": f, "fall_rate": round(f / len(b), 4)}

    def rate(name):
        return {"count": count[name], "rate": round(count[name] / n, 4), "wilson95": wilson(count[name], n)}

    return {"targets": n, "hit": rate("hit"), "fall": rate("fall"),
            "failed": count["failed"], "timeout": count["timeout"], "nan": count["nan"],
            "time_to_hit_s": quantiles(r["time_s"] for r in hits),
            "fell_after_hit": sum(bool(r["fell_after"]) for r in hits),
            "closest_m_not_hit": quantiles(r["closest_m"] for r in rows if r["outcome"] != "hit"),
            "by_distance": bands}


def describe(result: dict) -> str:
    """One paragraph of the result, for people."""
    s = result["summary"]
    lo, hi = s["hit"]["wilson95"]
    flo, fhi = s["fall"]["wilson95"]
    text = (f"{result['set']['name']} targets ({result['set']['distance'][0]:g}-{result['set']['distance'][1]:g} m): "
            f"hit {s['hit']['count']} of {s['targets']} ({s['hit']['rate']:.3f}, 95 % {lo:.3f}-{hi:.3f}), "
            f"falls {s['fall']['count']} ({s['fall']['rate']:.3f}, 95 % {flo:.3f}-{fhi:.3f}), "
            f"failed (a forbidden body first) {s['failed']}, timeouts {s['timeout']}")
    if s["nan"]:
        text += f", nan {s['nan']}"
    if s["time_to_hit_s"]["median"] is not None:
        t = s["time_to_hit_s"]
        text += (f"; time to hit median {t['median']:.1f} s (p90 {t['p90']:.1f}), {s['fell_after_hit']} falls in the "
                 f"{result['after_s']:g} s after a hit")
    if s["closest_m_not_hit"]["median"] is not None:
        text += f"; targets not hit: the pelvis came within {s['closest_m_not_hit']['median']:.2f} m (median)"
    bands = ", ".join(f"{k} {v['hits']}/{v['targets']}" for k, v in s["by_distance"].items())
    return text + f"; hits by distance: {bands}"


def plot(result: dict, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["targets"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.0), dpi=100)
    for outcome in OUTCOMES:
        pick = [r for r in rows if r["outcome"] == outcome]
        if pick:
            ax.scatter([r["distance_m"] for r in pick], [r["bearing_deg"] for r in pick], c=COLOR[outcome], s=18,
                       label=f"{outcome} ({len(pick)})")
    ax.set_xlabel("target distance from the pelvis (m)")
    ax.set_ylabel("bearing from Bob's heading (deg)")
    ax.set_ylim(-185, 185)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"each target's outcome ({len(rows)})", fontsize=10)
    bands = result["summary"]["by_distance"]
    names = list(bands)
    x = np.arange(len(names))
    hit = np.array([bands[k]["hit_rate"] for k in names])
    ci = np.array([bands[k]["hit_wilson95"] for k in names], dtype=float).reshape(-1, 2)
    bx.bar(x - 0.2, hit, 0.4, color=COLOR["hit"], label="hit rate (95 % Wilson)",
           yerr=np.abs(np.stack([hit - ci[:, 0], ci[:, 1] - hit])), capsize=3)
    bx.bar(x + 0.2, [bands[k]["fall_rate"] for k in names], 0.4, color=COLOR["fall"], label="fall rate")
    bx.set_xticks(x, [f"{k}\n({bands[k]['targets']})" for k in names], fontsize=8)
    bx.set_ylim(0, 1.05)
    bx.set_xlabel("target distance (targets)")
    bx.legend(fontsize=8)
    s = result["summary"]
    bx.set_title(f"hit {s['hit']['rate']:.2f} (95 % {s['hit']['wilson95'][0]:.2f}-{s['hit']['wilson95'][1]:.2f}), "
                 f"falls {s['fall']['rate']:.2f}, failed {s['failed']}, timeouts {s['timeout']}", fontsize=10)
    fig.suptitle(f"{result['name']} ({result['kind']}), {result['samples']} samples: {result['set']['name']} targets, "
                 f"seed {result['set']['seed']}", fontsize=11)
    return save_figure(fig, path)


def main(argv: Optional[list[str]] = None) -> int:
    parser = set_parser("eval-strike", __doc__, "a walk-and-strike prior", "targets", SETS)
    parser.add_argument("--after", type=float, default=1.0, help="s after a hit in which a fall is counted")
    args = parser.parse_args(argv)
    from ..checkpoints.library import resolve_policy
    try:
        folder = resolve_policy(args.policy)
        target_set = TargetSet(args.set, args.targets, tuple(args.distance) if args.distance else SETS[args.set],
                               HEIGHT, args.seed)
        result = evaluate_strike(folder, target_set, args.worlds, args.threads, args.after,
                                 log=lambda m: print(m, file=sys.stderr, flush=True))
    except (CheckpointError, ValueError) as exc:
        print(f"bob eval-strike: {exc}", file=sys.stderr)
        return 2
    write_report(args.out or Path("runs") / "eval_strike" / run_name(folder) / args.set, "strike_eval", result,
                 plot, describe, ("targets",))
    return 0


if __name__ == "__main__":
    sys.exit(main())
