"""The clips shipped with Bob, found by name: `walk`, `deepmimic/walk`, or a path."""
from __future__ import annotations

from pathlib import Path

from bob_description.paths import share_path

from .clip import CLIP_SUFFIX, ClipError


def clips_dir() -> Path:
    return share_path("bob_retarget", "clips", source_root=Path(__file__).resolve().parent.parent)


def available_clips() -> dict[str, Path]:
    """name -> file, names relative to the clips folder without the suffix."""
    root = clips_dir()
    return {str(p.relative_to(root))[: -len(CLIP_SUFFIX)]: p for p in sorted(root.rglob("*" + CLIP_SUFFIX))}


def resolve_clip(name_or_path: str) -> Path:
    """A clip file by path, full name (`deepmimic/walk`) or unique short name (`walk`)."""
    path = Path(name_or_path)
    if path.suffix and path.exists():
        return path
    clips = available_clips()
    if name_or_path in clips:
        return clips[name_or_path]
    matches = [p for n, p in clips.items() if n.split("/")[-1] == name_or_path]
    if len(matches) == 1:
        return matches[0]
    if len(matches) > 1:
        raise ClipError(f"clip name {name_or_path!r} is ambiguous: "
                        f"{[n for n in clips if n.split('/')[-1] == name_or_path]}")
    raise ClipError(f"no clip {name_or_path!r}: not a file, and not one of {sorted(clips)}")
