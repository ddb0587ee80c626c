"""Regenerate (or check) urdf/bob.urdf and mjcf/bob.xml from config/bob.yaml.

    ./bob description generate          # write both files into the source tree
    ./bob description check             # exit 1 if the committed files are stale
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .mjcf import build_mjcf
from .spec import load_spec
from .urdf import build_urdf

PACKAGE_DIR = Path(__file__).resolve().parent.parent


def outputs(spec_path: Path | None = None) -> dict[Path, str]:
    spec = load_spec(spec_path)
    return {PACKAGE_DIR / "urdf" / "bob.urdf": build_urdf(spec),
            PACKAGE_DIR / "mjcf" / "bob.xml": build_mjcf(spec)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bob description", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("action", choices=["generate", "check"])
    parser.add_argument("--spec", type=Path, default=PACKAGE_DIR / "config" / "bob.yaml")
    args = parser.parse_args(argv)
    stale = []
    for path, text in outputs(args.spec).items():
        if args.action == "generate":
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
        elif not path.exists() or path.read_text() != text:
            stale.append(path)
    for path in stale:
        print(f"stale: {path} (run ./bob description generate)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
