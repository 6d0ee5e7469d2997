"""Which vehicle flew a run: the metadata lines a run's CSV starts (and may end) with.

A CSV written by urblc begins with comment lines ``# key: value`` before its header row:

    # urblc: 0.1.0
    # vehicle: bluerov2
    # vehicle_sha256: 3f2a…  (``vehicle_digest``: the compiled vehicle's content)
    # vehicle_source: /abs/path/vehicles/bluerov2/vehicle.yaml
    time [s],x [m],…

and, if the run was stopped early, ends with ``# interrupted: <t> s`` (the simulated time it
stopped at). Readers skip every line that starts with ``#``; ``read_meta`` returns the keys.
"""

from __future__ import annotations

import hashlib
from dataclasses import fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urblc import __version__

if TYPE_CHECKING:
    from urblc.compile.vehicle import CompiledVehicle

PREFIX = "# "
MAX_META_LINES = 64  # a reader looks no further for the leading metadata
MAX_META_BYTES = 64 * 1024


def _feed(digest, value) -> None:
    """Add one value to the digest, its type and shape included (no pickling).

    Numbers go in as float64 whatever their Python or numpy type, so that a vehicle loaded
    from its artifact digests the same as the one compiled.
    """
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        digest.update(b"f" + np.float64(value).tobytes())
        return
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        value = value.astype(np.float64)
    if isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        digest.update(f"{array.dtype.str}{array.shape}".encode())
        if array.dtype != object:
            digest.update(array.tobytes())
            return
        for item in array.ravel():
            _feed(digest, item)
        return
    if isinstance(value, (tuple, list)):
        digest.update(f"[{len(value)}".encode())
        for item in value:
            _feed(digest, item)
        digest.update(b"]")
        return
    if isinstance(value, dict):
        digest.update(f"{{{len(value)}".encode())
        for key in sorted(value):
            _feed(digest, key)
            _feed(digest, value[key])
        digest.update(b"}")
        return
    digest.update(repr(value).encode())


def vehicle_digest(vehicle: CompiledVehicle) -> str:
    """SHA-256 of what the vehicle flies with.

    Its URDF, thrusters, links, run defaults and force models' arrays: the same overlay
    compiled twice, or saved and loaded as an artifact, gives the same digest; any change
    of a number gives another.
    """
    digest = hashlib.sha256()
    _feed(digest, vehicle.name)
    _feed(digest, vehicle.urdf_text)
    for field in fields(vehicle.thrusters):
        value = getattr(vehicle.thrusters, field.name)
        if field.name != "tables":
            _feed(digest, value)
    for table in vehicle.thrusters.tables or ():
        _feed(digest, None if table is None else (table.command, table.thrust, table.torque))
    _feed(digest, vehicle.thruster_names)
    _feed(digest, vehicle.thruster_axes)
    _feed(digest, vehicle.thruster_positions)
    _feed(digest, [vehicle.fluid_density, vehicle.gravity, vehicle.mass])
    _feed(digest, vehicle.cg)
    for link in vehicle.links:
        _feed(digest, [link.name, link.mass, link.volume, link.com, link.cob, link.drag])
        _feed(digest, link.rotational_drag)
    run = vehicle.run
    _feed(digest, [getattr(run, f.name) for f in fields(run)])
    for model in vehicle.models:
        _feed(digest, model.name)
        _feed(digest, list(model.params))
    _feed(digest, vehicle.lumped is not None)
    return digest.hexdigest()


def header_lines(vehicle: CompiledVehicle) -> list[str]:
    """The metadata lines a run's CSV starts with (no line ends)."""
    source = str(Path(vehicle.source).resolve()) if vehicle.source else ""
    return [
        f"{PREFIX}urblc: {__version__}",
        f"{PREFIX}vehicle: {vehicle.name}",
        f"{PREFIX}vehicle_sha256: {vehicle_digest(vehicle)}",
        f"{PREFIX}vehicle_source: {source}",
    ]


def interrupted_line(t: float) -> str:
    """The last line of a run stopped early at simulated time t [s]."""
    return f"{PREFIX}interrupted: {t:.6f} s"


def read_meta(path: Path | str) -> dict[str, str]:
    """The ``# key: value`` lines at the top of a CSV (at most MAX_META_LINES, MAX_META_BYTES)."""
    meta: dict[str, str] = {}
    with open(path, encoding="utf-8", errors="replace") as handle:
        read = 0
        for _ in range(MAX_META_LINES):
            line = handle.readline(MAX_META_BYTES - read)
            read += len(line)
            if not line.startswith(PREFIX.strip()):
                break
            key, sep, value = line[1:].strip().partition(":")
            if sep:
                meta[key.strip()] = value.strip()
            if read >= MAX_META_BYTES:
                break
    return meta
