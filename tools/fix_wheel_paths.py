"""Point the ROS 2 wheels' CMake and ament-index files at this environment.

The Kilted wheels are built in a manylinux container whose Python lives under
/opt/python/cpXY-cpXY; about a hundred files under the prefix's share/ keep those
paths (Python include dir, numpy include dir, the parent prefix). A rosidl build
fails on them, so rewrite them to this interpreter's paths. Safe to run twice.
"""
import re
import sys
import sysconfig
from pathlib import Path

import numpy


def main(prefix: str) -> int:
    prefix_path = Path(prefix).resolve()
    site = Path(sysconfig.get_paths()["purelib"])
    container = r"/opt/python/cp3\d+-cp3\d+"
    rules = [
        (re.compile(container + r"/include/python3\.\d+"), sysconfig.get_paths()["include"]),
        (re.compile(container + r"/lib/python3\.\d+/site-packages/numpy/_core/include"), numpy.get_include()),
        (re.compile(container + r"/lib/python3\.\d+/site-packages"), str(site)),
        (re.compile(container), str(prefix_path)),
    ]
    changed = 0
    for path in (prefix_path / "share").rglob("*"):
        if not path.is_file() or path.stat().st_size > 2_000_000:
            continue
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        if "/opt/python/cp3" not in text:
            continue
        for pattern, replacement in rules:
            text = pattern.sub(lambda _m, r=replacement: r, text)
        path.write_text(text)
        changed += 1
    print(f"[setup] rewrote build-container paths in {changed} files", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix))
