"""`./bob strike-check CONFIG|POLICY`: how much of a strike task the clip alone would hit.

Plays the task's clip kinematically against targets drawn as training draws them
(bob_sim.envs.strike_reference) and prints, per band of drawn distance, how many
the clip's own motion hits, passes wide or slow, or touches first with the pelvis,
torso or head (a failure): the share a policy can hit by imitating, and the share
where it has to move otherwise. A training config's target curriculum is left out:
this checks the stated distribution, the one `./bob eval` measures.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional

from bob_sim.envs.strike_reference import reference_outcomes

from ..checkpoints.checkpoint import CheckpointError, read_meta
from ..checkpoints.policy import policy_env_config
from ..training.train import TrainConfig
from .policy_eval import by_distance


def _env_config(source: Path):
    return policy_env_config(read_meta(source)) if source.is_dir() else TrainConfig.load(source).env


def check(source: Path, targets: int = 600, seed: int = 0) -> dict:
    cfg = _env_config(source)
    drawn, outcomes = reference_outcomes(cfg, targets=targets, seed=seed)
    s = cfg.strike
    return {"source": str(source), "clip": cfg.clip, "targets": targets, "seed": seed,
            "distance_m": list(s.distance), "angle_rad": s.angle, "height_m": list(s.height), "radius_m": s.radius,
            "hit_rate": outcomes.count("hit") / targets,
            "by_distance": by_distance(list(zip(drawn, outcomes)), s.distance)}


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob strike-check", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", type=Path, help="a training config (YAML) or a policy folder")
    parser.add_argument("--targets", type=int, default=600)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    args = parser.parse_args(argv)
    try:
        result = check(args.source, args.targets, args.seed)
    except (OSError, ValueError, CheckpointError) as exc:
        print(f"bob strike-check: {exc}", file=sys.stderr)
        return 2
    print(f"{result['clip']}: its own motion hits {result['hit_rate']:.2f} of {args.targets} targets "
          f"({result['distance_m'][0]}-{result['distance_m'][1]} m, +-{result['angle_rad']} rad)")
    for b in result["by_distance"]:
        lo, hi = b["distance_m"]
        print(f"  {lo:.2f}-{hi:.2f} m: {b['targets']:4d} targets  hit {b['hits']:4d}  wide {b['wide']:4d}  "
              f"slow {b['slow']:4d}  touched first {b['touched']:4d}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
