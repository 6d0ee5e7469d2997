"""What a command profile means in time: its segments sampled at the control periods.

Shared by the profile as read from its YAML (``urblc.schema.profile.LoadedProfile``) and as
read back from the build cache (``urblc.compile.cache.Profile``), which flies without
pydantic: so this module imports no schema library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

AXES = ("surge", "sway", "heave", "roll", "pitch", "yaw")  # a demand's axes, in ν's order


def ramp(value: float | tuple[float, float], frac: np.ndarray) -> np.ndarray:
    """A segment's value across it: a constant, or a ramp [from, to] (frac 0 … 1)."""
    if isinstance(value, tuple):
        return value[0] + (value[1] - value[0]) * frac
    return np.full(frac.shape, float(value))


class Segments:
    """A profile's ``name``, ``duration`` and ``sample``, from its ``spec`` and ``path``.

    ``spec`` has ``duration`` and ``segments``; a segment's ``demand`` holds an attribute
    or a key per axis. The profile gives ``check_thrusters``.
    """

    spec: Any
    path: Path

    def check_thrusters(self, names: list[str]) -> None:
        """Every thruster named in the profile must exist on the vehicle."""
        raise NotImplementedError

    @property
    def name(self) -> str:
        """Profile name: the file stem."""
        return self.path.stem

    @property
    def duration(self) -> float:
        """Run length [s] the profile asks for."""
        if self.spec.duration is not None:
            return self.spec.duration
        return float(sum(seg.duration for seg in self.spec.segments))

    def sample(self, times: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Commands at ``times``: (demand [len, 6], thruster commands [len, n]).

        A segment contributes either a demand or thruster commands; the other is zero.
        Segment boundaries belong to the later segment.
        """
        self.check_thrusters(names)
        demand = np.zeros((len(times), 6))
        direct = np.zeros((len(times), len(names)))
        start = 0.0
        for seg in self.spec.segments:
            end = start + seg.duration
            mask = (times >= start - 1e-12) & (times < end - 1e-12)
            frac = (times[mask] - start) / seg.duration
            if seg.demand is not None:
                axes = seg.demand
                for j, axis in enumerate(AXES):
                    value = axes[axis] if isinstance(axes, dict) else getattr(axes, axis)
                    demand[mask, j] = ramp(value, frac)
            else:
                for name, value in (seg.thrusters or {}).items():
                    direct[mask, names.index(name)] = ramp(value, frac)
            start = end
        return demand, direct
