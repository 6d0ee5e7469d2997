"""Where the bundled vehicles live (inside the installed package as ``urblc.vehicles``).

A vehicle folder holds ``vehicle.yaml`` (named after the folder, e.g. ``bluerov2``) and may
hold variants next to it (``bluerov2/fossen`` is ``vehicles/bluerov2/fossen.yaml``).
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
