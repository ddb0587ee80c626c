"""The policies shipped with Bob (policies/<name>/), found by name or path."""
from __future__ import annotations

from pathlib import Path

from bob_description.paths import share_path

from .checkpoint import META, CheckpointError


def policies_dir() -> Path:
    return share_path("bob_policy", "policies", source_root=Path(__file__).resolve().parent.parent.parent)


def available_policies() -> dict[str, Path]:
    root = policies_dir()
    return {p.parent.name: p.parent for p in sorted(root.glob(f"*/{META}"))} if root.is_dir() else {}


def resolve_policy(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if (path / META).exists():
        return path
    shipped = available_policies()
    if name_or_path in shipped:
        return shipped[name_or_path]
    raise CheckpointError(f"no policy {name_or_path!r}: not a checkpoint folder, and not one of {sorted(shipped)}")
