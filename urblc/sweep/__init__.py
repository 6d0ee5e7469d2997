"""Sweeps and Monte Carlo: many runs of one vehicle with overlay parameters varied.

``run_sweep("sweep.yaml", "results.parquet")`` flies every run of a sweep file on a local
Dask cluster (or a running scheduler, or this process) and returns one row per run as a
``pyarrow.Table``; the module itself may be called the same way, ``urblc.sweep(...)``.
``read_results`` reads a table back. docs/sweep.md describes the file and the metrics.

``spec`` (the file) -> ``plan`` (the vehicle, sources, runs) -> ``run`` (chunks as Dask
tasks of ``worker.fly_chunk``) -> ``store`` (parts, the joined table); ``plot`` draws it.
Importing this package loads none of them.
"""

from __future__ import annotations

import sys
import types
from typing import Any

__all__ = ["read_results", "run_sweep"]


def run_sweep(*args: Any, **kwargs: Any) -> Any:
    """``urblc.sweep.run.run_sweep``: fly a sweep file, its results as a table."""
    from urblc.sweep.run import run_sweep as run

    return run(*args, **kwargs)


def read_results(path: Any) -> Any:
    """``urblc.sweep.store.read_results``: a results file as a ``pyarrow.Table``."""
    from urblc.sweep.store import read_results as read

    return read(path)


class _Callable(types.ModuleType):
    """``urblc.sweep(...)`` is ``urblc.sweep.run_sweep(...)``."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return run_sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _Callable
