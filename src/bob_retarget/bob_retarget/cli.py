"""`./bob clips ...`: list the shipped clips, import DeepMimic motions."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .clip import ClipError, load_clip
from .library import available_clips, clips_dir


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob clips", description=__doc__)
    sub = parser.add_subparsers(dest="action", required=True)
    sub.add_parser("list", help="list the shipped clips")
    imp = sub.add_parser("import-deepmimic", help="import DeepMimic humanoid3d_*.txt motions as clips")
    imp.add_argument("files", nargs="+", type=Path)
    imp.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: shipped clips/deepmimic)")
    imp.add_argument("--fps", type=float, default=30.0)
    args = parser.parse_args(argv)
    if args.action == "list":
        for name, path in available_clips().items():
            clip = load_clip(path)
            print(f"{name:28s} {clip.num_frames:5d} frames {clip.fps:5.1f} fps "
                  f"{'loop' if clip.loop else 'once'} {clip.provenance.get('source', '')}")
        return 0
    from .deepmimic import import_deepmimic
    out = args.out or (Path(__file__).resolve().parent.parent / "clips" / "deepmimic")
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


if __name__ == "__main__":
    sys.exit(main())
