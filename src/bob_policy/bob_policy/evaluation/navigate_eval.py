"""`./bob eval-navigate POLICY`: a navigate policy (AMP or APP) on a fixed set of goals.

Deterministic and ROS-free: the policy's own training env core (bob_sim.envs.imitation,
built from its config by bob_policy.checkpoints.policy.policy_env_config) runs many Bobs at once in
full physics, the policy acting with its mean. The navigate task holds each world's
goal fixed (`NavigatePart.hold_goals`) instead of replacing it every 5-10 s, the
episode has no time limit of its own and the task no failure distance: the rules below
end each goal.

The evaluation set (`GoalSet`) is drawn from its seed alone, so every policy and every
checkpoint of the same dataset is judged on the same goals: N goals (200) at distances
U[a, b] from Bob's pelvis (close: 2-15 m, far: 25-30 m, issue 18's), at bearings
U[-180, 180) degrees from his heading, each one episode from a dataset start (a clip of
the policy's dataset and a frame in it, uniformly, as training's starts are drawn).

Each goal (bob_sim.core.navigation's rules, the simulator's):
- success: the pelvis within 0.5 m of the goal on the ground within d / 0.7 m/s + 5 s
  (d: the goal's distance when set); a goal under Bob's feet succeeds at once (0 s);
- fall: the env's fall rule (a body but the feet on the floor) before success; a fall
  and a success in the same step is a fall; a non-finite state is `nan`;
- timeout: neither within the time limit.
Reported: success and fall rates with 95 % Wilson intervals, timeouts, time to success
(median, p90), pelvis path length to the end of the goal (and over the goal's
distance), and whether Bob stops at the goal: his pelvis speed 1 s after success and
whether he stays within the radius for 2 s (a fall then is counted too). Writes
OUT/navigate_eval.json and OUT/navigate_eval.png (paths seen from above for a few goals,
turned so that Bob starts facing right, and success against distance). Progress on
stderr.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from bob_sim.core.navigation import NavigateRules, ground_distance, reached

from ..checkpoints.checkpoint import CheckpointError

SETS = {"close": (2.0, 15.0), "far": (25.0, 30.0)}     # m: issue 18's close and far goals
LONG = 1e6          # s: the env's own episode limit and the task's failure distance (m): never
PLOTTED = 8         # goals whose paths the picture draws
OUTCOMES = ("success", "fall", "timeout", "nan")


@dataclass(frozen=True)
class GoalSet:
    """The fixed evaluation set: what is drawn from `seed` (see the module's docstring)."""
    name: str = "close"
    goals: int = 200
    distance: tuple = SETS["close"]      # m, U[a, b]
    seed: int = 0

    def __post_init__(self):
        lo, hi = (float(v) for v in self.distance)
        if not (self.goals >= 1 and 0 <= lo <= hi and math.isfinite(hi)):
            raise ValueError(f"eval-navigate: goals >= 1 and distances 0 <= a <= b; got {self.goals} goals at "
                             f"{list(self.distance)} m")

    @classmethod
    def named(cls, name: str, goals: int = 200, seed: int = 0) -> "GoalSet":
        if name not in SETS:
            raise ValueError(f"eval-navigate: goal set {name!r} is not one of {sorted(SETS)}")
        return cls(name, goals, SETS[name], seed)

    def draw(self, tracks) -> dict:
        """Per goal: distance, bearing from Bob's heading, and the dataset start (the clip's
        index in the dataset and a frame of it, as training's starts: uniformly, a looping
        clip's every frame, a one-shot's all but its last), for the dataset clips `tracks`."""
        rng = np.random.default_rng(self.seed)
        n = self.goals
        distance = rng.uniform(float(self.distance[0]), float(self.distance[1]), n)
        bearing = rng.uniform(-np.pi, np.pi, n)
        skill = rng.integers(0, len(tracks), n)
        last = np.array([t.num_frames if t.loop else t.num_frames - 1 for t in tracks])[skill]
        frame = (rng.random(n) * last).astype(np.int64)
        return {"distance": distance, "bearing": bearing, "skill": skill, "frame": frame}


@dataclass(frozen=True)
class StopRule:
    """Whether Bob stops at a goal he reached: his pelvis speed `speed_after_s` after
    success (below `stopped_speed`: stopped) and whether he stays within the goal's
    radius for `hold_s` after it."""
    speed_after_s: float = 1.0
    hold_s: float = 2.0
    stopped_speed: float = 0.2        # m/s, horizontal


def eval_env_config(meta: dict, worlds: int, seed: int):
    """The policy's training env for evaluation: its own config, no episode limit, the
    navigate task without its failure distance (the goal rules end each goal)."""
    from ..checkpoints.policy import policy_env_config

    tasks = [dict(t, fail_distance=LONG) if t.get("kind") == "navigate" else dict(t)
             for t in meta["config"]["env"].get("tasks") or []]
    return policy_env_config(meta, num_envs=worlds, seed=seed, episode_start_s=LONG, episode_end_s=LONG,
                             tasks=tasks)


class _Batch:
    """One batch of worlds, one goal each: what happened to it, step by step."""

    def __init__(self, d: np.ndarray, limit: np.ndarray, pelvis: np.ndarray, goal: np.ndarray, radius: float,
                 stop: StopRule, dt: float, keep_path: np.ndarray):
        n = len(d)
        self.limit, self.goal, self.radius, self.stop, self.dt = limit, goal, radius, stop, dt
        self.outcome = np.full(n, "", dtype="<U7")
        self.t_end = np.full(n, np.nan)
        self.path = np.zeros(n)
        self.speed_after = np.full(n, np.nan)
        self.stayed = np.ones(n, dtype=bool)
        self.fell_after = np.zeros(n, dtype=bool)
        self.last = pelvis[:, :2].copy()
        self.keep = keep_path
        self.paths = [[pelvis[i, :2].copy()] for i in range(n)]
        self._judge(0.0, pelvis, np.zeros(n, bool), np.zeros(n, bool), np.zeros(n))

    def _judge(self, t: float, pelvis: np.ndarray, fell: np.ndarray, nan: np.ndarray, speed: np.ndarray) -> None:
        open_ = self.outcome == ""
        xy = pelvis[:, :2]
        self.path[open_] += np.linalg.norm(xy[open_] - self.last[open_], axis=1)
        self.last = xy.copy()
        dist = ground_distance(xy, self.goal)
        inside = reached(dist, self.radius)
        for mask, name in ((nan, "nan"), (fell, "fall"), (inside & ~fell & ~nan & (t <= self.limit + 1e-9),
                                                          "success"), (t >= self.limit - 1e-9, "timeout")):
            hit = open_ & mask
            self.outcome[hit], self.t_end[hit] = name, t
            open_ &= ~hit
        # After a success: held within the radius, a fall, the speed 1 s on.
        after = (self.outcome == "success") & (t > self.t_end) & (t <= self.t_end + self.stop.hold_s + 1e-9)
        self.stayed &= ~after | inside
        self.fell_after |= after & (fell | nan)
        due = after & np.isnan(self.speed_after) & (t >= self.t_end + self.stop.speed_after_s - 1e-9)
        self.speed_after[due] = speed[due]
        for i in np.flatnonzero(self.keep & ((self.outcome == "") | (t == self.t_end))):
            self.paths[i].append(xy[i].copy())

    def step(self, t: float, pelvis, fell, nan, speed) -> None:
        self._judge(t, pelvis, fell, nan, speed)

    def finished(self, t: float) -> bool:
        held = (self.outcome != "success") | (t >= self.t_end + max(self.stop.hold_s, self.stop.speed_after_s) - 1e-9)
        return bool(np.all((self.outcome != "") & held))


def evaluate_navigate(folder: Path, goal_set: GoalSet = GoalSet(), worlds: int = 200, threads: int = 0,
                      stop: StopRule = StopRule(), rules: NavigateRules = NavigateRules(),
                      log: Callable[[str], None] = print) -> dict:
    """The policy in `folder` on `goal_set`: the result's summary and per goal (see the
    module's docstring)."""
    from bob_sim.envs.imitation import ImitationEnv
    from bob_sim.envs.rotations import heading

    from ..skills.navigate import check_navigate_policy
    from ..checkpoints.policy import LoadedPolicy

    nav = check_navigate_policy(folder, warm_start=True)   # a NavigateError (a ValueError) says why not
    meta = nav.meta
    worlds = max(1, min(int(worlds), goal_set.goals))
    env = ImitationEnv(eval_env_config(meta, worlds, goal_set.seed), nthread=threads or None)
    try:
        task = next(t for t in env.tasks if t.name == "navigate")
        radius = float(task.cfg.radius)
        drawn = goal_set.draw(env.reference.tracks)
        policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names), threads=threads)
        dt = env.world.control_dt
        n = goal_set.goals
        rows: list[dict] = []
        paths: dict[int, list] = {}
        plotted = set(np.linspace(0, n - 1, min(PLOTTED, n)).round().astype(int).tolist())
        started = time.monotonic()
        for b0 in range(0, n, worlds):
            ids = np.arange(b0, min(n, b0 + worlds))
            pad = np.concatenate([ids, np.full(worlds - len(ids), ids[-1])])     # spare worlds repeat the last goal
            obs = env.reset_on({"frame": drawn["frame"][pad], "skill": drawn["skill"][pad]})
            bob = env.bob_state()
            pelvis = np.array(bob["root_pos"])
            heading0 = heading(bob["root_quat"])
            yaw = heading0 + drawn["bearing"][pad]
            d = drawn["distance"][pad]
            goal = pelvis[:, :2] + d[:, None] * np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
            task.hold_goals(np.arange(worlds), goal)
            obs = env.observe()
            limit = np.array([rules.time_limit(x) for x in d])
            batch = _Batch(d, limit, pelvis, goal, radius, stop, dt, np.isin(pad, list(plotted)) &
                           (np.arange(worlds) < len(ids)))
            k, last_log = 0, time.monotonic()
            while not batch.finished(k * dt):
                obs = np.where(np.isfinite(obs).all(axis=1, keepdims=True), obs, 0.0)    # an ended world's
                obs, _, _, info = env.step(policy.act(obs), auto_reset=False)
                k += 1
                bob = env.bob_state()
                speed = np.linalg.norm(bob["root_lin_vel"][:, :2], axis=1)
                batch.step(k * dt, np.array(bob["root_pos"]), info["fell"], info["nan"], speed)
                if time.monotonic() - last_log > 10:
                    last_log = time.monotonic()
                    o = batch.outcome[:len(ids)]
                    log(f"[eval-navigate] goals {b0 + 1}-{b0 + len(ids)} of {n}: {k * dt:.1f} simulated s, "
                        f"{int((o != '').sum())} decided ({int((o == 'success').sum())} success, "
                        f"{int((o == 'fall').sum())} falls), {time.monotonic() - started:.0f} s")
            for j, i in enumerate(ids):
                rows.append(_row(int(i), j, drawn, goal, pelvis, heading0, batch, env.reference.skill_set.skills))
                if int(i) in plotted:
                    paths[int(i)] = np.round(np.array(batch.paths[j])[::3] - pelvis[j, :2], 3).tolist()
            log(f"[eval-navigate] goals {b0 + 1}-{b0 + len(ids)} of {n} done: {k * dt:.1f} simulated s, "
                f"{time.monotonic() - started:.0f} s")
    finally:
        env.close()
    training = meta.get("training", {})
    result = {"policy": str(folder), "name": meta.get("name"), "kind": nav.kind, "dataset": nav.dataset,
              "seed": training.get("seed"), "samples": training.get("samples"),
              "iterations": training.get("iterations"),
              "set": {**asdict(goal_set), "distance": [float(v) for v in goal_set.distance],
                      "bearing": "U[-180, 180) deg from Bob's heading", "starts": "the dataset's clips and frames, "
                      "uniformly", "radius_m": radius, "time_limit": f"d / {rules.pace} m/s + {rules.slack} s"},
              "stop_rule": asdict(stop), "worlds": worlds, "wall_s": round(time.monotonic() - started, 1),
              "summary": summarise(rows, stop), "goals": rows,
              "paths": {str(k): v for k, v in sorted(paths.items())}}
    return result


def _row(i: int, j: int, drawn: dict, goal, pelvis, heading0, batch: _Batch, skills) -> dict:
    success = batch.outcome[j] == "success"
    return {"goal": i, "distance_m": round(float(drawn["distance"][i]), 3),
            "bearing_deg": round(math.degrees(float(drawn["bearing"][i])), 2),
            "start": {"skill": skills[int(drawn["skill"][i])], "frame": int(drawn["frame"][i])},
            "start_xy": np.round(pelvis[j, :2], 3).tolist(),
            "start_heading_deg": round(math.degrees(float(heading0[j])), 2), "goal_xy": np.round(goal[j], 3).tolist(),
            "time_limit_s": round(float(batch.limit[j]), 3), "outcome": str(batch.outcome[j]),
            "time_s": round(float(batch.t_end[j]), 3), "path_m": round(float(batch.path[j]), 3),
            "speed_after_m_s": round(float(batch.speed_after[j]), 3) if success else None,
            "stayed": bool(batch.stayed[j]) if success else None,
            "fell_after": bool(batch.fell_after[j]) if success else None}


def wilson(k: int, n: int) -> list:
    """The 95 % Wilson score interval of k successes in n."""
    from scipy.stats import binomtest

    if n == 0:
        return [None, None]
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=0.95, method="wilson")
    return [round(float(ci.low), 4), round(float(ci.high), 4)]


def quantiles(values) -> dict:
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    if not len(v):
        return {"median": None, "p90": None}
    return {"median": round(float(np.median(v)), 3), "p90": round(float(np.percentile(v, 90)), 3)}


def summarise(rows: list[dict], stop: StopRule = StopRule()) -> dict:
    n = len(rows)
    count = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    ok = [r for r in rows if r["outcome"] == "success"]
    stopped = [r for r in ok if r["speed_after_m_s"] is not None and r["speed_after_m_s"] < stop.stopped_speed]
    return {"goals": n,
            "success": {"count": count["success"], "rate": round(count["success"] / n, 4),
                        "wilson95": wilson(count["success"], n)},
            "fall": {"count": count["fall"], "rate": round(count["fall"] / n, 4), "wilson95": wilson(count["fall"], n)},
            "timeout": count["timeout"], "nan": count["nan"],
            "time_to_success_s": quantiles(r["time_s"] for r in ok),
            "path_m": quantiles(r["path_m"] for r in ok),
            "path_over_distance": quantiles(r["path_m"] / r["distance_m"] for r in ok if r["distance_m"] > 1.0),
            "stop": {"successes": len(ok), "speed_after_m_s": quantiles(r["speed_after_m_s"] for r in ok),
                     "stopped": len(stopped), "stayed_within_radius": sum(bool(r["stayed"]) for r in ok),
                     "fell_after": sum(bool(r["fell_after"]) for r in ok)}}


def describe(result: dict) -> str:
    """One paragraph of the result, for people."""
    s, st = result["summary"], result["summary"]["stop"]
    lo, hi = s["success"]["wilson95"]
    text = (f"{result['set']['name']} goals ({result['set']['distance'][0]:g}-{result['set']['distance'][1]:g} m): "
            f"success {s['success']['count']} of {s['goals']} ({s['success']['rate']:.3f}, 95 % {lo:.3f}-{hi:.3f}), "
            f"falls {s['fall']['count']}, timeouts {s['timeout']}")
    if s["time_to_success_s"]["median"] is not None:
        t = s["time_to_success_s"]
        text += f"; time to success median {t['median']:.1f} s (p90 {t['p90']:.1f})"
    if st["successes"]:
        text += (f"; stops at the goal: {st['stayed_within_radius']} of {st['successes']} stay within the radius "
                 f"{result['stop_rule']['hold_s']:g} s, {st['stopped']} below {result['stop_rule']['stopped_speed']:g} "
                 f"m/s {result['stop_rule']['speed_after_s']:g} s after")
    return text


def plot(result: dict, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from bob_sim.evaluation.navigate_plot import OUTCOME_COLOR

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.4), dpi=100)
    rows = {r["goal"]: r for r in result["goals"]}
    radius = result["set"]["radius_m"]
    for key, pts in result["paths"].items():
        r = rows[int(key)]
        turn = -math.radians(r["start_heading_deg"])          # Bob's start heading onto +x
        c, s = math.cos(turn), math.sin(turn)
        xy = np.asarray(pts, dtype=float).reshape(-1, 2) @ np.array([[c, s], [-s, c]])
        b = math.radians(r["bearing_deg"])
        g = r["distance_m"] * np.array([math.cos(b), math.sin(b)])
        color = OUTCOME_COLOR.get(r["outcome"], "tab:blue")
        ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.0)
        ax.add_patch(Circle(tuple(g), radius, color=color, alpha=0.35, lw=0))
        ax.annotate(f"{r['goal']} {r['outcome']}", tuple(g), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.plot([0], [0], "ko", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_xlabel("m ahead of Bob's start")
    ax.set_ylabel("m left of it")
    ax.set_title(f"{len(result['paths'])} goals' pelvis paths from above", fontsize=10)
    lo, hi = result["set"]["distance"]
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, 8)
    d = np.array([r["distance_m"] for r in result["goals"]])
    bottom = np.zeros(len(edges) - 1)
    for outcome in OUTCOMES:
        h, _ = np.histogram(d[[r["outcome"] == outcome for r in result["goals"]]], bins=edges)
        if h.any():
            bx.bar(edges[:-1], h, width=np.diff(edges), bottom=bottom, align="edge", label=outcome,
                   color=OUTCOME_COLOR.get(outcome, "tab:purple"), edgecolor="white")
            bottom += h
    won = np.histogram(d[[r["outcome"] == "success" for r in result["goals"]]], bins=edges)[0]
    for x, w, total, ok in zip(edges[:-1], np.diff(edges), bottom, won):
        if total:
            bx.annotate(f"{ok / total:.2f}", (x + w / 2, total), ha="center", va="bottom", fontsize=7)
    bx.yaxis.get_major_locator().set_params(integer=True)
    bx.set_xlabel("goal distance (m); above each bar its success rate")
    bx.set_ylabel("goals")
    bx.legend(fontsize=8)
    s = result["summary"]
    bx.set_title(f"success {s['success']['rate']:.2f} (95 % {s['success']['wilson95'][0]:.2f}-"
                 f"{s['success']['wilson95'][1]:.2f}), falls {s['fall']['rate']:.2f}", fontsize=10)
    fig.suptitle(f"{result['name']} ({result['kind']}), {result['samples']} samples: {result['set']['name']} goals, "
                 f"seed {result['set']['seed']}", fontsize=11)
    return save_figure(fig, path)


def save_figure(fig, path: Path) -> Path:
    """Lay a figure out, write it (its folder made) and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def set_parser(verb: str, doc: str, policy: str, items: str, sets: dict) -> argparse.ArgumentParser:
    """The arguments a fixed-set evaluation of a prior takes (`./bob eval-navigate`,
    `./bob eval-strike`): the policy, the set (`sets`: name -> distances) or its
    distances, how many `items` (goals, targets), the set's seed, worlds, threads, out."""
    parser = argparse.ArgumentParser(prog=f"bob {verb}", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", help=f"{policy}'s checkpoint folder or a shipped policy's name")
    parser.add_argument("--set", choices=sorted(sets), default="close",
                        help=" or ".join(f"{k} ({a:g}-{b:g} m)" for k, (a, b) in sorted(sets.items())) + f" {items}")
    parser.add_argument("--distance", type=float, nargs=2, default=None, metavar=("A", "B"),
                        help=f"{items[:-1]} distances U[A, B] m instead of the set's")
    parser.add_argument(f"--{items}", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0, help="the evaluation set's seed")
    parser.add_argument("--worlds", type=int, default=200, help="Bobs stepped together")
    parser.add_argument("--threads", type=int, default=0, help="physics and torch threads (0: the machine's)")
    parser.add_argument("-o", "--out", type=Path, default=None,
                        help=f"folder (default: runs/{verb.replace('-', '_')}/<policy>/<set>)")
    return parser


def main(argv: Optional[list[str]] = None) -> int:
    args = set_parser("eval-navigate", __doc__, "a navigate policy", "goals", SETS).parse_args(argv)
    from ..checkpoints.library import resolve_policy
    try:
        folder = resolve_policy(args.policy)
        goal_set = GoalSet(args.set, args.goals, tuple(args.distance) if args.distance else SETS[args.set], args.seed)
        result = evaluate_navigate(folder, goal_set, args.worlds, args.threads,
                                   log=lambda m: print(m, file=sys.stderr, flush=True))
    except (CheckpointError, ValueError) as exc:
        print(f"bob eval-navigate: {exc}", file=sys.stderr)
        return 2
    write_report(args.out or Path("runs") / "eval_navigate" / run_name(folder) / args.set, "navigate_eval", result,
                 plot, describe, ("goals", "paths"))
    return 0


def run_name(folder: Path) -> str:
    """A checkpoint folder's name for an output folder: a run's `latest` by its run's name."""
    folder = Path(folder)
    return folder.parent.name if folder.name == "latest" else folder.name


def write_report(out: Path, stem: str, result: dict, plot: Callable, describe: Callable, hide: tuple) -> None:
    """An evaluation's OUT/STEM.json and OUT/STEM.png; its summary (less `hide`) and
    description printed, then where the files are."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2) + "\n")
    picture = plot(result, out / f"{stem}.png")
    print(json.dumps({k: v for k, v in result.items() if k not in hide}, indent=2))
    print(describe(result))
    print(f"json    {out / f'{stem}.json'}\nplot    {picture}")


if __name__ == "__main__":
    sys.exit(main())
