"""`./bob bag-info BAG`: what `ros2 bag info` prints, for machines without rosbag2."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .bag import BagError, bag_summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bag-info", description=__doc__)
    parser.add_argument("bag", type=Path)
    args = parser.parse_args(argv)
    try:
        s = bag_summary(args.bag)
    except BagError as exc:
        print(f"bob bag-info: {exc}", file=sys.stderr)
        return 1
    print(f"bag:       {args.bag} ({s.storage}{'' if s.closed else ', not closed: the recorder was killed'})")
    print(f"duration:  {s.duration_ns / 1e9:.3f} s, {s.message_count} messages")
    width = max(len(t) for t in s.topics) if s.topics else 0
    for topic, (msgtype, count) in sorted(s.topics.items()):
        print(f"  {topic:{width}s}  {count:7d}  {msgtype}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
