"""Every run of a sweep, decided up front from the sweep file and its seed.

Runs are numbered source by source (profiles, then bags, in the file's order); for each
source, the grid's product (the first parameter varies slowest) and, for each grid
point, the same ``sampling.samples`` draws of the distributions (common random numbers:
the grid's effect is not mixed with sampling noise). The draws are uniform numbers in
(0, 1) — ``numpy.random.default_rng(seed).random`` for Monte Carlo, ``scipy.stats.qmc.
LatinHypercube`` for a Latin hypercube — mapped through each distribution's inverse CDF.
Nothing here depends on how the runs are later cut into chunks or spread over workers.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from urblc.sweep.spec import Parameter, SweepSpec

_EPS = 1e-16  # uniform numbers are kept inside (0, 1): the inverse CDFs stay finite


@dataclass(frozen=True)
class Run:
    """One run: its number, its source (index into the sweep's sources), its values."""

    index: int
    source: int
    values: tuple[Any, ...]  # one per parameter: a float, a tuple of floats, a str, ...

    def overrides(self, params: tuple[Parameter, ...]) -> dict[str, Any]:
        """The overlay overrides of this run (``Variants.vary``'s argument)."""
        return {p.path: (list(v) if isinstance(v, tuple) else v)
                for p, v in zip(params, self.values, strict=True)}  # fmt: skip


def uniforms(spec: SweepSpec, dimensions: int) -> np.ndarray:
    """(samples × dimensions) numbers in (0, 1) from the sweep's seed."""
    sampling = spec.file.sampling
    assert sampling is not None
    rng = np.random.default_rng(sampling.seed)
    if sampling.method == "latin-hypercube":
        from scipy.stats import qmc

        draws = qmc.LatinHypercube(d=dimensions, rng=rng).random(sampling.samples)
    else:
        draws = rng.random((sampling.samples, dimensions))
    return np.clip(draws, _EPS, 1.0 - _EPS)


def draw(param: Parameter, u: np.ndarray) -> list[Any]:
    """The values of a distribution for uniform numbers u (samples × its dimensions)."""
    name, args = param.distribution, param.args
    if name == "choice":
        values = args["values"]
        weights = np.asarray(args["weights"] or [1.0] * len(values), dtype=float)
        edges = np.cumsum(weights) / np.sum(weights)
        picks = np.minimum(np.searchsorted(edges, u[:, 0], side="right"), len(values) - 1)
        return [values[k] for k in picks]
    from scipy.stats import norm

    if name == "uniform":
        low, high = np.array(args["low"]), np.array(args["high"])
        x = low + u * (high - low)
    elif name == "normal":
        x = np.array(args["mean"]) + np.array(args["std"]) * norm.ppf(u)
    else:  # lognormal
        x = np.array(args["median"]) * np.exp(np.array(args["sigma"]) * norm.ppf(u))
    if param.kind == "vector":
        return [tuple(float(c) for c in row) for row in x]
    return [float(row[0]) for row in x]


def expand(spec: SweepSpec, sources: int) -> list[Run]:
    """Every run, in order (see the module's docstring)."""
    params = spec.parameters
    grid = [p for p in params if p.grid is not None]
    random = [p for p in params if p.distribution is not None]
    samples: list[dict[str, Any]] = [{}]
    if random:
        u = uniforms(spec, sum(p.dimensions for p in random))
        columns, at = {}, 0
        for p in random:
            columns[p.path] = draw(p, u[:, at : at + p.dimensions])
            at += p.dimensions
        samples = [{path: vals[s] for path, vals in columns.items()} for s in range(len(u))]
    runs: list[Run] = []
    for source in range(sources):
        for point in itertools.product(*(p.grid or () for p in grid)):
            fixed = dict(zip((p.path for p in grid), point, strict=True))
            for sample in samples:
                chosen = {**fixed, **sample}
                values = tuple(chosen[p.path] for p in params)
                runs.append(Run(len(runs), source, values))
    return runs
