"""CSV export of a run: which vehicle flew it, units in the header, rows streamed, atomic.

A run's CSV starts with the ``# key: value`` lines of ``urblc.record.meta.header_lines``,
then the header row (names with units), then one row per output period; a run stopped
early ends with ``urblc.record.meta.interrupted_line``. ``CsvWriter`` takes the rows as a
run makes them (it is a ``urblc.runtime.simulate.RowSink``) and writes them a chunk at a
time, so memory does not grow with the run; ``stream_csv`` writes through a temp file
renamed into place (``urblc.atomic``), so a file is never left half-written.

Numbers are C's ``%.9g`` (nine significant digits; -0 written as 0), the text
``np.savetxt(fmt="%.9g")`` wrote, made by ``format_rows`` several times faster.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Iterator
from contextlib import contextmanager
from fractions import Fraction
from pathlib import Path
from typing import IO

import numpy as np

from urblc.atomic import atomic_write
from urblc.compile.vehicle import CompiledVehicle
from urblc.models import water_velocity
from urblc.models.propeller import kernels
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


# --- %.9g, vectorised ------------------------------------------------------------------------
#
# Each value becomes its C "%.9g" text in a 16-byte record (two little-endian 64-bit words,
# unused bytes 0), then the zero bytes are dropped. For 1e-99 <= |x| < 1e99: the decimal
# exponent e comes exactly from the binary one and a table of the least double >= 10^e;
# m = round(|x|·10^(8-e)) is the nine-digit mantissa (the product is within 3e-7 of the
# exact one, so unless it is within 1e-5 of a rounding tie m is what C rounds to); %g then
# writes m's digits with a '.' (fixed notation for -4 <= e <= 8), a '-' / '0.000' prefix and
# an 'e±XX' suffix, trailing zeros dropped. Values outside that range, non-finite ones and
# near-ties (about 1 in 50 000) go through Python's own '%.9g', their whole row with them.

_EMAX = 99  # |e| handled by the vector path
_OFF = _EMAX + 1  # table index of exponent e: e + _OFF
_BLOCK = 4096  # values formatted at once (their temporaries stay in the CPU's caches)
_ALL = (1 << 64) - 1


def _word(text: str) -> int:
    """Up to 8 ASCII characters as a little-endian 64-bit word (first character lowest)."""
    return int.from_bytes(text.encode("ascii").ljust(8, b"\0"), "little")


def _least_double_at_least(e: int) -> float:
    exact = Fraction(10) ** e
    d = float(exact)
    return d if Fraction(d) >= exact else float(np.nextafter(d, np.inf))


def _fixed(e: int) -> bool:
    """Whether %.9g writes exponent e in fixed notation."""
    return -4 <= e <= 8


def _floor_log10_pow2(k: int) -> int:
    """floor(log10(2^k)), exactly."""
    return len(str(2**k)) - 1 if k >= 0 else -len(str(2**-k))


class _Tables:
    """Lookup tables of ``format_rows`` (built once, on first use)."""

    def __init__(self) -> None:
        exps = range(-_OFF, _EMAX + 3)
        u64 = np.uint64
        self.ne = len(exps)
        # by e + _OFF
        self.thr_next = np.array([_least_double_at_least(e + 1) for e in exps])
        self.scale = np.array([float(Fraction(10) ** (8 - e)) for e in exps])
        self.suffix = np.array(
            [(0 if _fixed(e) else _word(f"e{e:+03d}")) | (ord(",") << 32) for e in exps],
            dtype=u64,
        )
        # by biased binary exponent: floor(log10) of the binade's low end (or of 1)
        self.exp_index = np.array(
            [
                min(max(_floor_log10_pow2(b - 1023), -_OFF), _EMAX) + _OFF if b else _OFF
                for b in range(2048)
            ],
            dtype=np.intp,
        )
        self.digits3 = np.array([_word(f"{i:03d}") for i in range(1000)], dtype=u64)
        self.zeros = u64(_word("0" * 8))
        # by (e + _OFF) · 10 + significant digits (0: the value 0)
        trunc_lo, trunc_hi, keep, dot_lo, dot_hi, shift = ([] for _ in range(6))
        for e in exps:
            f = _fixed(e)
            for nd in range(10):
                if nd == 0:
                    kept, p = 1, 0
                elif f and e >= 0:
                    kept, p = max(nd, e + 1), (e + 1 if nd > e + 1 else 0)
                elif f:
                    kept, p = nd, 0
                else:
                    kept, p = nd, (1 if nd > 1 else 0)
                trunc_lo.append(_ALL if kept >= 8 else (1 << (8 * kept)) - 1)
                trunc_hi.append(0xFF if kept == 9 else 0)
                if 0 < p <= 7:  # a '.' after p digits of the low word
                    keep.append((1 << (8 * p)) - 1)
                    dot_lo.append(ord(".") << (8 * p))
                    dot_hi.append(0)
                else:  # none, or after the eighth digit
                    keep.append(_ALL)
                    dot_lo.append(0)
                    dot_hi.append(ord(".") if p == 8 else 0)
                shift.append(8 if p else 0)
        self.trunc_lo, self.trunc_hi, self.keep, self.dot_lo, self.dot_hi, self.shift = (
            np.array(v, dtype=u64) for v in (trunc_lo, trunc_hi, keep, dot_lo, dot_hi, shift)
        )
        # by (e + _OFF) + negative · ne: '-' and fixed notation's '0.000'
        prefixes = [
            ("-" if neg else "") + ("0." + "0" * (-e - 1) if _fixed(e) and e < 0 else "")
            for neg in (0, 1)
            for e in exps
        ]
        self.prefix = np.array([_word(p) for p in prefixes], dtype=u64)
        self.prefix_bits = np.array([8 * len(p) for p in prefixes], dtype=u64)
        self.prefix_carry = np.array([63 - 8 * len(p) for p in prefixes], dtype=u64)


@functools.cache
def _tables() -> _Tables:
    return _Tables()


def _format_block(x: np.ndarray, newline: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Records of the values x into ``out`` (len(x), 2); the mask of those left undone.

    ``newline``: per value, 0 (a ',' follows) or ord('\\n') ^ ord(',').
    """
    T = _tables()
    u1, u8, u16, u24, u48, u56 = (np.uint64(b) for b in (1, 8, 16, 24, 48, 56))
    a = np.abs(x)
    ok = (a < 1e99) & ((a >= 1e-99) | (a == 0))
    a = np.where(ok, a, 1.0)
    ei = T.exp_index[a.view(np.int64) >> 52]
    ei += a >= T.thr_next[ei]  # now exactly floor(log10 a) + _OFF
    s = a * T.scale[ei]
    r = np.rint(s)
    undone = ~ok
    undone |= np.abs(s - r) > 0.5 - 1e-5  # near a tie: C's exact rounding decides
    m = r.astype(np.int64)
    top = m == 1_000_000_000  # rounded up to the next power of ten
    m[top] = 100_000_000
    ei += top
    hi3 = m // 1_000_000
    m -= hi3 * 1_000_000
    mid3 = m // 1000
    m -= mid3 * 1000
    w = T.digits3[m]
    g_lo = T.digits3[hi3] | (T.digits3[mid3] << u24) | (w << u48)  # digits 1-8
    g_hi = w >> u16  # digit 9
    # significant digits: up to the last one that is not '0'
    nd = (np.frexp((g_lo ^ T.zeros).astype(np.float64))[1] + 7) >> 3
    nd[g_hi != ord("0")] = 9
    t = ei * 10 + nd
    g_lo &= T.trunc_lo[t]
    g_hi &= T.trunc_hi[t]
    kept = g_lo & T.keep[t]
    moved = g_lo ^ kept  # the digits after the '.', one byte further
    h_lo = kept | (moved << u8) | T.dot_lo[t]
    h_hi = (g_hi << T.shift[t]) | (moved >> u56) | T.dot_hi[t]
    p = ei + (x < 0) * T.ne
    bits = T.prefix_bits[p]
    out[:, 0] = (h_lo << bits) | T.prefix[p]
    out[:, 1] = (h_hi << bits) | ((h_lo >> u1) >> T.prefix_carry[p])
    out[:, 1] |= (T.suffix[ei] ^ (newline << np.uint64(32))) << u24  # bytes 11-15
    return undone


def format_rows(table: np.ndarray) -> bytes:
    """The rows of a 2-D float table as CSV text: ``%.9g`` values, ',' between, '\\n' after.

    The same text as ``np.savetxt(buffer, table + 0.0, fmt="%.9g", delimiter=",")``.
    """
    table = np.asarray(table, dtype=np.float64)
    n, c = table.shape
    if n == 0 or c == 0:
        return b"" if c else b"\n" * n
    x = np.ascontiguousarray(table).ravel()
    per_block = max(1, _BLOCK // c) * c
    ends = np.zeros(c, dtype=np.uint64)
    ends[-1] = ord("\n") ^ ord(",")
    newline = np.tile(ends, per_block // c)
    out = np.empty((len(x), 2), dtype="<u8")
    undone = np.empty(len(x), dtype=bool)
    for lo in range(0, len(x), per_block):
        hi = min(len(x), lo + per_block)
        undone[lo:hi] = _format_block(x[lo:hi], newline[: hi - lo], out[lo:hi])
    raw = out.view(np.uint8).ravel()
    text = raw[raw != 0].tobytes()
    if undone.any():
        row_format = ",".join(["%.9g"] * c)
        lines = text.split(b"\n")
        with np.errstate(invalid="ignore"):  # a signalling NaN is written, not raised
            for i in np.flatnonzero(undone.reshape(n, c).any(axis=1)):
                lines[i] = (row_format % tuple((table[i] + 0.0).tolist())).encode("ascii")
        text = b"\n".join(lines)
    return text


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
