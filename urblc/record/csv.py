"""CSV export of a trajectory: one row per output period, units in the header, atomic write."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from urblc.atomic import atomic_write
from urblc.compile.vehicle import CompiledVehicle
from urblc.models import water_velocity
from urblc.models.propeller import kernels
from urblc.rotations import quat_to_rpy, world_to_body
from urblc.runtime.simulate import Trajectory


def columns(vehicle: CompiledVehicle, traj: Trajectory) -> tuple[list[str], np.ndarray]:
    """Header names (with units) and the table."""
    prop = kernels.propeller(vehicle.thrusters, vehicle.thruster_axes, vehicle.thruster_positions)
    n = prop.n
    nv = 6 + n
    nu = traj.y[:, :6]
    omega = traj.y[:, 6:nv]
    relative = nu.copy()  # the propellers see the flow relative to the water
    flow = water_velocity(vehicle.models, traj.time)
    relative[:, :3] -= world_to_body(traj.q[:, 3:7], flow.T)
    va = relative @ prop.G.T
    current = traj.y[:, nv : nv + n]
    voltage = traj.y[:, nv + n :]
    thrust = kernels.thrust(prop, prop.dir * omega, va, voltage)
    head = [
        "time [s]",
        "x [m]",
        "y [m]",
        "z [m]",
        "qx [1]",
        "qy [1]",
        "qz [1]",
        "qw [1]",
        "roll [rad]",
        "pitch [rad]",
        "yaw [rad]",
        "u [m/s]",
        "v [m/s]",
        "w [m/s]",
        "p [rad/s]",
        "q [rad/s]",
        "r [rad/s]",
    ]
    blocks = [
        traj.time[:, None],
        traj.q[:, :7],
        quat_to_rpy(traj.q[:, 3:7]),
        nu,
    ]
    for j, name in enumerate(vehicle.thruster_names):
        head += [
            f"{name}_command [1]",
            f"{name}_voltage [V]",
            f"{name}_speed [rad/s]",
            f"{name}_thrust [N]",
            f"{name}_current [A]",
        ]
        blocks.append(
            np.column_stack(
                (traj.command[:, j], voltage[:, j], omega[:, j], thrust[:, j], current[:, j])
            )
        )
    return head, np.hstack(blocks)


def write_csv(vehicle: CompiledVehicle, traj: Trajectory, path: Path) -> None:
    """Write the trajectory as CSV; a temp file renamed into place, so never half-written."""
    head, table = columns(vehicle, traj)
    table = np.where(table == 0.0, 0.0, table)  # no "-0" in the output
    buf = io.StringIO()
    np.savetxt(buf, table, fmt="%.9g", delimiter=",", header=",".join(head), comments="")
    with atomic_write(path) as out:
        out.write(buf.getvalue())
