"""The base of every schema object, and the number types the schemas share.

Below both ``urblc.schema`` (the overlay and profile formats) and ``urblc.models`` (whose
modules declare their own keys with these), so neither imports the other back.

Numbers are strict: a boolean (YAML's yes/no/on/off) or a string (``"0.5"``) is refused,
not converted. Every number is finite and at most ``LIMIT`` in magnitude; fields whose
physics allows less say their own, tighter bound in their description.
"""

import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

LIMIT = 1e9
"""The largest magnitude of any number of an overlay or profile (a sanity bound: no
physical quantity of an underwater vehicle, in SI units, comes near it)."""


class Frozen(BaseModel):
    """Base for every schema object: immutable, no unknown keys, no NaN."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def not_a_number(value: str | bytes, what: str = "") -> str:
    """Why a string is not a number: quoted (``"0.5"``), or no number at all (``fast``)."""
    try:
        float(value)
    except ValueError:
        return f"Input should be a valid number, unable to parse string as a number{what}"
    return f"expected a number{what}, not a string (write it without quotes)"


def _strict_number(value: Any) -> Any:
    """A number field takes numbers only: YAML's yes/no/on/off and quoted text are refused."""
    if isinstance(value, bool):
        raise ValueError("expected a number, not a boolean")
    if isinstance(value, str | bytes):
        raise ValueError(not_a_number(value))
    return value


Finite = Annotated[float, BeforeValidator(_strict_number), Field(allow_inf_nan=False)]
"""A finite number with no bound: the base of a field that states its own (``Annotated[
Finite, Field(gt=0, le=...)]``; bounds stacked on ``Number`` would report its 1e9 first)."""
Number = Annotated[Finite, Field(ge=-LIMIT, le=LIMIT)]
Positive = Annotated[Number, Field(gt=0)]
NonNegative = Annotated[Number, Field(ge=0)]


def _numbers3(value: Any, what: str, limit: float, bound: str) -> Any:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError(f"expected 3 numbers {what}")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ValueError(f"expected 3 numbers {what}")
        # NaN and infinity are left to pydantic ("Input should be a finite number", by item)
        if (isinstance(item, int) or math.isfinite(item)) and abs(item) > limit:
            raise ValueError(f"expected 3 numbers {what}, each at most {bound}")
    return value


def _three_numbers(value: Any) -> Any:
    return _numbers3(value, "[x, y, z]", LIMIT, "1e9 in magnitude")


ANGLE_LIMIT = 1e3  # [rad] the largest magnitude of an angle (about 160 turns)


def _three_angles(value: Any) -> Any:
    return _numbers3(value, "[x, y, z]", ANGLE_LIMIT, "1000 rad in magnitude")


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_three_numbers)]
Angles3 = Annotated[tuple[float, float, float], BeforeValidator(_three_angles)]
