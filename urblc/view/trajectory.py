"""The trajectory part of a view's data block: a run's poses and thruster columns.

Read from a CSV that ``urblc run`` wrote (``urblc.record.run_csv.read_run``, which skips and
keeps its metadata lines), or from a trajectory in memory, and checked
(``urblc.view.html`` describes the block and writes the page). ``vehicle_for_run`` finds
the vehicle that flew a CSV from its metadata (``urblc.record.meta``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from urblc.errors import SpecError, UrblcError
from urblc.record.run_csv import POSE_COLUMNS, RunCsv, read_run

if TYPE_CHECKING:
    from urblc.compile.vehicle import CompiledVehicle

MAX_FRAMES = 100_000  # a longer run is shown at every k-th row (a note says so)
FLEW_IT = "give the vehicle that flew it with --vehicle"


def vehicle_for_run(run: RunCsv, spec: str | Path | None) -> CompiledVehicle:
    """The vehicle to view a run's CSV with.

    ``spec`` (``--vehicle``) if given, refused if the CSV's ``vehicle_sha256`` says another
    vehicle flew it; else the vehicle at the CSV's ``vehicle_source``, refused if that file
    is gone or does not compile to the vehicle that flew the run. A CSV without metadata
    (older files): ``spec`` or the default BlueROV2, as before.
    """
    from urblc.record.meta import vehicle_digest
    from urblc.resolve import load_any_vehicle

    digest = _digest(run)
    if digest is None or spec is not None:
        vehicle = load_any_vehicle(spec)
        check_vehicle(run, vehicle)
        return vehicle
    flown = run.meta.get("vehicle") or "?"
    source = run.meta.get("vehicle_source", "")
    source_line = run.meta_lines.get("vehicle_source", run.meta_lines["vehicle_sha256"])
    if not source:
        raise SpecError(
            run.path,
            "vehicle_source",
            f"expected the file of vehicle {flown}, found none; {FLEW_IT}",
            source_line,
        )
    if not Path(source).is_file():
        raise SpecError(
            run.path,
            "vehicle_source",
            f"the file of vehicle {flown}, {source}, no longer exists; {FLEW_IT}",
            source_line,
        )
    vehicle = load_any_vehicle(source)
    now = vehicle_digest(vehicle)
    if now != digest:
        raise SpecError(
            run.path,
            "vehicle_sha256",
            f"{source} compiles to {vehicle.name} ({now[:12]}…), not to the vehicle that flew "
            f"this run ({flown}, {digest[:12]}…): it has changed since, or the run flew a build "
            "artifact of it (urblc build); " + FLEW_IT,
            run.meta_lines["vehicle_sha256"],
        )
    return vehicle


def _digest(run: RunCsv) -> str | None:
    """The CSV's ``vehicle_sha256`` (None: a CSV without metadata), checked for its form."""
    digest = run.meta.get("vehicle_sha256")
    if digest is not None and (
        len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest)
    ):
        raise SpecError(
            run.path,
            "vehicle_sha256",
            f"expected 64 hex digits, found {digest!r}",
            run.meta_lines["vehicle_sha256"],
        )
    return digest


def check_vehicle(run: RunCsv, vehicle: CompiledVehicle) -> None:
    """Refuse a CSV whose metadata says that another vehicle flew it."""
    from urblc.record.meta import vehicle_digest

    digest = _digest(run)
    if digest is None:
        return
    mine = vehicle_digest(vehicle)
    if mine != digest:
        flown = run.meta.get("vehicle") or "?"
        raise SpecError(
            run.path,
            "vehicle_sha256",
            f"this run was flown by vehicle {flown} ({digest[:12]}…), not by vehicle "
            f"{vehicle.name} ({mine[:12]}…); view it with the vehicle that flew it",
            run.meta_lines["vehicle_sha256"],
        )


def _from_columns(
    vehicle: CompiledVehicle, head: list[str], table: np.ndarray, where: str
) -> dict[str, Any]:
    index = {name: k for k, name in enumerate(head)}
    for name in ["time [s]", *POSE_COLUMNS]:
        if name not in index:
            raise UrblcError(f"{where}: not a urblc trajectory (no column '{name}')")
    listed = [name[: -len("_thrust [N]")] for name in head if name.endswith("_thrust [N]")]
    if listed and listed != list(vehicle.thruster_names):
        raise UrblcError(
            f"{where}: its thrusters ({', '.join(listed)}) are not those of vehicle "
            f"{vehicle.name} ({', '.join(vehicle.thruster_names)}); view it with the vehicle "
            "that flew it"
        )
    thrust = (
        np.column_stack([table[:, index[f"{name}_thrust [N]"]] for name in listed])
        if listed
        else None
    )
    return {
        "time": table[:, index["time [s]"]],
        "position": table[:, [index[c] for c in POSE_COLUMNS[:3]]],
        "quaternion": table[:, [index[c] for c in POSE_COLUMNS[3:]]],
        "thrust": thrust,
    }


def _ordinal(k: int) -> str:
    if 10 <= k % 100 <= 20:
        return f"{k}th"
    return f"{k}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th') }"


def trajectory_data(vehicle: CompiledVehicle, source: Any) -> dict[str, Any]:
    """The ``trajectory`` entry of a page's data block; ``UrblcError`` if it is not one.

    ``source``: a CSV's path or its ``RunCsv``, a mapping of arrays or a runtime
    ``Trajectory`` (see ``urblc.view.html.playback_view``).
    """
    interrupted = None
    notes: list[str] = []
    if isinstance(source, str | Path):
        source = read_run(source)
    if isinstance(source, RunCsv):
        check_vehicle(source, vehicle)
        arrays = _from_columns(vehicle, source.head, source.table, str(source.path))
        label = source.path.name
        interrupted = source.interrupted
        notes += source.warnings
    elif isinstance(source, Mapping):
        arrays = dict(source)
        label = str(arrays.pop("source", "trajectory"))
        interrupted = arrays.pop("interrupted", None)
    elif hasattr(source, "q") and hasattr(source, "time"):  # a runtime Trajectory
        from urblc.record.csv import columns

        head, table = columns(vehicle, source)
        arrays = _from_columns(vehicle, head, table, "trajectory")
        label = "simulated trajectory"
    else:
        raise TypeError(f"cannot view a trajectory from {type(source).__name__}")
    try:
        time = np.asarray(arrays["time"], dtype=float).reshape(-1)
        n = len(time)
        position = np.asarray(arrays["position"], dtype=float).reshape(n, 3)
        quaternion = np.asarray(arrays["quaternion"], dtype=float).reshape(n, 4)
        thrust = arrays.get("thrust")
        m = len(vehicle.thruster_names)
        thrust = None if thrust is None else np.asarray(thrust, dtype=float).reshape(n, m)
        interrupted = None if interrupted is None else float(interrupted)
    except (KeyError, ValueError, TypeError) as err:
        raise UrblcError(f"{label}: not a trajectory ({err})") from None
    if n == 0:
        raise UrblcError(f"{label}: the trajectory has no rows")
    if np.any(np.diff(time) <= 0):
        raise UrblcError(f"{label}: times must increase from row to row")
    for name, array in (("time", time), ("position", position), ("quaternion", quaternion)):
        if not np.all(np.isfinite(array)):
            raise UrblcError(f"{label}: {name} has values that are not finite numbers")
    if thrust is not None and not np.all(np.isfinite(thrust)):
        raise UrblcError(f"{label}: thrust has values that are not finite numbers")
    if interrupted is not None and not math.isfinite(interrupted):
        raise UrblcError(f"{label}: the time it was interrupted at is not a finite number")
    norms = np.linalg.norm(quaternion, axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-3):
        raise UrblcError(f"{label}: quaternions (qx, qy, qz, qw) must have unit length")
    if n > MAX_FRAMES:
        step = math.ceil(n / MAX_FRAMES)
        rows = np.unique(np.append(np.arange(0, n, step), n - 1))
        notes.append(
            f"{label}: {n} rows, more than the {MAX_FRAMES} a page plays; shown at every "
            f"{_ordinal(step)} row ({len(rows)} frames, the last row included)"
        )
        time, position, quaternion = time[rows], position[rows], quaternion[rows]
        thrust = None if thrust is None else thrust[rows]

    def exact(values: np.ndarray) -> list[float]:  # what the CSV holds: 9 significant digits
        return [float(f"{v:.9g}") for v in np.asarray(values, dtype=float).ravel()]

    return {
        "source": label,
        "time": exact(time),
        "position": exact(position),
        "quaternion": exact(quaternion),
        "thrusters": list(vehicle.thruster_names),
        "thrust": None if thrust is None else [exact(thrust[:, j]) for j in range(thrust.shape[1])],
        "interrupted": interrupted,
        "notes": notes,
    }
