"""Reading a run's CSV: the one reader ``urblc plot`` and ``urblc view`` share.

``read_run`` skips the ``# key: value`` metadata lines (``urblc.record.meta``) and keeps
them, reads at most ``MAX_CSV_BYTES`` a line at a time, and refuses anything that is not a
run's CSV with ``file:line: what was expected`` (``CsvError``). One thing it forgives: a
last line cut off mid-row (a copy or a run stopped mid-write) is left out, with a warning.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np

from urblc.errors import SpecError, UrblcError

MAX_CSV_BYTES = 2_000_000_000  # a run's CSV larger than this is refused (2 GB)
MAX_LINE_BYTES = 1 << 20  # a line longer than this is not a run's CSV (1 MiB)
POSE_COLUMNS = ("x [m]", "y [m]", "z [m]", "qx [1]", "qy [1]", "qz [1]", "qw [1]")
HEADER = "time [s]," + ",".join(POSE_COLUMNS) + ",…"
_HEAD_FIELD = re.compile(r"[^\s,\[\]][^,\[\]]* \[[^,\[\]]*\]")
_CHUNK = 4096  # rows converted at a time


class CsvError(SpecError):
    """A run's CSV cannot be read: ``file:line: what was expected`` (or ``file: ...``)."""


@dataclass(frozen=True)
class RunCsv:
    """A run's CSV as read: its header (with units), rows and metadata.

    ``lines[k]`` is the file line (from 1) of row k; ``meta`` the leading ``# key: value``
    lines and ``meta_lines`` where each was; ``interrupted`` the simulated time [s] of a
    trailing ``# interrupted: <t> s`` line (None: the run was not interrupted);
    ``warnings`` what was forgiven (a cut-off last line), each ``file:line: ...``.
    """

    path: Path
    head: list[str]
    table: np.ndarray
    lines: np.ndarray
    meta: dict[str, str]
    meta_lines: dict[str, int]
    interrupted: float | None
    warnings: tuple[str, ...]

    @property
    def names(self) -> list[str]:
        """The column names without their units."""
        return [head.split(" [", 1)[0] for head in self.head]

    @property
    def vehicle(self) -> str | None:
        """The name of the vehicle that flew the run, if the CSV says."""
        return self.meta.get("vehicle") or None


class _Lines:
    """A binary file's lines, decoded and bounded; ``count`` is the last line's number."""

    def __init__(self, path: Path, handle: IO[bytes]) -> None:
        self.path, self.handle, self.count = path, handle, 0

    def __iter__(self) -> Iterator[tuple[int, str, bool]]:
        while True:
            raw = self.handle.readline(MAX_LINE_BYTES + 1)
            if not raw:
                return
            self.count += 1
            ended = raw.endswith(b"\n")
            if len(raw) > MAX_LINE_BYTES and not ended:
                raise CsvError(
                    self.path,
                    None,
                    f"expected lines of at most {MAX_LINE_BYTES >> 20} MiB, found a longer one"
                    " (not a run's CSV)",
                    self.count,
                )
            if b"\0" in raw:
                raise CsvError(
                    self.path, None, "expected text, found a NUL byte (a binary file?)", self.count
                )
            try:
                text = raw.decode("utf-8-sig" if self.count == 1 else "utf-8")
            except UnicodeDecodeError as err:
                raise CsvError(
                    self.path,
                    None,
                    f"expected UTF-8 text, found the byte 0x{raw[err.start]:02x} (a binary file?)",
                    self.count,
                ) from None
            yield self.count, text.rstrip("\r\n"), ended


def _comment(text: str) -> tuple[str, str] | None:
    """``# key: value`` -> (key, value); another comment -> None."""
    key, sep, value = text.strip()[1:].strip().partition(":")
    return (key.strip(), value.strip()) if sep else None


def _header(path: Path, text: str, line: int) -> list[str]:
    head = [field.strip() for field in text.split(",")]
    if head[0] != "time [s]":
        got = text if len(text) <= 60 else text[:57] + "..."
        raise CsvError(path, None, f"expected urblc's header row '{HEADER}', found {got!r}", line)
    for k, field in enumerate(head, 1):
        if not _HEAD_FIELD.fullmatch(field):
            what = f"column {k} of the header: expected 'name [unit]', found {field!r}"
            raise CsvError(path, None, what, line)
    for name in POSE_COLUMNS:
        if name not in head:
            raise CsvError(
                path, None, f"expected urblc's header row '{HEADER}': no column '{name}'", line
            )
    seen: set[str] = set()
    for field in head:
        if field in seen:
            raise CsvError(path, None, f"expected each column once, found '{field}' twice", line)
        seen.add(field)
    return head


def _number(text: str) -> float | None:
    """What ``numpy.loadtxt`` reads as a number (no digit separators), else None."""
    if "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def _row(path: Path, head: list[str], text: str, line: int) -> list[float]:
    fields = text.split(",")
    if len(fields) != len(head):
        raise CsvError(
            path,
            None,
            f"expected {len(head)} values (one per header column), found {len(fields)}",
            line,
        )
    row = []
    for name, field in zip(head, fields, strict=True):
        value = _number(field)
        if value is None:
            raise CsvError(path, name, f"expected a number, found {field.strip()!r}", line)
        row.append(value)
    return row


def _convert(path: Path, head: list[str], texts: list[str], lines: list[int]) -> np.ndarray:
    try:
        block = np.loadtxt(texts, delimiter=",", ndmin=2, dtype=np.float64, comments=None)
    except ValueError:
        block = None
    if block is not None and block.shape == (len(texts), len(head)):
        return block
    # find the line at fault (numpy's message counts rows, not the file's lines)
    return np.array([_row(path, head, t, n) for t, n in zip(texts, lines, strict=True)])


def read_run(path: Path | str) -> RunCsv:
    """Read and check a run's CSV; ``CsvError`` (``file:line: ...``) if it is not one.

    Refused: no file, more than ``MAX_CSV_BYTES``, binary data, an empty file, a header
    that is not urblc's, no rows, a row of the wrong length or with something other than a
    number, a value that is not finite, times that do not increase, a quaternion that is not
    of unit length. Left out with a warning (``RunCsv.warnings``): a last line that has no
    line end and is not a whole row.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise UrblcError(f"{path}: CSV file not found") from None
    except OSError as err:
        raise UrblcError(f"{path}: cannot read CSV ({err.strerror or err})") from None
    if size > MAX_CSV_BYTES:
        raise UrblcError(
            f"{path}: expected a run's CSV of at most {MAX_CSV_BYTES / 1e9:g} GB "
            f"({MAX_CSV_BYTES} bytes), found {size} bytes (fly it again with a longer "
            "--output-period, or cut it)"
        )
    try:
        with path.open("rb") as handle:
            return _parse(path, _Lines(path, handle))
    except OSError as err:
        raise UrblcError(f"{path}: cannot read CSV ({err.strerror or err})") from None


def _parse(path: Path, lines: _Lines) -> RunCsv:
    meta: dict[str, str] = {}
    meta_lines: dict[str, int] = {}
    head: list[str] | None = None
    rows = iter(lines)
    for number, text, _ended in rows:
        if text.lstrip().startswith("#"):
            pair = _comment(text)
            if pair is not None:
                meta[pair[0]], meta_lines[pair[0]] = pair[1], number
        elif text.strip():
            head = _header(path, text, number)
            break
    if head is None:
        found = "an empty file" if lines.count == 0 else "the end of the file"
        raise CsvError(
            path, None, f"expected urblc's header row '{HEADER}', found {found}", lines.count + 1
        )
    header_line = lines.count
    blocks: list[np.ndarray] = []
    numbers: list[np.ndarray] = []
    texts: list[str] = []
    where: list[int] = []
    pending: tuple[int, str, bool] | None = None  # the last row seen, held back
    interrupted: float | None = None
    cut: list[str] = []

    def flush() -> None:
        if texts:
            blocks.append(_convert(path, head, texts, where))
            numbers.append(np.array(where, dtype=np.int64))
            texts.clear()
            where.clear()

    for number, text, ended in rows:
        if text.lstrip().startswith("#"):
            pair = _comment(text)
            if pair is not None and pair[0] == "interrupted":
                interrupted = _interrupted(path, pair[1], number, ended, cut)
            continue
        if not text.strip():
            continue
        if pending is not None:
            texts.append(pending[1])
            where.append(pending[0])
            if len(texts) >= _CHUNK:
                flush()
        pending = (number, text, ended)
    dropped = None  # (line, values) of a last row cut off mid-write
    if pending is not None:
        number, text, ended = pending
        values = text.split(",")
        whole = len(values) == len(head) and all(_number(v) is not None for v in values)
        if not ended and number == lines.count and not whole:
            dropped = (number, len(values))
        else:
            texts.append(text)
            where.append(number)
    flush()
    if dropped is not None and blocks:
        cut.append(
            f"{path}:{dropped[0]}: the last line is cut off ({dropped[1]} of {len(head)} values,"
            f" no line end); left it out: the run ends at {blocks[-1][-1, 0]:.9g} s"
        )
    if not blocks:
        raise CsvError(
            path,
            None,
            f"expected rows of numbers after the header (line {header_line}), found "
            + ("only a cut-off line" if dropped else "the end of the file"),
            dropped[0] if dropped else lines.count + 1,
        )
    table = np.vstack(blocks)
    row_lines = np.concatenate(numbers)
    _check(path, head, table, row_lines)
    return RunCsv(path, head, table, row_lines, meta, meta_lines, interrupted, tuple(cut))


def _interrupted(path: Path, value: str, line: int, ended: bool, cut: list[str]) -> float | None:
    """The time of ``# interrupted: <t> s``; a malformed one is refused unless cut off."""
    number = value[:-1].strip() if value.endswith("s") else value
    t = _number(number)
    if t is not None and np.isfinite(t):
        return t
    if not ended:  # the file's last line, cut off mid-write
        cut.append(f"{path}:{line}: the last line is cut off ('# interrupted: {value}'): left out")
        return None
    raise CsvError(path, "interrupted", f"expected '<time> s', found {value!r}", line)


def _check(path: Path, head: list[str], table: np.ndarray, lines: np.ndarray) -> None:
    bad = np.argwhere(~np.isfinite(table))
    if len(bad):
        r, c = bad[0]
        raise CsvError(
            path, head[c], f"expected a finite number, found {table[r, c]}", int(lines[r])
        )
    time = table[:, 0]
    back = np.nonzero(np.diff(time) <= 0)[0]
    if len(back):
        k = int(back[0]) + 1
        raise CsvError(
            path,
            "time [s]",
            f"expected a time after the row before's {time[k - 1]:.9g} s, found {time[k]:.9g}",
            int(lines[k]),
        )
    quaternion = table[:, [head.index(c) for c in POSE_COLUMNS[3:]]]
    norms = np.linalg.norm(quaternion, axis=1)
    off = np.nonzero(np.abs(norms - 1.0) > 1e-3)[0]
    if len(off):
        k = int(off[0])
        raise CsvError(
            path,
            "qx, qy, qz, qw",
            f"expected a unit quaternion, found one of length {norms[k]:.6g}",
            int(lines[k]),
        )


# --------------------------------------------------------------------------------------------
# the figure


def read_csv(path: Path | str) -> tuple[list[str], np.ndarray]:
    """Column names (without units) and the table of a run's CSV (``read_run``, checked)."""
    run = read_run(path)
    return run.names, run.table
