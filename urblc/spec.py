"""The base of every schema object, and the number types the schemas share.

Below both ``urblc.schema`` (the overlay and profile formats) and ``urblc.models`` (whose
modules declare their own keys with these), so neither imports the other back.
"""

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field


class Frozen(BaseModel):
    """Base for every schema object: immutable, no unknown keys, no NaN."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _not_bool(value: Any) -> Any:
    """YAML reads yes/no/on/off/true as booleans; a number field must not take them as 1/0."""
    if isinstance(value, bool):
        raise ValueError("expected a number, not a boolean")
    return value


Number = Annotated[float, BeforeValidator(_not_bool), Field(allow_inf_nan=False)]
Positive = Annotated[Number, Field(gt=0)]
NonNegative = Annotated[Number, Field(ge=0)]


def _three_numbers(value: Any) -> Any:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError("expected 3 numbers [x, y, z]")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ValueError("expected 3 numbers [x, y, z]")
    return value


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_three_numbers)]
