"""Where the bundled vehicles live (inside the installed package as ``urblc.vehicles``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

DEFAULT_VEHICLE = "bluerov2"


def vehicles_dir() -> Path:
    """Folder holding one sub-folder per bundled vehicle."""
    return Path(str(resources.files("urblc.vehicles")))


def bundled_vehicles() -> list[str]:
    """Names of the bundled vehicles."""
    return sorted(p.parent.name for p in vehicles_dir().glob("*/vehicle.yaml"))


def vehicle_path(name: str = DEFAULT_VEHICLE) -> Path:
    """The overlay of a bundled vehicle."""
    return vehicles_dir() / name / "vehicle.yaml"
