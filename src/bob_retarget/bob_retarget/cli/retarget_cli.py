"""`./bob retarget`: BVH motion capture to Bob clips, with a quality report each.

    ./bob retarget IN.bvh -o OUT.clip.npz          one file
    ./bob retarget DIR/ IN2.bvh -o OUTDIR/          files and folders (every *.bvh)
    ./bob retarget --shipped                        rebuild the shipped clips (clips/bvh/)
    ./bob retarget IN.bvh --show-mapping            print the mapping picked or recognized (YAML)

Options: --mapping NAME|FILE, --fps, --loop auto|true|false, --no-ik, --no-plot,
--set KEY=VALUE (any option of config/retarget.yaml, dotted), --json (print the
full report), --write-poor. Nothing is written for a file that fails; the
others go on, and the exit status is 1 if any failed.

The quality gate: a clip whose report is past a threshold of config/retarget.yaml
(`gate`: end-effector error, orientation error, Euler flips left, stance float,
penetration) is refused with one line naming the number and its limit, and
nothing is written; --write-poor writes it anyway, marked poor in its quality
record (the exit status is still 1). --set gate.KEY=null switches a check off.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

from ..clip import CLIP_SUFFIX
from ..pipeline.gate import QualityRefused, enforce
from ..pipeline.quality import format_report
from ..pipeline.retarget import RetargetError, load_options, retarget_bvh


def shipped_dir() -> Path:
    return Path(__file__).resolve().parent.parent.parent / "clips" / "bvh"


def _parse_value(text: str):
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _inputs(paths: list[Path]) -> list[Path]:
    out = []
    for p in paths:
        if p.is_dir():
            out += sorted(p.glob("*.bvh")) + sorted(p.glob("*.BVH"))
        else:
            out.append(p)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob retarget", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("inputs", nargs="*", type=Path, help="BVH files or folders")
    parser.add_argument("-o", "--out", type=Path, default=None,
                        help="clip file (one input) or folder (default: beside each input)")
    parser.add_argument("--shipped", action="store_true", help="rebuild the shipped clips from data/bvh/")
    parser.add_argument("--mapping", default=None, help="mapping name (config/mappings) or YAML file")
    parser.add_argument("--fps", type=float, default=None)
    parser.add_argument("--loop", choices=["auto", "true", "false"], default=None)
    parser.add_argument("--no-ik", action="store_true", help="rotation transfer only (for comparison)")
    parser.add_argument("--no-plot", action="store_true", help="do not draw the PNG beside each clip")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override an option")
    parser.add_argument("--json", action="store_true", help="print each full quality report as JSON")
    parser.add_argument("--show-mapping", action="store_true", help="print the mapping for each input and stop")
    parser.add_argument("--write-poor", action="store_true",
                        help="write a clip the quality gate refuses anyway, marked poor in its quality record")
    args = parser.parse_args(argv)

    if args.shipped:
        from ..data import bvh_dir
        args.inputs = [bvh_dir()]
        args.out = args.out or shipped_dir()
    files = _inputs(args.inputs)
    if not files:
        parser.error("no input: give BVH files or folders, or --shipped")
    if args.show_mapping:
        from ..pipeline.bvh import read_bvh
        from ..pipeline.skeletons import resolve_mapping
        for f in files:
            try:
                print(f"# {f}\n" + yaml.safe_dump(resolve_mapping(read_bvh(f), args.mapping).to_dict(), sort_keys=False))
            except Exception as exc:  # noqa: BLE001 - report and go on with the next file
                print(f"{f}: {exc}", file=sys.stderr)
        return 0
    overrides = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set needs KEY=VALUE, got {item!r}")
        overrides[key] = _parse_value(value)
    if args.fps is not None:
        overrides["fps"] = args.fps
    if args.loop is not None:
        overrides["loop"] = {"auto": "auto", "true": True, "false": False}[args.loop]
    if args.no_ik:
        overrides["ik.enabled"] = False
    try:
        options = load_options(overrides=overrides)
    except RetargetError as exc:
        print(f"bob retarget: {exc}", file=sys.stderr)
        return 2
    single = len(files) == 1 and args.out is not None and args.out.name.endswith(CLIP_SUFFIX)
    status = 0
    for i, f in enumerate(files, 1):
        head = f"[{i}/{len(files)}] {f.name}"
        t0 = time.perf_counter()
        try:
            result = retarget_bvh(f, mapping=args.mapping, options=options,
                                  progress=lambda msg: print(f"{head}: {msg}", flush=True))
        except RetargetError as exc:
            print(f"{head}: FAILED: {exc}", file=sys.stderr, flush=True)
            status = 1
            continue
        try:
            poor = enforce(result.report, write_poor=args.write_poor)
        except QualityRefused as exc:
            print(f"{head}: {exc}", file=sys.stderr, flush=True)
            status = 1
            continue
        clip = result.clip
        if single:
            out = args.out
        else:
            folder = args.out or f.parent
            out = folder / (clip.name + CLIP_SUFFIX)
        path = clip.save(out)
        dt = time.perf_counter() - t0
        print(f"{head} -> {path} ({clip.num_frames} frames, {dt:.2f} s, "
              f"{result.clip.provenance['source_frames'] / dt:.0f} source frames/s)")
        print(format_report(result.report))
        if poor:
            print(f"{head}: POOR (written anyway, --write-poor): {poor}", file=sys.stderr, flush=True)
            status = 1
        if not args.no_plot:
            from ..pipeline.plots import draw
            print(f"  picture                {draw(result, path.with_name(clip.name + '.png'))}")
        if args.json:
            print(json.dumps(result.report, indent=1))
        sys.stdout.flush()
    return status


if __name__ == "__main__":
    sys.exit(main())
