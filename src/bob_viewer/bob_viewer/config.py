"""The viewer's settings as data: config/viewer.yaml, read into a typed dataclass."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from bob_sim.core.config import from_mapping


@dataclass(frozen=True)
class ViewerConfig:
    rate_hz: float = 30.0
    events: int = 8
    camera_position: tuple = (3.2, -3.2, 1.9)
    camera_look_at: tuple = (0.0, 0.0, 0.9)
    camera_fov_deg: float = 50.0
    floor_size: float = 20.0
    ghost_rgb: tuple = (242, 217, 77)
    ghost_opacity: float = 0.3
    strike_height: float = 1.2
    strike_radius: float = 0.2
    navigate_radius: float = 0.3
    goal_timeout: float = 5.0

    def __post_init__(self):
        if not self.rate_hz > 0 or self.events < 1 or not 0 < self.camera_fov_deg < 180:
            raise ValueError(f"viewer config: rate_hz > 0, events >= 1 and 0 < camera_fov_deg < 180, not "
                             f"{self.rate_hz}, {self.events}, {self.camera_fov_deg}")
        for name in ("camera_position", "camera_look_at", "ghost_rgb"):
            if len(getattr(self, name)) != 3:
                raise ValueError(f"viewer config: {name} takes three numbers, not {getattr(self, name)!r}")


def default_config_path() -> Path:
    """config/viewer.yaml: installed (ament index) or in the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory("bob_viewer")) / "config" / "viewer.yaml"
        if path.is_file():
            return path
    except (ImportError, LookupError, ValueError):
        pass
    return Path(__file__).resolve().parents[1] / "config" / "viewer.yaml"


def load_config(path: str | Path | None = None) -> ViewerConfig:
    path = Path(path) if path else default_config_path()
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read the viewer config {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a mapping of settings, not {type(data).__name__}")
    return from_mapping(ViewerConfig, data, str(path))
