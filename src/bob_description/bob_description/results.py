"""Results files: what a benchmark or an evaluation measured, as JSON people can diff."""
from __future__ import annotations

import json
from pathlib import Path


def write_results(path: Path, results: dict, tag: str = "[bench]") -> Path:
    """Write `results` to `path` (its folder made) and say where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    print(f"{tag} wrote {path}")
    return path
