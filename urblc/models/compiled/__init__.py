"""The force models' runtime kernels compiled with numba, one module per model.

Each module (named by its model's ``ForceModel.compiled``) holds ``@numba.njit`` versions of
the model's ``wrench`` and ``jacobian`` with the numpy kernels' meaning and arguments, for
the compiled stepper. Importing this package imports no numba; its modules do.

The kernels take the model's ``Params`` as :func:`prepare` makes it: numba types a
NamedTuple by its fields, so 0-d arrays become floats and every array one C-contiguous,
writeable float64 (int64) array, so that every vehicle of a model shares one compiled
signature.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _prepared(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return 1.0 if value else 0.0
    if isinstance(value, int | float | np.number):
        return float(value)
    if not isinstance(value, np.ndarray):
        return value
    if value.ndim == 0:
        return float(value)
    if value.dtype.kind in "iu":
        return np.require(value, dtype=np.int64, requirements=["C", "A", "W"])
    return np.require(value, dtype=np.float64, requirements=["C", "A", "W"])


def prepare(params: Any) -> Any:
    """``params`` (a model's ``Params``) with numba-ready fields, as the same NamedTuple class.

    0-d arrays (and numbers) become Python floats, bool arrays float64 arrays of 1.0/0.0,
    integer arrays C-contiguous int64 and every other array C-contiguous float64; each
    array is writeable (a read-only one is copied), since numba types read-only arrays apart.
    """
    return type(params)(*(_prepared(value) for value in params))
