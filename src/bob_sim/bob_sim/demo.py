"""`./bob demo`: the playback app headless, recorded, evaluated and drawn.

Runs the graph in lock-step for a few simulated seconds, records a rosbag2 bag,
evaluates it (tracking error, events) and renders what RViz would show from the
bag, then prints where everything went.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from .bag_view import render_bag
from .evaluate import evaluate_bag, write_report
from .runner import LaunchError, run_app


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob demo", description=__doc__)
    parser.add_argument("--out", type=Path, default=None, help="run folder (default: runs/demo-<time>)")
    parser.add_argument("--duration", type=float, default=6.0, help="simulated seconds")
    parser.add_argument("--clip", default="walk")
    parser.add_argument("--mode", default="lockstep", choices=["lockstep", "realtime"])
    args = parser.parse_args(argv)
    out = args.out or Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S")
    if out.exists():
        print(f"bob demo: {out} exists; choose another --out", file=sys.stderr)
        return 2
    bag = out / "bag"
    print(f"[demo] running app 'playback' ({args.clip}, {args.mode}) for {args.duration:g} simulated s ...",
          flush=True)
    started = time.monotonic()
    try:
        status = run_app("playback", {"clip": args.clip, "mode": args.mode, "duration": str(args.duration),
                                      "record": str(bag)})
    except LaunchError as exc:
        print(f"bob demo: {exc}", file=sys.stderr)
        return 2
    wall = time.monotonic() - started
    if status != 0:
        print(f"bob demo: the app failed (exit {status}); see the log above", file=sys.stderr)
        return 1
    print("[demo] evaluating the bag ...", flush=True)
    report = evaluate_bag(bag)
    paths = write_report(report, out)
    print("[demo] drawing the bag as RViz would ...", flush=True)
    paths.update(render_bag(bag, out / "view", width=480, height=360))
    print(json.dumps({"steps": report.steps, "sim_seconds": round(report.sim_seconds, 3),
                      "app_wall_seconds": round(wall, 2), "tracking_error_cm": report.tracking_error_cm,
                      "events": report.events}, indent=2))
    print(f"bag     {bag}")
    for kind, path in paths.items():
        print(f"{kind:7s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
