"""Command profiles: timed segments of per-thruster commands or 6-DOF demands.

```yaml
description: forward at half demand
segments:
  - duration: 2            # [s]
    demand: {surge: [0, 0.5]}   # a ramp from 0 to 0.5 over the segment
  - duration: 58
    demand: {surge: 0.5}        # constant
```
Demands are normalised: 1 is the largest pure wrench the thrusters can give on that axis.
Per-thruster commands ``thrusters: {name: u}`` are in [−1, 1] (voltage = u · supply).
After the last segment every command is zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, model_validator

from urblc.errors import SpecError
from urblc.schema.segments import AXES as AXES  # the demand axes, named here too
from urblc.schema.segments import Segments
from urblc.schema.yamlio import LineMap, load_yaml, validate
from urblc.spec import Finite, Frozen, not_a_number

MAX_DURATION = 1e8  # [s] (about three years) the longest segment or run a profile asks for
Duration = Annotated[Finite, Field(gt=0, le=MAX_DURATION)]


def _unit(value: Any, what: str = "") -> float:
    if isinstance(value, bool):
        raise ValueError(f"expected a number in [-1, 1]{what}, not a boolean")
    if isinstance(value, str | bytes):
        raise ValueError(not_a_number(value, what))
    if not isinstance(value, int | float) or value != value:
        raise ValueError(f"Input should be a valid number{what}")
    if value > 1:
        raise ValueError(f"Input should be less than or equal to 1{what}")
    if value < -1:
        raise ValueError(f"Input should be greater than or equal to -1{what}")
    return float(value)


def _command(value: Any) -> Any:
    """A command value: a number in [−1, 1], or a ramp [from, to] of two such numbers."""
    if isinstance(value, list | tuple):
        if len(value) != 2:
            raise ValueError(f"a ramp is [from, to]: 2 numbers, not {len(value)}")
        return (_unit(value[0], " (ramp start)"), _unit(value[1], " (ramp end)"))
    return _unit(value)


Value = Annotated[float | tuple[float, float], BeforeValidator(_command)]


class Demand(Frozen):
    """Normalised 6-DOF demand in the body frame (FLU): each in [−1, 1], or [from, to] ramps."""

    surge: Value = Field(0.0, description="forward (+x) [1]")
    sway: Value = Field(0.0, description="left (+y) [1]")
    heave: Value = Field(0.0, description="up (+z) [1]")
    roll: Value = Field(0.0, description="about +x [1]")
    pitch: Value = Field(0.0, description="about +y (nose down) [1]")
    yaw: Value = Field(0.0, description="about +z (to the left) [1]")


class Segment(Frozen):
    """A time slice with constant or linearly ramped commands."""

    duration: Duration = Field(description="length of the segment [s], at most 1e8")
    demand: Demand | None = Field(None, description="6-DOF demand, through the allocation")
    thrusters: dict[str, Value] | None = Field(
        None, description="per-thruster commands u ∈ [−1, 1] by thruster name (others 0)"
    )

    @model_validator(mode="after")
    def _one_kind(self) -> Segment:
        if (self.demand is None) == (self.thrusters is None):
            raise ValueError("give exactly one of 'demand' or 'thrusters'")
        return self


class ProfileSpec(Frozen):
    """A whole profile file."""

    description: str = Field("", description="free text")
    duration: Duration | None = Field(
        None, description="default run length [s], at most 1e8; default: the segments"
    )
    segments: list[Segment] = Field(min_length=1, description="segments in time order")


@dataclass(frozen=True)
class LoadedProfile(Segments):
    """A validated profile and where it came from."""

    spec: ProfileSpec
    path: Path
    lines: LineMap

    def check_thrusters(self, names: list[str]) -> None:
        """Every thruster named in the profile must exist on the vehicle."""
        for i, seg in enumerate(self.spec.segments):
            for name in seg.thrusters or {}:
                if name not in names:
                    raise self.lines.error(
                        ("segments", i, "thrusters", name),
                        f"no thruster {name!r} on this vehicle; thrusters are: {', '.join(names)}",
                    )


def load_profile(path: Path | str) -> LoadedProfile:
    """Read and validate a profile file."""
    path = Path(path)
    data, lines = load_yaml(path)
    if not isinstance(data, dict):
        raise SpecError(path, None, "expected a mapping with 'segments' at the top level", 1)
    return LoadedProfile(validate(ProfileSpec, data, lines), path, lines)
