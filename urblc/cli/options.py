"""What several commands share: the help text of ``--vehicle``."""

from __future__ import annotations

VEHICLE_HELP = (
    "Vehicle: an overlay YAML (compiled on the fly), a build artifact from `urblc build`, "
    "or a bundled vehicle by name (bluerov2, bluerov2/fossen, bluerov2/urbl). Default: the "
    "bundled BlueROV2."
)
