"""`./bob bag-diff A B`: do two recorded runs hold the same run?

Lock-step runs are meant to repeat exactly, whatever the machine's load; this
checks it from the bags alone. Per topic, the messages are compared in order,
field by field (floats exactly); the recorder's own timestamps (wall clock) are
not compared, nor is the order of messages across topics (topics keep none), nor
across the publishers of one topic at one stamp (events: by stamp, then source). It
prints the first difference per topic (message number, its step or stamp, the
field and both values) and exits 0 when the runs are the same, 1 when they
differ, 2 when a bag cannot be read.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterator, Optional

import numpy as np

from .bag import BagError, read_bag


def _fields(value: Any, path: str = "") -> Iterator[tuple[str, Any]]:
    """(field path, leaf value) of a deserialized message, arrays as tuples."""
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            if f.name != "__msgtype__":
                yield from _fields(getattr(value, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(value, np.ndarray):
        yield path, tuple(value.ravel().tolist())
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _fields(v, f"{path}[{i}]")
        yield f"{path}.len", len(value)
    else:
        yield path, value


def _where(msg: Any) -> str:
    """Where in the run a message is: its step, else its header stamp."""
    if hasattr(msg, "step"):
        return f"step {msg.step}"
    header = getattr(msg, "header", None)
    for many in ("transforms", "markers"):           # TFMessage, MarkerArray: the first one's
        if header is None and getattr(msg, many, None):
            header = getattr(msg, many)[0].header
    if header is not None:
        return f"t={header.stamp.sec + header.stamp.nanosec * 1e-9:.3f} s"
    return ""


def _by_topic(path: Path) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    for topic, _, _, msg in read_bag(path):
        out[topic].append(msg)
    for topic, msgs in out.items():
        if msgs and hasattr(msgs[0], "source") and hasattr(msgs[0], "header"):
            msgs.sort(key=_stamp_and_source)
    return out


def _stamp_and_source(msg: Any) -> tuple:
    """A topic with several publishers (TaskEvent: the simulator's and the policy node's)
    keeps no order between them, even at one simulated time (a respawn and the skill
    change it brings): compared in (stamp, source) order, each source's own kept."""
    return msg.header.stamp.sec, msg.header.stamp.nanosec, msg.source


def first_difference(a: list, b: list) -> Optional[str]:
    """The first difference between two topics' message lists, in words; None if equal."""
    for i, (x, y) in enumerate(zip(a, b)):
        fx, fy = dict(_fields(x)), dict(_fields(y))
        for key in sorted(fx.keys() | fy.keys()):
            if fx.get(key) != fy.get(key):
                vx, vy = fx.get(key), fy.get(key)
                if isinstance(vx, tuple) and isinstance(vy, tuple) and len(vx) == len(vy):
                    j = next(j for j in range(len(vx)) if vx[j] != vy[j])
                    key, vx, vy = f"{key}[{j}]", vx[j], vy[j]
                return f"message {i} ({_where(x)}): {key}: {vx!r} != {vy!r}"
    if len(a) != len(b):
        return f"{len(a)} messages against {len(b)}"
    return None


def compare(bag_a: Path, bag_b: Path) -> dict[str, Optional[str]]:
    """Topic -> its first difference (None: the same), over both bags' topics."""
    a, b = _by_topic(bag_a), _by_topic(bag_b)
    result = {}
    for topic in sorted(a.keys() | b.keys()):
        if topic not in a or topic not in b:
            result[topic] = f"only in {bag_a if topic in a else bag_b}"
        else:
            result[topic] = first_difference(a[topic], b[topic])
    return result


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob bag-diff", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    try:
        result = compare(args.a, args.b)
    except BagError as exc:
        print(f"bob bag-diff: {exc}", file=sys.stderr)
        return 2
    width = max((len(t) for t in result), default=0)
    for topic, diff in result.items():
        print(f"  {topic:{width}s}  {'same' if diff is None else diff}")
    differ = [t for t, d in result.items() if d is not None]
    print(f"{'the same run' if not differ else 'different runs'}: {len(result) - len(differ)} of "
          f"{len(result)} topics the same")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
