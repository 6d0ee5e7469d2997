"""CSV export of a run: which vehicle flew it, units in the header, rows streamed, atomic.

A run's CSV starts with the ``# key: value`` lines of ``urblc.record.meta.header_lines``,
then the header row (names with units), then one row per output period; a run stopped
early ends with ``urblc.record.meta.interrupted_line``. ``CsvWriter`` takes the rows as a
run makes them (it is a ``urblc.runtime.simulate.RowSink``) and writes them a chunk at a
time, so memory does not grow with the run; ``stream_csv`` writes through a temp file
renamed into place (``urblc.atomic``), so a file is never left half-written.

Numbers are C's ``%.9g`` (nine significant digits; -0 written as 0), the text
``np.savetxt(fmt="%.9g")`` wrote, made by ``urblc.record.float_text.format_rows`` several times
faster.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

import numpy as np

from urblc.atomic import atomic_write
from urblc.compile.vehicle import CompiledVehicle
from urblc.models import water_velocity
from urblc.models.propeller import kernels
from urblc.record.float_text import format_rows
from urblc.record.meta import header_lines, interrupted_line
from urblc.rotations import quat_to_rpy, world_to_body
from urblc.runtime.simulate import Trajectory

_STATE_COLUMNS = [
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


def column_names(vehicle: CompiledVehicle) -> list[str]:
    """The header row's names, with units."""
    head = list(_STATE_COLUMNS)
    for name in vehicle.thruster_names:
        head += [
            f"{name}_command [1]",
            f"{name}_voltage [V]",
            f"{name}_speed [rad/s]",
            f"{name}_thrust [N]",
            f"{name}_current [A]",
        ]
    return head


def columns(vehicle: CompiledVehicle, traj: Trajectory) -> tuple[list[str], np.ndarray]:
    """Header names (with units) and the table; each row depends on its own state only."""
    prop = vehicle.propeller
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
    blocks = [
        traj.time[:, None],
        traj.q[:, :7],
        quat_to_rpy(traj.q[:, 3:7]),
        nu,
    ]
    for j in range(len(vehicle.thruster_names)):
        blocks.append(
            np.column_stack(
                (traj.command[:, j], voltage[:, j], omega[:, j], thrust[:, j], current[:, j])
            )
        )
    return column_names(vehicle), np.hstack(blocks)


# --- writing ---------------------------------------------------------------------------------


class CsvWriter:
    """Writes a run's rows to a binary stream as they come: ``writer(t, q, y, u)``.

    The metadata lines and the header go out at once; rows are kept ``CHUNK`` at a time
    and written (and the stream flushed) when that many are in or ``FLUSH`` seconds of wall
    time have passed, whichever is first. ``close(stopped_at)`` writes the rest and, for a
    run stopped early, the ``# interrupted:`` line.
    """

    CHUNK = 1024  # rows held before they are written
    FLUSH = 0.5  # [s] of wall time: rows reach the file at least this often

    def __init__(self, vehicle: CompiledVehicle, stream: IO[bytes]) -> None:
        self.vehicle = vehicle
        self.stream = stream
        self.rows = 0  # rows written
        self.closed = False
        self._held = 0
        self._buffers: tuple[np.ndarray, ...] | None = None
        self._last_write = time.monotonic()
        lines = [*header_lines(vehicle), ",".join(column_names(vehicle))]
        stream.write(("\n".join(lines) + "\n").encode("utf-8"))

    def __call__(self, t: float, q: np.ndarray, y: np.ndarray, u: np.ndarray) -> None:
        """One row (copied)."""
        if self._buffers is None:
            c = self.CHUNK
            self._buffers = (np.empty(c), np.empty((c, len(q))), np.empty((c, len(y))),
                             np.empty((c, len(u))))  # fmt: skip
        times, qs, ys, us = self._buffers
        k = self._held
        times[k], qs[k], ys[k], us[k] = t, q, y, u
        self._held = k + 1
        if self._held == self.CHUNK or time.monotonic() - self._last_write >= self.FLUSH:
            self.flush()

    def write(self, traj: Trajectory) -> None:
        """A whole trajectory's rows (after those already given)."""
        self.flush()
        for lo in range(0, len(traj.time), self.CHUNK):
            part = slice(lo, lo + self.CHUNK)
            self._write(Trajectory(traj.time[part], traj.q[part], traj.y[part],
                                   traj.command[part], 0))  # fmt: skip
        self.stream.flush()

    def flush(self) -> None:
        """Write the rows held and flush the stream."""
        if self._held:
            assert self._buffers is not None
            k = self._held
            times, qs, ys, us = self._buffers
            self._write(Trajectory(times[:k], qs[:k], ys[:k], us[:k], 0))
            self._held = 0
        self.stream.flush()
        self._last_write = time.monotonic()

    def _write(self, part: Trajectory) -> None:
        self.stream.write(format_rows(columns(self.vehicle, part)[1]))
        self.rows += len(part.time)

    def close(self, stopped_at: float | None = None) -> None:
        """Write what is left; ``stopped_at`` [s]: the run was stopped early, there."""
        if self.closed:
            return
        self.flush()
        if stopped_at is not None:
            self.stream.write((interrupted_line(stopped_at) + "\n").encode("utf-8"))
        self.stream.flush()
        self.closed = True


@contextmanager
def stream_csv(vehicle: CompiledVehicle, path: Path | str) -> Iterator[CsvWriter]:
    """A ``CsvWriter`` onto a temp file beside ``path``, renamed into place on success.

    Leaving the block normally closes the writer (if the caller did not) and renames the
    file; an exception (a ``KeyboardInterrupt`` too) removes the temp file instead.
    """
    with atomic_write(path, "wb") as stream:
        writer = CsvWriter(vehicle, stream)
        yield writer
        writer.close()


def write_csv(vehicle: CompiledVehicle, traj: Trajectory, path: Path) -> None:
    """Write the trajectory as CSV; a temp file renamed into place, so never half-written."""
    with stream_csv(vehicle, path) as writer:
        writer.write(traj)
