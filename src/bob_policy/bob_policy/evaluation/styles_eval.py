"""`./bob eval-styles POLICY`: a multi-skill policy's skills, switches and recognition.

Deterministic: the training env's own multi-clip core (bob_sim.envs.imitation with the
policy's `env.selector`) runs `--worlds` Bobs in full physics, the policy acting with its
mean, and makes the selection changes itself as training does: each selection held
U[`--hold`] s (2-4 s), then another skill of the set, uniformly, on the frame of its clip
nearest Bob's pose, placed on him. It runs until at least `--changes` changes (300) have
been made, then long enough for the last ones to play out; a Bob who falls starts again
(reference state initialisation), which is not a change. Every run with the same
arguments is the same.

Measured (times from each selection's start; bob_sim.evaluation.timeline.SwitchRule):
- per skill: root-relative and global tracking error against the selected clip from
  1 s after each change (or start), survival (selections without a fall), completion
  (the share of its selections that played the skill through with no fall: a one-shot
  clip to its end, a looping one, as the flips are, for a whole cycle; selections held
  under a cycle with no fall are not counted); beside it the skill's specialist (a
  shipped single-clip policy of the same clip) and its own `./bob eval` error, and
  the ratio;
- per change: falls within 2 s, the time until the tracking error settled; the same
  per ordered pair of skills (every pair is reported; a missing one is listed);
- recognition: over 1 s windows from 1 s after each change, whether the clip nearest
  Bob's motion (bob_policy.evaluation.recognition: the smallest phase-matched error among the
  set's clips) is the selected one: the fraction and the confusion matrix (rows: the
  selected skill, columns: the recognised one).
The targets (`--max-error-cm` ...; the issue's for walk_styles by default) are checked
and reported. Writes OUT/styles.json and OUT/styles.png; `--record` stores the summary
in the policy's policy.json (metrics.styles).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from bob_sim.envs.matching import local_bodies
from bob_sim.evaluation.timeline import Selection, SwitchRule, measure_selections, styles_summary

from ..checkpoints.checkpoint import META, CheckpointError, read_meta
from ..skills.styles import StylesError, check_skill_set, policy_skill_set
from .recognition import ClipRecognizer

LONG = 1e6      # s: episodes that only a fall ends


@dataclass(frozen=True)
class StylesEvalConfig:
    changes: int = 300                  # at least this many selection changes
    hold_s: tuple = (2.0, 4.0)          # each selection held U[a, b] s
    worlds: int = 30                    # Bobs stepped together
    window_s: float = 1.0               # recognition windows
    seed: int = 0
    # Simulated s per world at most (None: three times what the changes take on average,
    # plus a hold): a policy that falls at once makes few changes, and the run stops there.
    max_seconds: Optional[float] = None

    @property
    def limit_s(self) -> float:
        if self.max_seconds is not None:
            return self.max_seconds
        return 3 * self.changes * (self.hold_s[0] + self.hold_s[1]) / 2 / self.worlds + self.hold_s[1]

    def __post_init__(self):
        lo, hi = self.hold_s
        if not (self.changes >= 1 and self.worlds >= 1 and 0 < lo <= hi and self.window_s > 0):
            raise ValueError(f"eval-styles: changes >= 1, worlds >= 1, 0 < hold a <= b, window > 0; got {self}")


@dataclass(frozen=True)
class StylesTargets:
    """The issue's targets for walk_styles (acrobatics: --max-error-cm 10, completion)."""
    max_error_cm: float = 5.0           # each skill, root-relative
    max_specialist_ratio: float = 1.5   # each skill's error over its specialist's
    max_fall_rate: float = 0.01         # changes followed by a fall within the window
    max_settle_s: float = 1.0           # the error settled within this after a change ...
    min_settled: float = 0.99           # ... for this share of the changes (a fall: not settled)
    min_recognition: float = 0.95
    # Selections played through without a fall (a one-shot clip to its end, a loop for a
    # cycle): the acrobatics' target (0.9), not the walk styles' (None: not checked).
    min_completion: Optional[float] = None


def evaluate_styles(folder: Path, cfg: StylesEvalConfig = StylesEvalConfig(), rule: SwitchRule = SwitchRule(),
                    targets: StylesTargets = StylesTargets(), log=print) -> dict:
    from bob_sim.envs.imitation import ImitationEnv

    from ..checkpoints.policy import LoadedPolicy, policy_env_config

    meta = read_meta(folder)
    block = policy_skill_set(meta, str(folder))
    selector = {**(meta["config"]["env"].get("selector") or {}), "hold_s": list(cfg.hold_s)}
    env = ImitationEnv(policy_env_config(meta, num_envs=cfg.worlds, episode_start_s=LONG, episode_end_s=LONG,
                                         seed=cfg.seed, selector=selector))
    env.report_state = True                 # Bob's state after each step, before any reset (info["state"])
    ref = env.reference
    check_skill_set(meta, ref.skill_set, str(folder))      # the set's YAML may have changed since training
    skills = list(block["skills"])
    policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names))
    dt = env.world.control_dt
    started = time.monotonic()
    rec = _Recording()
    obs = env.reset()
    changes, extra, limit = 0, None, int(round(cfg.limit_s / dt))
    while len(rec.skill) < limit:
        frame = ref.frame + 1                               # what this step's frame becomes
        obs, _, done, info = env.step(policy.act(obs))
        s = info["skill"]
        bob = info["state"]
        rec.add(s, info["tracking_error"], info["fell"] | info["nan"], done, info["selection_changed"],
                local_bodies(bob["body_pos"], bob["root_pos"], bob["root_quat"]),
                ~ref.loop[s] & (frame >= ref.num_frames[s] - 1))
        changes += int(info["selection_changed"].sum())
        if extra is None and changes >= cfg.changes:
            extra = int(round(max(cfg.hold_s[1], rule.fall_window_s) / dt))    # let the last ones play out
        elif extra is not None:
            extra -= 1
            if extra <= 0:
                break
    env.close()
    wall = time.monotonic() - started
    steps = len(rec.skill)
    log(f"[eval-styles] {steps} steps x {cfg.worlds} worlds ({steps * dt:.1f} simulated s each) in {wall:.1f} s, "
        f"{changes} changes")
    if changes < cfg.changes:
        log(f"[eval-styles] only {changes} of the {cfg.changes} changes asked for within {cfg.limit_s:.0f} simulated s "
            "per world (Bob fell too often to be handed more): the numbers stand for those")
    t = (np.arange(steps) + 1) * dt
    rows, windows = [], []
    recognizer = ClipRecognizer(ref.tracks)
    arrays = rec.arrays()
    for w in range(cfg.worlds):
        sels, completed = _selections(arrays, w, t, skills)
        falls = t[arrays["fell"][:, w]]
        measured = measure_selections(sels, t, {"global": arrays["global"][:, w] * 100,
                                                "root_relative": arrays["root_relative"][:, w] * 100}, falls, rule)
        for m, ended in zip(measured, completed):
            i = skills.index(m["skill"])
            m["completed"] = _completed(m, ended, bool(ref.loop[i]), ref.num_frames[i] * dt)
            m["world"] = w
        rows += measured
        windows += _windows(measured, arrays["bodies"][:, w], t, recognizer, skills, rule, cfg.window_s)
    summary = styles_summary(rows, skills, rule, settle_within_s=targets.max_settle_s)
    for name, i in zip(skills, range(len(skills))):
        entry = summary["per_skill"][name]
        told = [m["completed"] for m in rows if m["skill"] == name and m["completed"] is not None]
        entry["completed"] = sum(told) / len(told) if told else None
        entry["completed_of"] = len(told)
        entry["specialist"] = specialist(block["clips"][i], entry["tracking_error_cm"])
    result = {
        "policy": str(folder), "skill_set": block.get("name"), "skills": skills, "clips": list(block["clips"]),
        "samples": meta.get("training", {}).get("samples"), "config": asdict(cfg),
        "steps": steps, "simulated_s_per_world": round(steps * dt, 2), "wall_s": round(wall, 1),
        **summary, "recognition": recognition(windows, skills),
    }
    result["targets"] = check_targets(result, targets)
    result["selections"] = rows
    return result


class _Recording:
    """Per step and world: what was imitated, how well, and what became of it."""

    def __init__(self):
        self.skill, self.rr, self.glob, self.fell, self.done, self.changed, self.bodies, self.ended = \
            [], [], [], [], [], [], [], []

    def add(self, skill, err, fell, done, changed, bodies, ended):
        self.skill.append(np.asarray(skill).copy())
        self.rr.append(np.asarray(err["root_relative"]).copy())
        self.glob.append(np.asarray(err["global"]).copy())
        self.fell.append(np.asarray(fell).copy())
        self.done.append(np.asarray(done).copy())
        self.changed.append(np.asarray(changed).copy())
        self.bodies.append(np.asarray(bodies, dtype=np.float32))
        self.ended.append(np.asarray(ended).copy())

    def arrays(self) -> dict:
        return {"skill": np.stack(self.skill), "root_relative": np.stack(self.rr), "global": np.stack(self.glob),
                "fell": np.stack(self.fell), "done": np.stack(self.done), "changed": np.stack(self.changed),
                "bodies": np.stack(self.bodies), "ended": np.stack(self.ended)}


def _selections(a: dict, w: int, t: np.ndarray, skills: list) -> tuple[list[Selection], list[bool]]:
    """World w's selections (a change: taken over from the skill before; a start after a
    fall: not), and whether each played a one-shot clip to its end without a fall. A
    selection's last state is the one after the step that ended it (a fall's, or the last
    before the change); the next one's first comes a step later."""
    out, completed = [], []
    half = 0.5 * (t[1] - t[0]) if len(t) > 1 else 0.0
    start, previous = 0.0, None
    for k in range(len(t)):
        if a["done"][k, w] or a["changed"][k, w] or k == len(t) - 1:
            skill = skills[int(a["skill"][k, w])]
            out.append(Selection(skill, start, float(t[k]) + half, previous))
            completed.append(bool(a["changed"][k, w] and a["ended"][k, w]))
            previous = skill if a["changed"][k, w] and not a["done"][k, w] else None
            start = float(t[k]) + half
    return out, completed


def _completed(m: dict, ended: bool, loop: bool, cycle_s: float) -> Optional[bool]:
    """Whether a selection played its skill through without a fall: a one-shot clip to its
    last frame; a looping one (the flips are) for a whole cycle from where it started.
    None where that cannot be told (a loop held less than a cycle, no fall in it)."""
    if not loop:                     # (Python bools: the JSON report cannot write numpy's)
        return bool(ended and not m["fell"])
    if m["fell"]:
        return bool(m["fell_after_s"] >= cycle_s - 1e-9)
    return True if m["held_s"] >= cycle_s - 1e-9 else None


def _windows(measured: list, bodies: np.ndarray, t: np.ndarray, recognizer: ClipRecognizer, skills: list,
             rule: SwitchRule, window_s: float) -> list[tuple[int, int]]:
    """(selected, recognised) per whole window of `window_s`, from `measure_from_s` after
    each selection's start to its end or fall."""
    out = []
    for m in measured:
        stop = m["start"] + m["fell_after_s"] if m["fell"] else m["end"]
        w0 = m["start"] + rule.measure_from_s
        while w0 + window_s <= stop + 1e-9:
            inside = (t > w0 + 1e-9) & (t <= w0 + window_s + 1e-9)
            if inside.any():
                out.append((skills.index(m["skill"]), recognizer.nearest(bodies[inside])))
            w0 += window_s
    return out


def recognition(windows: list[tuple[int, int]], skills: list) -> dict:
    confusion = np.zeros((len(skills), len(skills)), dtype=int)
    for sel, got in windows:
        confusion[sel, got] += 1
    rows = confusion.sum(1)
    return {"windows": int(confusion.sum()),
            "fraction": float(np.trace(confusion) / confusion.sum()) if confusion.sum() else None,
            "per_skill": {s: (float(confusion[i, i] / rows[i]) if rows[i] else None) for i, s in enumerate(skills)},
            "confusion": {"rows_selected_columns_recognised": skills, "counts": confusion.tolist()}}


def specialist(clip: str, ours: Optional[dict]) -> Optional[dict]:
    """The shipped single-clip imitation policy of `clip` and its own `./bob eval`
    root-relative error (its metadata's or eval.json's), with our error's ratio to it."""
    from ..checkpoints.library import available_policies
    for name, folder in available_policies().items():
        meta = read_meta(folder)
        env = meta.get("config", {}).get("env", {})
        if meta.get("skill_set") or env.get("clip") != clip or env.get("strike") or env.get("tasks"):
            continue
        ev = meta.get("metrics", {}).get("eval")
        if ev is None and (folder / "eval.json").exists():
            ev = json.loads((folder / "eval.json").read_text())
        theirs = (ev or {}).get("tracking_error_cm", {}).get("root_relative")
        ratio = ours["root_relative"] / theirs if ours and theirs else None
        return {"policy": name, "root_relative_cm": theirs, "ratio": ratio}
    return None


def check_targets(r: dict, tg: StylesTargets) -> dict:
    """Each target with the value measured and whether it is met (None: not measured)."""
    out = {}

    def put(key, value, target, ok):
        out[key] = {"value": value, "target": target, "met": None if value is None else bool(ok(value, target))}

    for name, e in r["per_skill"].items():
        err = e["tracking_error_cm"]["root_relative"] if e["tracking_error_cm"] else None
        put(f"{name}.root_relative_cm", err, tg.max_error_cm, lambda v, t: v <= t)
        sp = e.get("specialist") or {}
        put(f"{name}.specialist_ratio", sp.get("ratio"), tg.max_specialist_ratio, lambda v, t: v <= t)
        if tg.min_completion is not None:
            put(f"{name}.completed", e["completed"], tg.min_completion, lambda v, t: v >= t)
    sw = r["switches"]
    put("changes.fall_rate", sw["fall_rate"], tg.max_fall_rate, lambda v, t: v <= t)
    settled = next(v for k, v in sw.items() if k.startswith("settled_within_"))
    put(f"changes.settled_within_{tg.max_settle_s:g}s", settled, tg.min_settled, lambda v, t: v >= t - 1e-12)
    put("recognition.fraction", r["recognition"]["fraction"], tg.min_recognition, lambda v, t: v >= t)
    return out


def plot(result: dict, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    skills = result["skills"]
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), dpi=110)
    ax = axes[0, 0]
    x = np.arange(len(skills))
    for j, (key, label) in enumerate((("root_relative", "root-relative"), ("global", "global"))):
        vals = [(result["per_skill"][s]["tracking_error_cm"] or {}).get(key, np.nan) for s in skills]
        ax.bar(x + (j - 0.5) * 0.38, vals, 0.38, label=label)
    spec = [((result["per_skill"][s].get("specialist") or {}).get("root_relative_cm") or np.nan) for s in skills]
    ax.plot(x - 0.19, spec, "k_", ms=22, mew=2, label="specialist (root-rel.)")
    ax.axhline(result["targets"][f"{skills[0]}.root_relative_cm"]["target"], color="tab:red", ls="--", lw=0.8,
               label="target")
    ax.set_xticks(x, [f"{s}\nsurvival {result['per_skill'][s]['survival'] or 0:.2f}" for s in skills], fontsize=8)
    ax.set_ylabel("tracking error from 1 s after a change (cm)")
    ax.legend(fontsize=7)
    ax.set_title("per skill")
    ax = axes[0, 1]
    settle = [m["settle_s"] for m in result["selections"] if m["previous"] is not None and m["settle_s"] is not None]
    ax.hist(settle, bins=np.arange(0, 4.01, 0.1), color="tab:purple")
    ax.axvline(StylesTargets().max_settle_s, color="tab:red", ls="--", lw=0.8)
    sw = result["switches"]
    ax.set_title(f"{sw['changes']} changes: {sw['falls_within_window']} falls within "
                 f"{result['rule']['fall_window_s']:g} s", fontsize=10)
    ax.set_xlabel("time until the error settled after a change (s)")
    ax = axes[1, 0]
    n = len(skills)
    rate = np.full((n, n), np.nan)
    for i, a in enumerate(skills):
        for j, b in enumerate(skills):
            p = result["pairs"].get(f"{a}->{b}")
            if p and p["changes"]:
                rate[i, j] = p["fall_rate"]
                ax.text(j, i, f"{p['falls_within_window']}/{p['changes']}", ha="center", va="center", fontsize=8)
    ax.imshow(rate, cmap="Reds", vmin=0, vmax=max(0.05, np.nanmax(rate) if np.isfinite(rate).any() else 0.05))
    ax.set_xticks(range(n), skills, fontsize=7, rotation=20)
    ax.set_yticks(range(n), skills, fontsize=7)
    ax.set_xlabel("to")
    ax.set_ylabel("from")
    ax.set_title("falls within the window / changes, per pair", fontsize=10)
    ax = axes[1, 1]
    counts = np.array(result["recognition"]["confusion"]["counts"], dtype=float)
    ax.imshow(counts / np.maximum(counts.sum(1, keepdims=True), 1), cmap="Blues", vmin=0, vmax=1)
    for i in range(n):
        for j in range(n):
            ax.text(j, i, f"{int(counts[i, j])}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(n), skills, fontsize=7, rotation=20)
    ax.set_yticks(range(n), skills, fontsize=7)
    ax.set_xlabel("recognised (nearest clip)")
    ax.set_ylabel("selected")
    frac = result["recognition"]["fraction"]
    ax.set_title(f"recognition over {result['recognition']['windows']} windows: "
                 f"{'-' if frac is None else f'{frac:.3f}'}", fontsize=10)
    fig.suptitle(f"{Path(result['policy']).name} ({result['skill_set']}), {result['samples']} samples", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob eval-styles", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", help="a multi-skill checkpoint folder or a shipped policy's name")
    d, tg = StylesEvalConfig(), StylesTargets()
    parser.add_argument("--changes", type=int, default=d.changes)
    parser.add_argument("--hold", type=float, nargs=2, default=list(d.hold_s), metavar=("A", "B"))
    parser.add_argument("--worlds", type=int, default=d.worlds)
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument("--max-seconds", type=float, default=None,
                        help="simulated s per world at most (default: 3x what the changes take on average)")
    parser.add_argument("--max-error-cm", type=float, default=tg.max_error_cm)
    parser.add_argument("--min-completion", type=float, default=tg.min_completion,
                        help="check each skill's completion (acrobatics: 0.9); default: not checked")
    parser.add_argument("-o", "--out", type=Path, default=None, help="folder (default: runs/eval_styles/<policy>)")
    parser.add_argument("--record", action="store_true", help="store the summary in the policy's policy.json")
    args = parser.parse_args(argv)
    from ..checkpoints.library import resolve_policy
    try:
        folder = resolve_policy(args.policy)
        cfg = StylesEvalConfig(args.changes, tuple(args.hold), args.worlds, seed=args.seed,
                               max_seconds=args.max_seconds)
        targets = StylesTargets(max_error_cm=args.max_error_cm, min_completion=args.min_completion)
        result = evaluate_styles(folder, cfg, targets=targets, log=lambda m: print(m, file=sys.stderr))
    except (CheckpointError, StylesError, ValueError) as exc:
        print(f"bob eval-styles: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / "eval_styles" / folder.name
    out.mkdir(parents=True, exist_ok=True)
    (out / "styles.json").write_text(json.dumps(result, indent=2) + "\n")
    picture = plot(result, out / "styles.png")
    summary = {k: v for k, v in result.items() if k != "selections"}
    print(json.dumps(summary, indent=2))
    print(f"json    {out / 'styles.json'}\nplot    {picture}")
    if args.record:
        # policy.json alone, as `./bob eval --record` does (history.json beside it stays).
        meta = read_meta(folder)
        meta.setdefault("metrics", {})["styles"] = summary
        (folder / META).write_text(json.dumps(meta, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
