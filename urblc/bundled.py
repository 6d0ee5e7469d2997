"""Where the bundled vehicles live (inside the installed package as ``urblc.vehicles``).

A vehicle folder holds ``vehicle.yaml`` (named after the folder, e.g. ``bluerov2``) and may
hold variants next to it (``bluerov2/fossen`` is ``vehicles/bluerov2/fossen.yaml``) and
example logs to replay in ``logs/`` (``bluerov2/joy.bag`` is ``vehicles/bluerov2/logs/joy.bag``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

DEFAULT_VEHICLE = "bluerov2"


def vehicles_dir() -> Path:
    """Folder holding one sub-folder per bundled vehicle."""
    return Path(str(resources.files("urblc.vehicles")))


def bundled_vehicles() -> list[str]:
    """Names of the bundled vehicles and their variants."""
    names = []
    for path in sorted(vehicles_dir().glob("*/*.yaml")):
        folder = path.parent.name
        names.append(folder if path.stem == "vehicle" else f"{folder}/{path.stem}")
    return sorted(names)


def vehicle_path(name: str = DEFAULT_VEHICLE) -> Path:
    """The overlay of a bundled vehicle (``bluerov2``) or variant (``bluerov2/fossen``)."""
    if "/" in name:
        return vehicles_dir() / f"{name}.yaml"
    return vehicles_dir() / name / "vehicle.yaml"


def bundled_logs() -> list[str]:
    """Names of the bundled example logs (``bluerov2/joy.bag``)."""
    return sorted(f"{p.parent.parent.name}/{p.name}" for p in vehicles_dir().glob("*/logs/*.bag"))


def log_path(name: str) -> Path | None:
    """The file of a bundled example log (``bluerov2/joy.bag``), or None if there is none."""
    if name not in bundled_logs():
        return None
    folder, file = name.split("/", 1)
    return vehicles_dir() / folder / "logs" / file
