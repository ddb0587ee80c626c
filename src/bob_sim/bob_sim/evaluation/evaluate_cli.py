"""`./bob eval-bag BAG [-o OUT]`: report.json and a tracking-error plot from a bag; for a
navigate run also each goal's outcome as text, one line a goal, and navigate.png."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..bags.bag import BagError
from .evaluate import evaluate_bag, write_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob eval-bag", description=__doc__)
    parser.add_argument("bag", type=Path)
    parser.add_argument("-o", "--out", type=Path, default=None, help="output folder (default: beside the bag)")
    args = parser.parse_args(argv)
    try:
        report = evaluate_bag(args.bag)
    except BagError as exc:
        print(f"bob eval-bag: {exc}", file=sys.stderr)
        return 1
    paths = write_report(report, args.out or args.bag.parent)
    print(json.dumps(report.to_json(), indent=2))
    if report.navigate:
        from .timeline import navigate_lines
        print("\n".join(navigate_lines(report.navigate)))
    for kind, path in paths.items():
        print(f"{kind:7s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
