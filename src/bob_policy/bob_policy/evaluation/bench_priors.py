"""`./bob bench priors RUN_DIR ...`: AMP against APP on the navigate task, the original's Table 1
(or on walk-and-strike, issue 19's).

Each RUN_DIR is a navigate run folder (`./bob train src/bob_policy/config/train/
navigate_amp.yaml` or navigate_app.yaml, any seed), finished or still training; its
method (AMP or APP) and seed are read from its checkpoint's metadata. The runs may
instead be walk-and-strike ones (strike_amp.yaml, strike_app.yaml: task walk_strike),
all of one task: their evaluation is then `./bob eval-strike`'s on its target sets
(close 1-15 m, far 25-30 m), success a hit, and there are no original's numbers beside
them. For each run:
- curve: every snapshot (OUT/snapshots/samples_N, `run.snapshot_every_samples`) and
  the latest checkpoint on the fixed close-goal set (2-15 m; `--curve-goals`, 50, of
  `./bob eval-navigate`'s set), success against samples;
- convergence: the first point of the curve at `--converged` (0.9) close success or
  more: its samples and PPO iterations, or "not reached" with the best so far;
- final: the latest checkpoint on `--final-goals` (200) close and 200 far (25-30 m)
  goals: success and fall rates.
Over the seeds of each method: means with 95 % t-intervals (with one seed there is no
interval, and the table says so), beside the original's numbers. Every evaluation is
cached as JSON beside its checkpoint (or under `--cache DIR`), keyed by the goal set
and the checkpoint's samples and weights, so a rerun evaluates only what is new; the
latest checkpoint of a run still training is copied whole before it is judged.
Writes the JSON (default results/bench_priors.json), the curves (bench_priors.png
beside it) and the table (bench_priors.md), and prints the table.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from bob_description.results import write_results

from ..checkpoints.checkpoint import DISCRIMINATOR, META, WEIGHTS, CheckpointError, read_meta, snapshots
from .navigate_eval import GoalSet, evaluate_navigate, save_figure
from .strike_eval import TargetSet, evaluate_strike

METHODS = ("amp", "app")
# Issue 18's Table 1 of the original (iterations at about 4,096 samples each).
ORIGINAL = {"amp": {"iterations": 22500, "far": 0.85, "close": 0.9},
            "app": {"iterations": 20000, "far": 0.75, "close": 1.0}}
ORIGINAL_SAMPLES_PER_ITERATION = 4096


@dataclass(frozen=True)
class Bench:
    """A task the benchmark takes runs of: its evaluation, its sets and what success is."""
    task: str                 # the runs' one env task
    sets: type                # its evaluation sets (GoalSet, TargetSet: .named(name, n, seed))
    evaluate: Callable        # (folder, set, worlds, threads, log=) -> result
    success: str              # the summary's key of success (its count, rate, wilson95)
    time: str                 # the summary's key of the time to success
    items: str                # what a set holds: "goals", "targets"
    verb: str                 # the evaluation's cache files: <verb>_<set>_<n>_seed<seed>.json
    title: str
    original: Optional[dict]  # the original's numbers per method, where there are any
    configs: str


BENCHES = {
    "navigate": Bench("navigate", GoalSet, evaluate_navigate, "success", "time_to_success_s", "goals",
                      "eval_navigate", "Navigate", ORIGINAL, "navigate_amp.yaml and navigate_app.yaml"),
    "walk_strike": Bench("walk_strike", TargetSet, evaluate_strike,
                         "hit", "time_to_hit_s", "targets", "eval_strike", "Walk and strike", None,
                         "strike_amp.yaml and strike_app.yaml"),
}


def bench_of(item_set) -> Bench:
    """The task an evaluation set is of."""
    return next(b for b in BENCHES.values() if isinstance(item_set, b.sets))


def _size(item_set) -> int:
    return item_set.goals if isinstance(item_set, GoalSet) else item_set.targets


class BenchError(ValueError):
    """A run folder the benchmark cannot use: the message says why."""


def _sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _stable_copy(folder: Path, into: Path, tries: int = 10) -> Path:
    """A whole copy of a checkpoint folder another process may be rewriting (a run's
    latest): policy.json is written after the weights, so a copy is taken as whole where
    no file changed while it was copied and policy.json is not older than the weights."""
    names = (WEIGHTS, DISCRIMINATOR, META)
    for _ in range(tries):
        before = {n: (folder / n).stat().st_mtime_ns for n in names if (folder / n).exists()}
        if into.exists():
            shutil.rmtree(into)
        into.mkdir(parents=True)
        for n in before:
            shutil.copy2(folder / n, into / n)
        after = {n: (folder / n).stat().st_mtime_ns for n in names if (folder / n).exists()}
        if before == after and before.get(META, 0) >= before.get(WEIGHTS, 0):
            return into
        time.sleep(1.0)
    raise BenchError(f"{folder}: kept changing while it was copied ({tries} tries)")


# What a cached evaluation was judged by; a change to it evaluates every checkpoint
# again. 2: the goal distance a policy sees is capped at its task's seen_distance.
JUDGED_BY = 2


class Evaluations:
    """Evaluations of checkpoints, cached as JSON beside each (or under `cache`)."""

    def __init__(self, worlds: int, threads: int, cache: Optional[Path], log: Callable[[str], None]):
        self.worlds, self.threads, self.cache, self.log = worlds, threads, cache, log
        self.computed = self.reused = 0

    def _cache_path(self, folder: Path, goal_set) -> Path:
        name = f"{bench_of(goal_set).verb}_{goal_set.name}_{_size(goal_set)}_seed{goal_set.seed}.json"
        if self.cache is None:
            return folder / name
        return self.cache / folder.parents[1 if folder.parent.name == "snapshots" else 0].name / folder.name / name

    def get(self, folder: Path, goal_set) -> dict:
        """The evaluation of the checkpoint in `folder` on `goal_set` (a GoalSet or a TargetSet)."""
        folder = Path(folder)
        bench = bench_of(goal_set)
        with tempfile.TemporaryDirectory(prefix="bench_priors_") as tmp:
            judged = _stable_copy(folder, Path(tmp) / "ckpt") if folder.name == "latest" else folder
            meta = read_meta(judged)
            key = {"set": {**asdict(goal_set), **{k: [float(v) for v in getattr(goal_set, k)]
                                                   for k in ("distance", "height") if hasattr(goal_set, k)}},
                   "samples": meta.get("training", {}).get("samples"), "weights_sha256": _sha(judged / WEIGHTS),
                   "judged_by": JUDGED_BY}
            path = self._cache_path(folder, goal_set)
            if path.exists():
                try:
                    cached = json.loads(path.read_text())
                    if cached.get("key") == key:
                        self.reused += 1
                        return cached["result"]
                except (json.JSONDecodeError, AttributeError):
                    pass                 # unreadable: evaluated again and rewritten
            self.log(f"[bench priors] {folder} ({key['samples']} samples): {_size(goal_set)} {goal_set.name} "
                     f"{bench.items}")
            result = bench.evaluate(judged, goal_set, self.worlds, self.threads, log=self.log)
        result["policy"] = str(folder)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp_path = path.with_suffix(".json.tmp")
        tmp_path.write_text(json.dumps({"key": key, "result": result}) + "\n")
        tmp_path.replace(path)
        self.computed += 1
        return result


def run_points(run: Path) -> tuple[dict, list[Path]]:
    """A run's metadata (its latest checkpoint's) and its checkpoints in samples order:
    its snapshots, then latest where it is newer (`run_task` says which task)."""
    run = Path(run)
    kept = snapshots(run)
    latest = run / "latest"
    if not (latest / META).exists() and not kept:
        raise BenchError(f"{run}: no checkpoint (neither latest/{META} nor snapshots/samples_N); is it a run folder "
                         "of ./bob train?")
    try:
        meta = read_meta(latest if (latest / META).exists() else kept[max(kept)])
    except CheckpointError as exc:
        raise BenchError(f"{run}: {exc}") from None
    kind = (meta.get("adversarial") or {}).get("kind")
    tasks = [t.get("kind") for t in meta.get("config", {}).get("env", {}).get("tasks") or []]
    if kind not in METHODS or len(tasks) != 1 or tasks[0] not in BENCHES:
        raise BenchError(f"{run}: not an AMP or APP navigate run, nor a walk-and-strike one (adversarial kind "
                         f"{kind!r}, tasks {tasks}); bench priors compares runs of "
                         f"{' or of '.join(b.configs for b in BENCHES.values())}")
    points = [kept[s] for s in sorted(kept)]
    samples = int(meta.get("training", {}).get("samples", 0))
    if (latest / META).exists() and (not kept or samples > max(kept)):
        points.append(latest)
    return meta, points


def run_task(meta: dict) -> str:
    """The one env task of a run's checkpoint metadata (run_points has checked it)."""
    return meta["config"]["env"]["tasks"][0]["kind"]


def bench_run(run: Path, evals: Evaluations, curve, close, far, converged: float) -> dict:
    meta, points = run_points(run)
    bench = bench_of(curve)
    if run_task(meta) != bench.task:
        raise BenchError(f"{run}: a {run_task(meta)} run among {bench.task} runs; bench priors compares the runs "
                         "of one task at a time")
    ok = bench.success
    rows = []
    for folder in points:
        r = evals.get(folder, curve)
        rows.append({"checkpoint": str(folder), "samples": r["samples"], "iterations": r["iterations"],
                     "success": r["summary"][ok]["rate"], "wilson95": r["summary"][ok]["wilson95"],
                     "fall": r["summary"]["fall"]["rate"]})
    first = next((p for p in rows if p["success"] >= converged), None)
    best = max(rows, key=lambda p: (p["success"], -p["samples"]))
    final = {}
    for goal_set in (close, far):
        r = evals.get(points[-1], goal_set)
        s = r["summary"]
        final[goal_set.name] = {"success": s[ok]["rate"], "wilson95": s[ok]["wilson95"],
                                "fall": s["fall"]["rate"], bench.items: s[bench.items], "timeout": s["timeout"],
                                "time_to_success_s": s[bench.time],
                                **({"stop": s["stop"]} if "stop" in s else {"failed": s["failed"],
                                                                            "by_distance": s["by_distance"]})}
    t = meta.get("training", {})
    return {"run": str(run), "task": bench.task, "method": meta["adversarial"]["kind"], "seed": t.get("seed"),
            "name": meta.get("name"),
            "samples": t.get("samples"), "iterations": t.get("iterations"), "final_checkpoint": str(points[-1]),
            "curve": rows,
            "convergence": ({"reached": True, "samples": first["samples"], "iterations": first["iterations"]}
                            if first else {"reached": False, "best": best["success"], "best_samples": best["samples"]}),
            "final": final}


def mean_interval(values: list) -> dict:
    """Mean over seeds and its 95 % t-interval (none with one seed)."""
    from scipy.stats import t as student

    v = np.asarray(values, dtype=float)
    if not len(v):
        return {"n": 0, "mean": None, "ci95": None}
    mean = float(v.mean())
    if len(v) < 2:
        return {"n": 1, "mean": mean, "ci95": None}
    half = float(student.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return {"n": len(v), "mean": mean, "ci95": [mean - half, mean + half]}


def table(runs: list[dict], converged: float, original: Optional[dict] = ORIGINAL) -> dict:
    """Per method: Table 1's rows over its seeds (beside `original`'s numbers, where given)."""
    out = {}
    for method in METHODS:
        mine = [r for r in runs if r["method"] == method]
        if not mine:
            continue
        reached = [r["convergence"] for r in mine if r["convergence"]["reached"]]
        out[method] = {
            "seeds": sorted(r["seed"] for r in mine), "runs": [r["run"] for r in mine],
            "converged_runs": len(reached),
            "samples_to_convergence": mean_interval([c["samples"] for c in reached]),
            "iterations_to_convergence": mean_interval([c["iterations"] for c in reached]),
            "best_close_if_not_converged": [r["convergence"]["best"] for r in mine if not r["convergence"]["reached"]],
            "close_success": mean_interval([r["final"]["close"]["success"] for r in mine]),
            "far_success": mean_interval([r["final"]["far"]["success"] for r in mine]),
            "close_falls": mean_interval([r["final"]["close"]["fall"] for r in mine]),
            "far_falls": mean_interval([r["final"]["far"]["fall"] for r in mine]),
            "samples_trained": mean_interval([r["samples"] for r in mine]),
            "original": ({**original[method],
                          "samples": original[method]["iterations"] * ORIGINAL_SAMPLES_PER_ITERATION}
                         if original else None),
        }
    return out


def _fmt(m: dict, scale: float = 1.0, digits: int = 2, unit: str = "") -> str:
    if m["mean"] is None:
        return "-"
    text = f"{m['mean'] / scale:.{digits}f}{unit}"
    if m["ci95"] is None:
        return text
    lo, hi = (v / scale for v in m["ci95"])
    return f"{text} [{lo:.{digits}f}, {hi:.{digits}f}]"


def markdown(tab: dict, converged: float, close, far) -> str:
    bench = bench_of(close)
    methods = [m for m in METHODS if m in tab]
    has_original = bench.original is not None
    head = "| | " + " | ".join(f"{m.upper()} (ours)" + (f" | {m.upper()} (original)" if has_original else "")
                               for m in methods) + " |"
    lines = [head, "|---|" + ("---|---|" if has_original else "---|") * len(methods)]
    word = "success" if bench.success == "success" else "hit rate"

    def row(label, ours, original):
        lines.append(f"| {label} | " + " | ".join(ours(tab[m]) + (f" | {original(tab[m]['original'])}"
                                                                  if has_original else "")
                                                  for m in methods) + " |")

    def conv(key, scale, digits, unit, best=False):
        def text(t):
            n, k = len(t["seeds"]), t["converged_runs"]
            if k == n:
                return _fmt(t[key], scale, digits, unit)
            missed = f"not reached by {n - k} of {n} seed{'s' if n > 1 else ''}"
            if best:
                missed += f" (best close {word} so far: " + ", ".join(
                    f"{b:.2f}" for b in t["best_close_if_not_converged"]) + ")"
            return missed + (f"; the others {_fmt(t[key], scale, digits, unit)}" if k else "")
        return text

    def seeds(t):
        return ", ".join(str(s) for s in t["seeds"]) + (" (one seed: no interval over seeds)"
                                                        if len(t["seeds"]) == 1 else "")

    row("seeds", seeds, lambda o: "-")
    row(f"samples to convergence (first close {word} >= {converged:g})",
        conv("samples_to_convergence", 1e6, 1, " M", best=True), lambda o: f"about {o['samples'] / 1e6:.0f} M")
    row("iterations to convergence", conv("iterations_to_convergence", 1, 0, ""),
        lambda o: f"about {o['iterations']:,}")
    row(f"{word}, close {bench.items} ({close.distance[0]:g}-{close.distance[1]:g} m, {_size(close)})",
        lambda t: _fmt(t["close_success"]), lambda o: f"{o['close']}")
    row(f"{word}, far {bench.items} ({far.distance[0]:g}-{far.distance[1]:g} m, {_size(far)})",
        lambda t: _fmt(t["far_success"]), lambda o: f"{o['far']}")
    row(f"falls, close / far {bench.items}", lambda t: f"{_fmt(t['close_falls'])} / {_fmt(t['far_falls'])}",
        lambda o: "-")
    row("samples trained", lambda t: _fmt(t["samples_trained"], 1e6, 1, " M"), lambda o: "-")
    note = ("Means over seeds, [95 % t-interval]; convergence is judged on the learning curve's "
            "evaluations" + ("; the original's samples are its iterations x 4,096." if has_original else
                             f"; {bench.title.lower()}: no original's numbers to set beside these."))
    return "\n".join(lines) + "\n\n" + note + "\n"


def plot_curves(runs: list[dict], path: Path, converged: float, curve) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"amp": "tab:blue", "app": "tab:orange"}
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    for method in METHODS:
        mine = [r for r in runs if r["method"] == method]
        curves = []
        for r in mine:
            x = np.array([p["samples"] for p in r["curve"]], dtype=float)
            y = np.array([p["success"] for p in r["curve"]])
            curves.append((x, y))
            ax.plot(x / 1e6, y, color=colors[method], lw=0.8, alpha=0.5, marker="o", ms=3)
        if curves:
            lo, hi = max(c[0][0] for c in curves), min(c[0][-1] for c in curves)
            grid = np.unique(np.concatenate([c[0] for c in curves]))
            grid = grid[(grid >= lo) & (grid <= hi)]
            if len(grid):
                mean = np.mean([np.interp(grid, x, y) for x, y in curves], axis=0)
                ax.plot(grid / 1e6, mean, color=colors[method], lw=2.5,
                        label=f"{method.upper()}: mean of {len(curves)} seed{'s' if len(curves) > 1 else ''}")
    ax.axhline(converged, color="gray", ls="--", lw=0.8, label=f"convergence ({converged:g})")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlim(left=0)
    ax.set_xlabel("samples (M)")
    bench = bench_of(curve)
    word = "success" if bench.success == "success" else "hit rate"
    ax.set_ylabel(f"{word}, close {bench.items} ({_size(curve)}, {curve.distance[0]:g}-{curve.distance[1]:g} m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{bench.title}: close-{bench.items[:-1]} {word} against samples (thin: each seed)", fontsize=10)
    return save_figure(fig, path)


def runs_task(runs: list[Path]) -> Bench:
    """The one task of all `runs` (a BenchError where a run is not a prior's of a task the
    benchmark knows, or the runs are of several)."""
    tasks = {Path(r): run_task(run_points(Path(r))[0]) for r in runs}
    if len(set(tasks.values())) > 1:
        raise BenchError("runs of several tasks (" + ", ".join(f"{r}: {t}" for r, t in tasks.items()) +
                         "); bench priors compares the runs of one task at a time")
    return BENCHES[next(iter(tasks.values()))]


def bench_priors(runs: list[Path], curve, close, far, converged: float = 0.9,
                 worlds: int = 200, threads: int = 0, cache: Optional[Path] = None,
                 log: Callable[[str], None] = print) -> dict:
    """Table 1 over `runs` (all of the task of the sets: GoalSets for navigate runs,
    TargetSets for walk-and-strike ones)."""
    bench = bench_of(curve)
    evals = Evaluations(worlds, threads, cache, log)
    results = [bench_run(Path(r), evals, curve, close, far, converged) for r in runs]
    tab = table(results, converged, bench.original)
    return {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "task": bench.task, "converged_at": converged,
            "sets": {s.name if s is not curve else "curve": {**asdict(s), **{k: list(getattr(s, k)) for k in
                                                                               ("distance", "height")
                                                                               if hasattr(s, k)}}
                     for s in (curve, close, far)},
            "table": tab, "markdown": markdown(tab, converged, close, far), "runs": results,
            "evaluations": {"computed": evals.computed, "cached": evals.reused},
            "missing": [m for m in METHODS if m not in tab]}


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bench priors", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR",
                        help="navigate run folders (AMP and APP), or walk-and-strike ones")
    parser.add_argument("--curve-goals", type=int, default=50,
                        help="close goals (or targets) per learning-curve point")
    parser.add_argument("--final-goals", type=int, default=200,
                        help="close and far goals (or targets) for the final checkpoint")
    parser.add_argument("--seed", type=int, default=0, help="the evaluation sets' seed")
    parser.add_argument("--converged", type=float, default=0.9, help="close success that counts as converged")
    parser.add_argument("--worlds", type=int, default=200, help="Bobs stepped together")
    parser.add_argument("--threads", type=int, default=0, help="physics and torch threads (0: the machine's)")
    parser.add_argument("--cache", type=Path, default=None,
                        help="keep the evaluations' JSON under this folder instead of beside each checkpoint")
    parser.add_argument("--out", type=Path, default=Path("results") / "bench_priors.json")
    args = parser.parse_args(argv)
    log = lambda m: print(m, file=sys.stderr, flush=True)       # noqa: E731
    try:
        sets = runs_task(args.runs).sets
        curve = sets.named("close", args.curve_goals, args.seed)
        close = sets.named("close", args.final_goals, args.seed)
        far = sets.named("far", args.final_goals, args.seed)
        result = bench_priors(args.runs, curve, close, far, args.converged, args.worlds, args.threads, args.cache,
                              log)
    except (BenchError, CheckpointError, ValueError, OSError) as exc:
        print(f"bob bench priors: {exc}", file=sys.stderr)
        return 2
    picture = plot_curves(result["runs"], args.out.with_suffix(".png"), args.converged, curve)
    result["plot"] = str(picture)
    write_results(args.out, result)
    args.out.with_suffix(".md").write_text(result["markdown"])
    print(result["markdown"])
    if result["missing"]:
        print(f"(no runs of {', '.join(m.upper() for m in result['missing'])} given)")
    print(f"evaluations: {result['evaluations']['computed']} computed, {result['evaluations']['cached']} cached")
    print(f"json    {args.out}\nplot    {picture}\ntable   {args.out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
