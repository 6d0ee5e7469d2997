"""Every run decided up front from the file and its seed: grids, Monte Carlo, Latin hypercube."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from urblc.sweep.sample import expand
from urblc.sweep.spec import load_sweep

HEAD = "profile: forward\nduration: 2\nmetrics: [final_x]\n"


def spec_of(tmp_path: Path, body: str):
    path = tmp_path / "sweep.yaml"
    path.write_text(HEAD + body)
    return load_sweep(path)


def test_grid_product_first_parameter_slowest(tmp_path):
    spec = spec_of(tmp_path, "parameters:\n  a.x: [1, 2]\n  b.y: [ten, twenty, thirty]\n")
    runs = expand(spec, sources=2)
    assert [r.index for r in runs] == list(range(12))
    assert [r.source for r in runs] == [0] * 6 + [1] * 6
    assert [r.values for r in runs[:6]] == [
        (1.0, "ten"), (1.0, "twenty"), (1.0, "thirty"),
        (2.0, "ten"), (2.0, "twenty"), (2.0, "thirty"),
    ]  # fmt: skip
    assert runs[0].overrides(spec.parameters) == {"a.x": 1.0, "b.y": "ten"}


def test_linspace_ends_exactly(tmp_path):
    spec = spec_of(tmp_path, "parameters:\n  a.x: {linspace: [0.02, 0.04, 3]}\n")
    assert spec.parameters[0].grid == (0.02, 0.03, 0.04)


def test_vector_values_become_lists_for_the_overlay(tmp_path):
    spec = spec_of(tmp_path, "parameters:\n  water.current: [[0.1, 0, 0]]\n")
    (run,) = expand(spec, 1)
    assert run.overrides(spec.parameters) == {"water.current": [0.1, 0.0, 0.0]}


def draws(tmp_path, dist: str, method: str = "monte-carlo", samples: int = 4000, seed: int = 7):
    sampling = f"{{samples: {samples}, seed: {seed}, method: {method}}}"
    text = f"parameters:\n  a.x: {dist}\nsampling: {sampling}\n"
    return [r.values[0] for r in expand(spec_of(tmp_path, text), 1)]


def test_same_seed_same_draws_other_seed_other_draws(tmp_path):
    uniform = "{distribution: uniform, low: 0, high: 1}"
    first = draws(tmp_path, uniform, samples=50)
    assert first == draws(tmp_path, uniform, samples=50)
    assert first != draws(tmp_path, uniform, samples=50, seed=8)


def test_distributions_have_their_moments(tmp_path):
    # n = 4000 draws: the standard error of a mean is sigma / 63; bounds at about 4 of them
    x = np.array(draws(tmp_path, "{distribution: uniform, low: 2, high: 6}"))
    assert x.min() >= 2 and x.max() <= 6
    assert abs(x.mean() - 4) < 4 * (4 / math.sqrt(12)) / 63
    x = np.array(draws(tmp_path, "{distribution: normal, mean: 10, std: 0.5}"))
    assert abs(x.mean() - 10) < 4 * 0.5 / 63
    assert abs(x.std() / 0.5 - 1) < 0.05
    x = np.array(draws(tmp_path, "{distribution: lognormal, median: 2, sigma: 0.3}"))
    assert x.min() > 0
    assert abs(np.median(x) / 2 - 1) < 0.03
    assert abs(np.log(x).std() / 0.3 - 1) < 0.05
    x = draws(tmp_path, "{distribution: choice, values: [a, b], weights: [3, 1]}")
    assert abs(x.count("a") / len(x) - 0.75) < 4 * math.sqrt(0.75 * 0.25 / len(x))


def test_a_latin_hypercube_hits_every_stratum_once(tmp_path):
    # two components of one vector: each has one draw in each of the n strata of [0, 1)
    n = 50
    text = "{distribution: uniform, low: [0, 0], high: [1, 1]}"
    values = np.array(draws(tmp_path, text, method="latin-hypercube", samples=n))
    assert values.shape == (n, 2)
    for j in range(2):
        assert sorted(np.floor(values[:, j] * n).astype(int)) == list(range(n))
    # plain Monte Carlo, as a contrast, leaves strata empty (for this seed and almost surely)
    mc = np.array(draws(tmp_path, text, samples=n))
    assert len(set(np.floor(mc[:, 0] * n).astype(int))) < n


def test_grid_points_share_the_draws(tmp_path):
    text = (
        "parameters:\n  a.x: [1, 2]\n  b.y: {distribution: normal, mean: 0, std: 1}\n"
        "sampling: {samples: 3, seed: 1, method: latin-hypercube}\n"
    )
    runs = expand(spec_of(tmp_path, text), 1)
    assert [r.values[0] for r in runs] == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    assert [r.values[1] for r in runs[:3]] == [r.values[1] for r in runs[3:]]


@pytest.mark.parametrize("method", ["monte-carlo", "latin-hypercube"])
def test_draws_do_not_depend_on_other_grids(tmp_path, method):
    """Adding a grid parameter does not change the random draws (common random numbers)."""
    dist = "{distribution: uniform, low: 0, high: 1}"
    alone = draws(tmp_path, dist, method=method, samples=5)
    sampling = f"{{samples: 5, seed: 7, method: {method}}}"
    text = f"parameters:\n  g.z: [1, 2]\n  a.x: {dist}\nsampling: {sampling}\n"
    runs = expand(spec_of(tmp_path, text), 1)
    assert [r.values[1] for r in runs[:5]] == alone
