"""`./bob eval-switches`: skill switches and strikes as the strike app makes them.

`./bob eval POLICY` measures one policy from its own reference states. This measures
what users meet: the policy set's skills handing Bob over to each other. It runs the
skill manager and the simulator core in one process (bob_policy.skills.skill_loop, the
nodes' contract without ROS), in full physics, and repeats: walk for a while, send a
strike goal for a random strike skill, once that skill runs place its target (a
trained strike policy: drawn from the distribution it was trained on, around where
its placed reference strikes next moved by Bob's drift off it, since training drew
them around Bob; a stand-in: on its reference limb's path), wait
for the hit or the timeout and the switch back, walk on. A fall ends the episode
(the simulator resets and the manager starts on the initial skill again) and is
charged to the last switch before it. Reported per switch (from -> to): how many,
falls within `--settle` s and how long after the switch each came; falls by the skill
running then (`falls_in`, later ones included); per strike skill: targets, hits, hit rate.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from bob_sim.core.strike_points import drift, next_strike_cycle, strike_frame
from bob_sim.core.tasks import EventType
from bob_sim.envs.rotations import heading

from ..skills.policy_sets import load_policy_set
from ..skills.skill_loop import SkillLoop


def _target(loop: SkillLoop, skill: str, rng: np.random.Generator) -> Optional[np.ndarray]:
    """A target for the running strike skill, from its policy's training distribution."""
    c = loop.controllers[skill]
    track, placement = c.track, loop.manager.placement
    limb = loop.manager.set.skill(skill).strike
    body = loop.sim.layout.body_names.index(limb)
    strike = next_strike_cycle(track, placement, body, loop.sim.time, 0.2)
    if strike is None:
        return None
    meta = getattr(c, "meta", None) or {}
    dist = (meta.get("config", {}).get("env", {}) or {}).get("strike")
    k, cycle = strike_frame(track, body), strike[1]
    # Around Bob, as training drew them: the reference's strike moved by his drift off it.
    shift = drift(track, placement, loop.sim.time, loop.sim.state().root_pos)
    if not dist:                                 # a stand-in: where its reference limb will be
        return placement.point_to_world(track.body_pos[k, body] + cycle * track.cycle_offset) + shift
    anchor = placement.point_to_world(track.root_pos[k] + cycle * track.cycle_offset) + shift
    yaw = heading(track.root_quat[0]) + placement.yaw + dist["bearing"] + rng.uniform(-dist["angle"], dist["angle"])
    d = rng.uniform(*dist["distance"])
    return np.array([anchor[0] + d * np.cos(yaw), anchor[1] + d * np.sin(yaw), rng.uniform(*dist["height"])])


def evaluate_switches(policy_set: str = "strike", strikes: int = 20, walk_s: float = 2.0, settle: float = 2.0,
                      timeout: float = 3.0, seed: int = 0, log=print) -> dict:
    # A fall ends the episode here (the simulator resets), so the set's own recovery, which
    # would restart the initial skill as a switch of its own, is off.
    pset = replace(load_policy_set(policy_set), recover_after_fall=0.0)
    loop = SkillLoop(pset)
    rng = np.random.default_rng(seed)
    strikers = [s.name for s in pset.skills if s.strike and s.name in loop.controllers]
    if not strikers:
        raise ValueError(f"policy set {pset.name!r} has no strike skill to switch to")
    targets, hits = defaultdict(int), defaultdict(int)
    loop.run(walk_s)
    simulated, episode_start = 0.0, 0
    for n in range(strikes):
        skill = strikers[rng.integers(len(strikers))]
        limb = pset.skill(skill).strike
        # Selected as /skill_select would; the target is placed once the skill runs (the
        # goal then keeps it, and its end sends Bob back to the initial skill).
        loop.manager.select(skill)
        loop.run(2.0, until=lambda: loop.manager.current == skill)
        target = _target(loop, skill, rng) if loop.manager.current == skill else None
        outcome = "no target"
        if target is not None:
            start = len(loop.events)
            loop.goal(limb, target, goal_id=f"t{n}", timeout=timeout)
            loop.run(timeout + 0.1, until=lambda: any(e.goal_id == f"t{n}" and e.type in (
                EventType.HIT, EventType.TIMEOUT, EventType.FAILED) for _, e in loop.events[start:]))
            ended = [e for _, e in loop.events[start:] if e.goal_id == f"t{n}"
                     and e.type in (EventType.HIT, EventType.TIMEOUT, EventType.FAILED)]
            outcome = EventType(ended[0].type).name.lower() if ended else "open"
            targets[skill] += 1
            hits[skill] += outcome == "hit"
        # Back to the initial skill, which walks its while from the switch on: a skill held
        # until it may be left (leave_frames, leave_speed_error) does not shorten it.
        loop.manager.select(pset.initial)
        loop.run(pset.switch.max_hold + 2.0, until=lambda: loop.manager.current == pset.initial)
        loop.run(walk_s + 1.0)
        if any(e.type == EventType.FALL for _, e in loop.events[episode_start:]):
            simulated += loop.sim.time
            loop.events.append((loop.sim.time, loop.sim.reset("clip")))
            episode_start = len(loop.events)
        log(f"[eval-switches] {n + 1}/{strikes}: {skill}: {outcome}")
    # Switches from the SKILL_CHANGED events; falls charged to the last switch before them.
    switches: list = []
    last = None
    running: dict = defaultdict(int)        # falls by the skill running when Bob fell
    for t, e in loop.events:
        if e.type == EventType.SKILL_CHANGED:
            switches.append({"from": last, "to": e.detail, "at": t, "fell": None})
            last = e.detail
        elif e.type == EventType.FALL:
            running[last] += 1
            if switches and t - switches[-1]["at"] <= settle:
                switches[-1]["fell"] = t - switches[-1]["at"]
        elif e.type == EventType.RESET:
            last = None
    pairs: dict = defaultdict(lambda: {"switches": 0, "falls": 0, "fell_after_s": []})
    for s in switches:
        if s["from"] is None:
            continue
        p = pairs[f"{s['from']} -> {s['to']}"]
        p["switches"] += 1
        if s["fell"] is not None:       # when: a fall at once is the handover's, a late one the new skill's
            p["falls"] += 1
            p["fell_after_s"].append(round(s["fell"], 2))
    falls = sum(1 for _, e in loop.events if e.type == EventType.FALL)
    return {
        "policy_set": pset.name, "controllers": {k: r.controller for k, r in loop.resolved.items()},
        "stand_ins": [k for k, r in loop.resolved.items() if r.kind == "clip_tracking"],
        "seed": seed, "simulated_s": round(simulated + loop.sim.time, 2), "falls": falls,
        "switches": dict(pairs), "falls_within_s": settle,
        "falls_in": {str(k): v for k, v in running.items()},
        "strikes": {k: {"targets": targets[k], "hits": hits[k], "hit_rate": hits[k] / targets[k] if targets[k] else None}
                    for k in strikers},
    }


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob eval-switches", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy-set", default="strike")
    parser.add_argument("--strikes", type=int, default=20, help="strike goals, each a switch there and back")
    parser.add_argument("--walk", type=float, default=2.0, help="s of walking between strikes")
    parser.add_argument("--settle", type=float, default=2.0, help="a fall this soon after a switch is its fault")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=Path("results/eval_switches.json"))
    args = parser.parse_args(argv)
    try:
        result = evaluate_switches(args.policy_set, args.strikes, args.walk, args.settle, seed=args.seed)
    except ValueError as exc:
        print(f"bob eval-switches: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(result, indent=2)
    print(text)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
