"""A uniform water current: constant, or a time series sampled once per control period.

Drag and propellers see the vehicle's velocity relative to the water; this model only
supplies the water's velocity in the world (the others read it as ``flow``/``rel``).
"""

from __future__ import annotations

import functools
import itertools
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from urblc.models.base import CompileContext, ForceModel, ModelSummary, Section

if TYPE_CHECKING:
    from urblc.spec import Frozen


@functools.cache
def keys() -> type[Frozen]:
    """Its keys: a pydantic model, built when an overlay is read (artifacts run without)."""
    from pydantic import Field, field_validator

    from urblc.spec import Frozen, Number, Vec3

    class CurrentSection(Frozen):
        """The water current (a key of `water`)."""

        current: Vec3 | list[tuple[Number, Number, Number, Number]] = Field(
            (0.0, 0.0, 0.0),
            description="uniform water velocity in the world (ENU) [m/s]: [vx, vy, vz], or a "
            "time series of rows [t, vx, vy, vz] ([s], [m/s]; linear between rows, held before "
            "the first and after the last, sampled once per control period); drag and "
            "propellers see the vehicle's velocity relative to it",
        )

        @field_validator("current")
        @classmethod
        def _times_increase(cls, current: Any) -> Any:
            if isinstance(current, list):
                if not current:
                    raise ValueError("a current time series needs at least one [t, vx, vy, vz] row")
                times = [row[0] for row in current]
                if any(b <= a for a, b in itertools.pairwise(times)):
                    raise ValueError("the times of a current time series must increase")
            return current

    return CurrentSection


class Params(NamedTuple):
    """The current's arrays."""

    current: np.ndarray  # [m/s] (3,) constant, or rows [t, vx, vy, vz] ([s], [m/s])


def compile_current(ctx: CompileContext) -> Params | None:
    """The current as an array; None for still water."""
    value = ctx.sections["current"].current
    if isinstance(value, tuple):
        array = np.array(value, dtype=float).reshape(-1)
        return Params(array) if np.any(array) else None
    return Params(np.array(value, dtype=float).reshape(-1, 4))


def flow(p: Params, t: Any) -> np.ndarray:
    """Water velocity in the world at time(s) t [m/s]: shape (3,) or (len(t), 3)."""
    t = np.asarray(t, dtype=float)
    if p.current.ndim == 1:
        return np.broadcast_to(p.current, (*t.shape, 3)).copy()
    times = p.current[:, 0]
    return np.stack([np.interp(t, times, p.current[:, i]) for i in (1, 2, 3)], axis=-1)


def check(p: Params) -> None:
    """(3,) or (m, 4) with increasing times."""
    c = p.current
    if not (c.shape == (3,) or (c.ndim == 2 and c.shape[1] == 4 and len(c) > 0)):
        raise ValueError(f"current has shape {c.shape}, expected (3,) or (m, 4)")
    if c.ndim == 2 and np.any(np.diff(c[:, 0]) <= 0):
        raise ValueError("the times of the current must increase")


def summary(p: Params | None, vehicle: Any) -> ModelSummary:
    """The current in the water line and the JSON."""
    if p is None:
        return ModelSummary(json={"current_m_s": [0.0, 0.0, 0.0]}, water=["no current"])
    if p.current.ndim == 2:
        words = f"current: a time series of {len(p.current)} rows"
    else:
        words = "current (" + ", ".join(f"{c:g}" for c in p.current) + ") m/s"
    return ModelSummary(json={"current_m_s": p.current.tolist()}, water=[words])


MODEL = ForceModel(
    name="current",
    params=Params,
    compile=compile_current,
    section=Section(("water",), keys),
    summary=summary,
    check=check,
    flow=flow,
    in_time=lambda p: p.current.ndim == 2,
)
