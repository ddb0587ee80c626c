"""`./bob demo`: an app headless, recorded, evaluated and drawn.

By default the strike app with the scripted demo (config/scripts/strike_demo.yaml):
about 30 simulated seconds of skill switches (by name, index, one-hot and by a
strike goal) and strike targets. `--app playback` runs the playback app instead
(Bob tracking a clip, root held). `--app styles` runs the styles app: one
multi-skill policy (the shipped `walk_styles`, or `--policy FOLDER`) for 60
simulated seconds of style changes every 2-4 s (config/scripts/styles_demo.yaml).
`--app navigate` runs the navigate app: a prior policy (the shipped default, or
`--policy FOLDER`) walks Bob to five goals, close and far, over 90 simulated
seconds (config/scripts/navigate_demo.yaml); its report has each goal's outcome.
Each runs in lock-step, records a rosbag2 bag, evaluates it (tracking error,
events; for the strike app the skill timeline and the strikes; for the styles app
the style timeline, per-style error, falls and switches) and renders what RViz
would show from the bag, then prints where everything went.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ..bags.bag_view import render_bag
from ..evaluation.evaluate import evaluate_bag, write_report
from .runner import LaunchError, run_app

# Per app: (default duration in simulated s, video frames/s, default script).
DEFAULTS = {"strike": (58.0, 15.0, "strike_demo"), "playback": (6.0, 30.0, ""), "styles": (60.0, 15.0, "styles_demo"),
            "navigate": (90.0, 10.0, "navigate_demo")}
STYLES_POLICY = "walk_styles"      # the shipped multi-skill policy the styles demo runs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--app", default="strike", choices=list(DEFAULTS))
    parser.add_argument("--out", type=Path, default=None, help="run folder (default: runs/demo-<time>)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds (default: 58 for strike, 6 for playback, 60 for styles)")
    parser.add_argument("--clip", default="walk", help="playback: the clip")
    parser.add_argument("--script", default=None,
                        help="strike, styles: the script (name or YAML path; default strike_demo, styles_demo)")
    parser.add_argument("--policy-set", default="strike_approach", help="strike: the policy set (name or YAML path)")
    parser.add_argument("--policy", default=None, help=f"styles: the multi-skill policy (default: the shipped "
                                                       f"{STYLES_POLICY!r}) or a checkpoint folder; navigate: the "
                                                       "navigate policy (default: the shipped one) or a folder; "
                                                       "strike: the prior of a policy set with one "
                                                       "(strike_anywhere: default the shipped strike_app)")
    parser.add_argument("--skill-set", default="walk_styles", help="styles: the app's skill set (name or YAML path)")
    parser.add_argument("--mode", default="lockstep", choices=["lockstep", "realtime"])
    parser.add_argument("--fps", type=float, default=None,
                        help="video frames/s (default: 15 strike and styles, 30 playback, 10 navigate)")
    args = parser.parse_args(argv)
    default_duration, default_fps, default_script = DEFAULTS[args.app]
    duration = args.duration if args.duration is not None else default_duration
    fps = args.fps or default_fps
    script = args.script or default_script
    out = args.out or Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S")
    if out.exists():
        print(f"bob demo: {out} exists; choose another --out", file=sys.stderr)
        return 2
    bag = out / "bag"
    if args.app == "strike":
        app_args = {"script": script, "policy_set": args.policy_set}
        what = f"script {script}, policy set {args.policy_set}"
        if args.policy:      # the prior of a set with one (strike_anywhere)
            app_args["prior"] = args.policy
            what += f", prior {args.policy}"
    elif args.app == "styles":
        policy = args.policy or _shipped_styles_policy()
        if policy is None:
            print(f"bob demo: no multi-skill policy {STYLES_POLICY!r} is shipped yet (src/bob_policy/policies/); "
                  f"train one (./bob train src/bob_policy/config/train/walk_styles.yaml) and pass "
                  f"--policy FOLDER", file=sys.stderr)
            return 2
        app_args = {"script": script, "policy": policy, "skill_set": args.skill_set}
        what = f"script {script}, policy {policy}, skill set {args.skill_set}"
    elif args.app == "navigate":
        app_args = {"script": script, "policy": args.policy or ""}
        what = f"script {script}, policy {args.policy or 'the shipped default'}"
    else:
        app_args = {"clip": args.clip}
        what = args.clip
    print(f"[demo] running app '{args.app}' ({what}, {args.mode}) for {duration:g} simulated s ...", flush=True)
    started = time.monotonic()
    try:
        status = run_app(args.app, {**app_args, "mode": args.mode, "duration": str(duration), "record": str(bag)})
    except (LaunchError, ValueError) as exc:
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
    paths.update(render_bag(bag, out / "view", fps=fps, width=480, height=360))
    summary = {"steps": report.steps, "sim_seconds": round(report.sim_seconds, 3),
               "app_wall_seconds": round(wall, 2), "tracking_error_cm": report.tracking_error_cm,
               "events": report.events, "falls": report.falls,
               "back_on_his_feet": len(report.respawns_at)}
    if report.strike:
        summary["strike"] = {k: v for k, v in report.strike.items() if k != "list"}
    if report.skills:
        summary["skills"] = [f"{s['start']:.2f}-{s['end']:.2f} s {s['skill']} ({s['controller']})"
                             for s in report.skills["timeline"]]
    if report.styles:
        summary["styles"] = {"switches": report.styles["switches"],
                             "per_skill": report.styles["per_skill"]}
    if report.navigate:
        summary["navigate"] = {k: report.navigate[k] for k in ("goals", "judged", "success", "success_rate",
                                                               "falls", "outcomes")}
    print(json.dumps(summary, indent=2))
    if report.navigate:
        from ..evaluation.timeline import navigate_lines
        print("\n".join(navigate_lines(report.navigate)))
    for note in report.notes:
        print(f"note    {note}")
    print(f"bag     {bag}")
    for kind, path in paths.items():
        print(f"{kind:7s} {path}")
    return 0


def _shipped_styles_policy():
    from .definitions import ask_policy_package
    return ask_policy_package("shipped-styles", name=STYLES_POLICY)["folder"]


if __name__ == "__main__":
    sys.exit(main())
