"""`./bob clips ...`: list the shipped clips, import DeepMimic motions, bend a walk into turns,
hold a pose as a standing clip."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..clip import ClipError, load_clip
from ..library import available_clips, clips_dir


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob clips", description=__doc__)
    sub = parser.add_subparsers(dest="action", required=True)
    sub.add_parser("list", help="list the shipped clips")
    imp = sub.add_parser("import-deepmimic", help="import DeepMimic humanoid3d_*.txt motions as clips")
    imp.add_argument("files", nargs="+", type=Path)
    imp.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: shipped clips/deepmimic)")
    imp.add_argument("--fps", type=float, default=30.0)
    bend_p = sub.add_parser("bend", help="a looping clip bent into left and right turns (bob_retarget.bend)")
    bend_p.add_argument("clip", help="a looping clip, e.g. deepmimic/walk")
    bend_p.add_argument("--min-rate", type=float, default=45.0, help="deg/s the turn must reach at least")
    bend_p.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: the clip's own)")
    hold_p = sub.add_parser("hold", help="one frame of a clip held still, as a looping standing clip "
                                          "(bob_retarget.hold)")
    hold_p.add_argument("clip", help="the clip whose pose is held, e.g. deepmimic/backflip")
    hold_p.add_argument("--frame", type=int, default=0, help="the frame held (default: the first)")
    hold_p.add_argument("--seconds", type=float, default=2.0, help="the loop's length")
    hold_p.add_argument("--name", required=True, help="the new clip's name, e.g. stand")
    hold_p.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: the clip's own)")
    args = parser.parse_args(argv)
    if args.action == "bend":
        return _bend(args)
    if args.action == "hold":
        return _hold(args)
    if args.action == "list":
        for name, path in available_clips().items():
            clip = load_clip(path)
            print(f"{name:28s} {clip.num_frames:5d} frames {clip.fps:5.1f} fps "
                  f"{'loop' if clip.loop else 'once'} {clip.provenance.get('source', '')}")
        return 0
    from ..deepmimic import import_deepmimic
    out = args.out or (Path(__file__).resolve().parent.parent.parent / "clips" / "deepmimic")
    status = 0
    for i, f in enumerate(args.files, 1):
        try:
            clip = import_deepmimic(f, fps=args.fps)
            path = clip.save(out / clip.name)
            print(f"[{i}/{len(args.files)}] {f.name} -> {path} ({clip.num_frames} frames, "
                  f"limit excess {clip.quality['joint_limit_excess_rad'] or 'none'})")
        except ClipError as exc:
            print(f"[{i}/{len(args.files)}] {f}: {exc}", file=sys.stderr)
            status = 1
    return status


def _source_folder(path: Path) -> Path:
    """The folder a clip file really lies in: a colcon --symlink-install share folder
    holds links to the source tree's clips, and a new clip belongs beside those."""
    return path.resolve().parent


def _bend(args) -> int:
    from ..bend import bend
    from ..library import resolve_clip
    try:
        path = resolve_clip(args.clip)
        clip = load_clip(path)
        for direction in ("left", "right"):
            out = bend(clip, direction, args.min_rate)
            saved = out.save((args.out or _source_folder(path)) / out.name)
            b = out.provenance["bent"]
            print(f"{args.clip} -> {saved}: {b['cycles']} cycles, {b['rate_deg_s']:+.1f} deg/s, "
                  f"radius {b['radius_m']:.2f} m, {out.num_frames} frames")
    except (ClipError, ValueError) as exc:
        print(f"bob clips bend: {exc}", file=sys.stderr)
        return 2
    return 0


def _hold(args) -> int:
    from ..hold import hold
    from ..library import resolve_clip
    try:
        path = resolve_clip(args.clip)
        out = hold(load_clip(path), args.frame, args.seconds, args.name)
        saved = out.save((args.out or _source_folder(path)) / out.name)
        print(f"{args.clip} frame {args.frame} -> {saved}: held {args.seconds:g} s, {out.num_frames} frames")
    except (ClipError, ValueError) as exc:
        print(f"bob clips hold: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
