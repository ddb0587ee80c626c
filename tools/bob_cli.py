"""Dispatch `./bob VERB ...` to the module that owns the verb.

Each package keeps its own command-line entry points next to its code; this
file is only the table of contents.
"""
from __future__ import annotations

import importlib
import sys

VERBS = {
    "demo": ("bob_sim.apps.demo", "an app headless, scripted (strike; --app playback|styles|navigate): bag, report, video"),
    "launch": ("bob_sim.apps.runner", "run an app's nodes (what `ros2 launch bob_sim app_<APP>.launch.py` runs)"),
    "view": ("bob_sim.bags.bag_view", "draw a bag as RViz would (video and pictures; --live: in the browser)"),
    "check-viewer": ("bob_viewer.check", "the live viewer in headless Chromium: Bob drawn, controls, timings"),
    "eval-bag": ("bob_sim.evaluation.evaluate_cli", "measure a recorded run from its bag (JSON + plot)"),
    "bag-info": ("bob_sim.bags.bag_cli", "topics, types, counts and duration of a bag"),
    "bag-diff": ("bob_sim.bags.bag_diff", "do two bags hold the same run? (lock-step runs repeat exactly)"),
    "bench": (None, "benchmarks: `bench sim` (physics, node lock-step rate), `bench app` (the strike app's loop), "
                    "`bench retarget`, `bench train`, `bench priors` (AMP against APP, issue 18's Table 1)"),
    "train": ("bob_policy.training.train", "train a policy from a config (PPO; checkpoints, TensorBoard, --resume)"),
    "eval": ("bob_policy.evaluation.policy_eval", "deterministic episodes of a policy: tracking error, survival (JSON, video)"),
    "strike-check": ("bob_policy.evaluation.strike_check", "how much of a strike task's targets the clip alone hits, per distance"),
    "eval-switches": ("bob_policy.evaluation.switch_eval", "the policy set's skill switches and strikes in full physics (JSON)"),
    "eval-approach": ("bob_policy.evaluation.approach_eval", "strike goals anywhere: walking over, then striking, in full physics (JSON + plot)"),
    "eval-styles": ("bob_policy.evaluation.styles_eval", "a multi-skill policy: per skill, per switch, recognition (JSON + plot)"),
    "eval-navigate": ("bob_policy.evaluation.navigate_eval", "a navigate policy on fixed goals: success, falls, stops (JSON + plot)"),
    "eval-strike": ("bob_policy.evaluation.strike_eval", "a walk-and-strike prior on fixed targets: hits, falls, failures (JSON + plot)"),
    "clips": ("bob_retarget.cli.clips_cli", "list the shipped clips; import DeepMimic motions"),
    "retarget": ("bob_retarget.cli.retarget_cli", "BVH motion capture to Bob clips, with a quality report and a picture each"),
    "description": ("bob_description.generate", "regenerate or check Bob's URDF and MJCF from his spec"),
}


# `./bob bench TARGET`: each benchmark lives with the code it measures.
BENCHES = {"sim": "bob_sim.bench.sim", "app": "bob_sim.bench.app", "retarget": "bob_retarget.cli.bench",
           "train": "bob_policy.training.bench", "priors": "bob_policy.evaluation.bench_priors"}


def usage() -> str:
    lines = ["usage: ./bob VERB [ARGS ...]", "", "verbs:"]
    lines += [f"  {verb:12s} {help_}" for verb, (_, help_) in VERBS.items()]
    lines += ["", "./bob VERB --help tells more."]
    return "\n".join(lines)


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help", "help"):
        print(usage())
        return 0
    verb = sys.argv[1]
    if verb not in VERBS:
        print(f"bob: unknown verb {verb!r}\n\n{usage()}", file=sys.stderr)
        return 2
    if verb == "bench":
        target = sys.argv[2] if len(sys.argv) > 2 else ""
        if target not in BENCHES:
            print(f"usage: ./bob bench {{{','.join(BENCHES)}}} [ARGS ...]", file=sys.stderr)
            return 2
        module = importlib.import_module(BENCHES[target])
        return int(module.main(sys.argv[3:]) or 0)
    module = importlib.import_module(VERBS[verb][0])
    return int(module.main(sys.argv[2:]) or 0)


if __name__ == "__main__":
    sys.exit(main())
