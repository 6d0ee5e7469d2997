"""Trajectory plots from a run's CSV, like the paper's figures 14 and 16 (matplotlib).

Six panels against time: position (world), attitude (roll, pitch, yaw), body linear
velocity, body angular velocity, thruster commands, thrusts. Axis labels carry the units
of the CSV header.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from urblc.atomic import atomic_write
from urblc.errors import UrblcError

PANELS = (
    ("Position (world, ENU)", ("x", "y", "z"), "[m]"),
    ("Attitude", ("roll", "pitch", "yaw"), "[deg]"),
    ("Body linear velocity (FLU)", ("u", "v", "w"), "[m/s]"),
    ("Body angular velocity (FLU)", ("p", "q", "r"), "[deg/s]"),
    ("Thruster commands", ("_command",), "[1]"),
    ("Thrust", ("_thrust",), "[N]"),
)
DEGREES = {"roll", "pitch", "yaw", "p", "q", "r"}


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Column names (without units) and the table of a ``urblc run`` CSV."""
    path = Path(path)
    try:
        with path.open(encoding="utf-8", newline="") as handle:
            rows = list(csv.reader(handle))
    except FileNotFoundError:
        raise UrblcError(f"{path}: CSV file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise UrblcError(f"{path}: cannot read CSV ({err})") from None
    if len(rows) < 2 or not rows[0] or rows[0][0] != "time [s]":
        raise UrblcError(f"{path}: not a urblc trajectory CSV (expected a 'time [s]' column)")
    names = [head.split(" [", 1)[0] for head in rows[0]]
    for needed in ("x", "y", "z", "qx", "qy", "qz", "qw"):
        if needed not in names:
            raise UrblcError(f"{path}: not a urblc trajectory CSV (no '{needed}' column)")
    try:
        table = np.array([[float(v) for v in row] for row in rows[1:]])
    except ValueError as err:
        line = next(i for i, row in enumerate(rows[1:], 2) if not _numeric(row))
        raise UrblcError(f"{path}:{line}: not a number ({err})") from None
    if table.ndim != 2 or table.shape[1] != len(names):
        raise UrblcError(f"{path}: rows do not have {len(names)} columns")
    return names, table


def _numeric(row: list[str]) -> bool:
    try:
        [float(v) for v in row]
    except ValueError:
        return False
    return True


def figure(names: list[str], table: np.ndarray, title: str = ""):
    """The six-panel figure (a matplotlib ``Figure``, not shown)."""
    from matplotlib.figure import Figure

    time = table[:, names.index("time")]
    fig = Figure(figsize=(12, 10), dpi=100, layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    for ax, (panel, keys, unit) in zip(axes.ravel(), PANELS, strict=True):
        for i, name in enumerate(names):
            wanted = name in keys or any(k.startswith("_") and name.endswith(k) for k in keys)
            if not wanted:
                continue
            suffix = keys[0] if keys[0].startswith("_") else ""
            label = name[: -len(suffix)] if suffix else name
            values = table[:, i]
            if name in DEGREES:
                values = np.degrees(np.unwrap(values) if name == "yaw" else values)
            ax.plot(time, values, label=label, linewidth=1.2)
        ax.set_title(panel)
        ax.set_ylabel(unit.strip("[]").join("[]") if unit else "")
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best", fontsize="small", ncols=2)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig


def plot_csv(csv_path: Path, out: Path) -> Path:
    """Write the figure of a run to ``out`` (.png or .svg), atomically."""
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise UrblcError(f"{out}: plots are written as .png or .svg, not '.{fmt}'")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UrblcError(
            "plotting needs matplotlib: pip install 'urblc[viz]' (or pip install matplotlib)"
        ) from None
    names, table = read_csv(csv_path)
    fig = figure(names, table, title=Path(csv_path).name)
    with atomic_write(out, "wb") as handle:
        fig.savefig(handle, format=fmt, metadata={"Software": None} if fmt == "png" else None)
    return out
