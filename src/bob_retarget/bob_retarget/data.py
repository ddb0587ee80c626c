"""The BVH files shipped with bob_retarget (`data/bvh/`, see `data/DATA_LICENSES.md`)."""
from __future__ import annotations

from pathlib import Path

from bob_description.paths import share_path


def bvh_dir() -> Path:
    return share_path("bob_retarget", "data", "bvh", source_root=Path(__file__).resolve().parent.parent)


def shipped_bvh() -> dict[str, Path]:
    """stem -> path of every shipped BVH file."""
    return {p.stem: p for p in sorted(bvh_dir().glob("*.bvh"))}


def bvh_path(stem: str) -> Path:
    files = shipped_bvh()
    if stem not in files:
        raise FileNotFoundError(f"no shipped BVH {stem!r}; shipped: {sorted(files)}")
    return files[stem]
