"""The trajectory part of a view's data block: a run's poses and thruster columns.

Read from a CSV that ``urblc run`` wrote, or from a trajectory in memory, and checked
(``urblc.view.html`` describes the block and writes the page).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from urblc.errors import UrblcError

if TYPE_CHECKING:
    from urblc.compile.vehicle import CompiledVehicle


_POSE_COLUMNS = ["x [m]", "y [m]", "z [m]", "qx [1]", "qy [1]", "qz [1]", "qw [1]"]


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        with path.open(encoding="utf-8") as stream:
            head = stream.readline().strip().split(",")
            table = np.loadtxt(stream, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise UrblcError(f"{path}: trajectory CSV not found") from None
    except (OSError, ValueError, UnicodeDecodeError) as err:
        raise UrblcError(f"{path}: not a urblc trajectory CSV ({err})") from None
    if table.size and table.shape[1] != len(head):
        raise UrblcError(
            f"{path}: not a urblc trajectory CSV ({table.shape[1]} values a row, "
            f"{len(head)} columns in the header)"
        )
    return head, table


def _from_columns(
    vehicle: CompiledVehicle, head: list[str], table: np.ndarray, where: str
) -> dict[str, Any]:
    index = {name: k for k, name in enumerate(head)}
    for name in ["time [s]", *_POSE_COLUMNS]:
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
        "position": table[:, [index[c] for c in _POSE_COLUMNS[:3]]],
        "quaternion": table[:, [index[c] for c in _POSE_COLUMNS[3:]]],
        "thrust": thrust,
    }


def trajectory_data(vehicle: CompiledVehicle, source: Any) -> dict[str, Any]:
    """The ``trajectory`` entry of a page's data block; ``UrblcError`` if it is not one."""
    if isinstance(source, str | Path):
        path = Path(source)
        head, table = _read_csv(path)
        arrays = _from_columns(vehicle, head, table, str(path))
        label = path.name
    elif isinstance(source, Mapping):
        arrays = dict(source)
        label = str(arrays.pop("source", "trajectory"))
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
    norms = np.linalg.norm(quaternion, axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-3):
        raise UrblcError(f"{label}: quaternions (qx, qy, qz, qw) must have unit length")

    def exact(values: np.ndarray) -> list[float]:  # what the CSV holds: 9 significant digits
        return [float(f"{v:.9g}") for v in np.asarray(values, dtype=float).ravel()]

    return {
        "source": label,
        "time": exact(time),
        "position": exact(position),
        "quaternion": exact(quaternion),
        "thrusters": list(vehicle.thruster_names),
        "thrust": None if thrust is None else [exact(thrust[:, j]) for j in range(thrust.shape[1])],
    }
