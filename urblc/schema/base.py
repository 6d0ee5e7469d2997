"""The base of every schema object."""

from pydantic import BaseModel, ConfigDict


class Frozen(BaseModel):
    """Base for every schema object: immutable, no unknown keys, no NaN."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
