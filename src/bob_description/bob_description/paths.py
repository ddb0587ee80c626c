"""Find a package's data files: the installed share directory when the workspace
is built (colcon, or a ROS distribution), else the source tree (tests, tools)."""
from __future__ import annotations

from pathlib import Path


def share_path(package: str, *parts: str, source_root: Path) -> Path:
    """`share/<package>/<parts>` if it exists, else `<source_root>/<parts>`."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory(package)).joinpath(*parts)
        if path.exists():
            return path
    except (ImportError, LookupError, ValueError):
        pass
    return source_root.joinpath(*parts)
