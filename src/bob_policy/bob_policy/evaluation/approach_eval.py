"""`./bob eval-approach`: strike goals anywhere within reach of a walk, as the strike app meets them.

A policy set with an `approach:` section (bob_policy.skills.approach) walks Bob over to
a strike goal out of its skill's reach, then strikes. This measures it in full
physics, ROS-free (bob_policy.skills.skill_loop: the skill manager and the simulator
core in one process, the nodes' contract): one goal at a time, drawn from the seed
alone, so every set is judged on the same targets:
- a target sphere (0.2 m) `distance` from Bob's pelvis (U[1, 15] m by default, issue
  19's; `--distance 25 30` for far ones), at any bearing from his heading, 1.2-1.4 m
  high, for `--limb` (right_hand: the punch);
- its time limit issue 19's rule, distance / 0.7 m/s + 5 s;
- its outcome the simulator's: HIT (the limb reached it at 1.5 m/s or more toward it),
  FAILED (pelvis, torso or head first), TIMEOUT; a FALL ends the goal as a fall (the
  simulator resets and the next goal starts on the initial skill);
- after each goal, Bob walks 1 s on the initial skill (he goes back to it) before the
  next goal: the next target is drawn around wherever he is then.
Reported: hits, falls, fails, timeouts with 95 % Wilson intervals, the time to a hit
(median, p90), per distance band, and each goal (JSON and a plot of hit rate and
falls by distance).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from bob_sim.core.tasks import EventType
from bob_sim.envs.rotations import heading

from ..skills.policy_sets import load_policy_set
from ..skills.skill_loop import SkillLoop
from .navigate_eval import save_figure, wilson

ENDS = (EventType.HIT, EventType.TIMEOUT, EventType.FAILED, EventType.FALL)
BANDS = ((1.0, 3.0), (3.0, 6.0), (6.0, 10.0), (10.0, 15.0), (15.0, 25.0), (25.0, 30.0))


def draw_targets(n: int, distance=(1.0, 15.0), height=(1.2, 1.4), seed: int = 0) -> dict:
    """The evaluation set: per goal a distance, a bearing from Bob's heading and a height."""
    rng = np.random.default_rng(seed)
    return {"distance": rng.uniform(*distance, size=n), "bearing": rng.uniform(-math.pi, math.pi, size=n),
            "height": rng.uniform(*height, size=n)}


def evaluate_approach(policy_set: str = "strike_approach", goals: int = 50, distance=(1.0, 15.0),
                      limb: str = "right_hand", seed: int = 0, log=print) -> dict:
    # A fall ends the goal and the episode (the simulator resets): the set's own recovery is off.
    pset = replace(load_policy_set(policy_set), recover_after_fall=0.0)
    loop = SkillLoop(pset)
    if not any(s.strike == limb and s.name in loop.controllers for s in pset.skills):
        raise ValueError(f"policy set {pset.name!r} has no available skill that strikes with {limb!r}")
    drawn = draw_targets(goals, distance, seed=seed)
    rows, started = [], time.monotonic()
    loop.run(1.0)
    for i in range(goals):
        s = loop.state()
        h = float(heading(np.asarray(s.root_quat)[None])[0]) + drawn["bearing"][i]
        d = float(drawn["distance"][i])
        target = np.array([s.root_pos[0] + d * math.cos(h), s.root_pos[1] + d * math.sin(h), drawn["height"][i]])
        limit = d / 0.7 + 5.0
        gid, start, t0 = f"a{i}", len(loop.events), loop.sim.time
        why = loop.goal(limb, target, goal_id=gid, timeout=limit)
        if why is not None:
            raise ValueError(f"goal {gid} refused: {why}")
        loop.run(limit + 0.5, until=lambda: any(e.type in ENDS and (e.goal_id == gid or e.type == EventType.FALL)
                                                 for _, e in loop.events[start:]))
        ended = [(t, e) for t, e in loop.events[start:] if e.type in ENDS and (e.goal_id == gid or
                                                                            e.type == EventType.FALL)]
        outcome = EventType(ended[0][1].type).name.lower() if ended else "open"
        row = {"goal": i, "distance_m": round(d, 3), "bearing_deg": round(math.degrees(drawn["bearing"][i]), 1),
               "height_m": round(float(drawn["height"][i]), 3), "outcome": outcome,
               "time_s": round(ended[0][0] - t0, 2) if ended else None,
               "switches": sum(1 for _, e in loop.events[start:] if e.type == EventType.SKILL_CHANGED)}
        rows.append(row)
        if loop.manager.goal is not None:           # a fall, or open past its limit: ended as the simulator will
            loop.manager.on_event(EventType.TIMEOUT, gid, "bob_sim")
        if outcome != "fall":
            walked = len(loop.events)
            loop.run(1.0)                           # back on the initial skill
            row["fell_after"] = any(e.type == EventType.FALL for _, e in loop.events[walked:])
        if outcome == "fall" or row.get("fell_after"):
            loop.events.append((loop.sim.time, loop.sim.reset("clip")))
            loop.run(1.0)
        log(f"[eval-approach] {i + 1}/{goals}: {d:5.1f} m at {row['bearing_deg']:6.1f} deg: {outcome}"
            + (f" in {row['time_s']:.1f} s" if row["time_s"] is not None else "")
            + f" ({time.monotonic() - started:.0f} s)")
    return {"policy_set": pset.name, "controllers": {k: r.controller for k, r in loop.resolved.items()},
            "limb": limb, "seed": seed, "distance": [float(v) for v in distance],
            "time_limit": "distance / 0.7 m/s + 5 s", "summary": summarise(rows), "goals": rows}


def summarise(rows: list[dict]) -> dict:
    n = len(rows)
    count = {k: sum(r["outcome"] == k for r in rows) for k in ("hit", "fall", "failed", "timeout", "open")}
    hit_times = [r["time_s"] for r in rows if r["outcome"] == "hit"]
    bands = {}
    for lo, hi in BANDS:
        b = [r for r in rows if lo <= r["distance_m"] < hi]
        if b:
            bands[f"{lo:g}-{hi:g} m"] = {"goals": len(b), "hits": sum(r["outcome"] == "hit" for r in b),
                                         "falls": sum(r["outcome"] == "fall" for r in b)}
    return {"goals": n,
            "hit": {"count": count["hit"], "rate": count["hit"] / n if n else None, "wilson95": wilson(count["hit"], n)},
            "fall": {"count": count["fall"], "rate": count["fall"] / n if n else None,
                     "wilson95": wilson(count["fall"], n)},
            "failed": count["failed"], "timeout": count["timeout"] + count["open"],
            # falls in the second after a goal ended, walking on (a strike's handback to the walk)
            "fell_after": sum(bool(r.get("fell_after")) for r in rows),
            "time_to_hit_s": ({"median": float(np.median(hit_times)), "p90": float(np.percentile(hit_times, 90))}
                              if hit_times else None),
            "by_distance": bands}


def describe(result: dict) -> str:
    s = result["summary"]
    lo, hi = s["hit"]["wilson95"]
    text = (f"{result['policy_set']}, {result['limb']} targets at {result['distance'][0]:g}-{result['distance'][1]:g} m: "
            f"hit {s['hit']['count']} of {s['goals']} ({s['hit']['rate']:.2f}, 95 % {lo:.2f}-{hi:.2f}), "
            f"falls {s['fall']['count']} (+{s['fell_after']} after a goal), failed {s['failed']}, "
            f"timeouts {s['timeout']}")
    if s["time_to_hit_s"]:
        text += f"; time to hit median {s['time_to_hit_s']['median']:.1f} s (p90 {s['time_to_hit_s']['p90']:.1f})"
    return text


def plot(result: dict, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["goals"]
    colours = {"hit": "tab:green", "fall": "tab:red", "failed": "tab:orange", "timeout": "tab:grey", "open": "tab:grey"}
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for outcome, c in colours.items():
        pick = [r for r in rows if r["outcome"] == outcome]
        if pick:
            a.scatter([r["distance_m"] for r in pick], [r["bearing_deg"] for r in pick], c=c, s=18, label=outcome)
    a.set_xlabel("target distance from the pelvis (m)")
    a.set_ylabel("bearing from Bob's heading (deg)")
    a.legend(fontsize=8)
    a.set_title("each goal")
    bands = result["summary"]["by_distance"]
    names = list(bands)
    x = np.arange(len(names))
    b.bar(x - 0.2, [bands[k]["hits"] / bands[k]["goals"] for k in names], 0.4, color="tab:green", label="hit rate")
    b.bar(x + 0.2, [bands[k]["falls"] / bands[k]["goals"] for k in names], 0.4, color="tab:red", label="fall rate")
    b.set_xticks(x, [f"{k}\n({bands[k]['goals']})" for k in names], fontsize=8)
    b.set_ylim(0, 1)
    b.legend(fontsize=8)
    b.set_title("by distance (goals)")
    fig.suptitle(describe(result), fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob eval-approach", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy-set", default="strike_approach")
    parser.add_argument("--goals", type=int, default=50)
    parser.add_argument("--distance", type=float, nargs=2, default=(1.0, 15.0), metavar=("A", "B"))
    parser.add_argument("--limb", default="right_hand")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("-o", "--out", type=Path, default=Path("results/eval_approach"))
    args = parser.parse_args(argv)
    if args.goals < 1 or not 0 <= args.distance[0] <= args.distance[1]:
        print("bob eval-approach: --goals >= 1 and --distance A B with 0 <= A <= B", file=sys.stderr)
        return 2
    try:
        result = evaluate_approach(args.policy_set, args.goals, tuple(args.distance), args.limb, args.seed)
    except ValueError as exc:
        print(f"bob eval-approach: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "eval_approach.json").write_text(json.dumps(result, indent=2) + "\n")
    print(describe(result))
    print(f"json    {args.out / 'eval_approach.json'}")
    print(f"plot    {plot(result, args.out / 'eval_approach.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
