"""The compiled stepper flies what the numpy reference path flies, to round-off.

The numpy path (``urblc.runtime.integrator``) is the readable reference; the compiled one
(``urblc.runtime.compiled``) is the same method written as loops, with the multibody's
accelerations in the lumped closed form. They take the same steps, so their rows agree to
round-off (1e-9 m is a thousand times below the integrator's own tolerance).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from builders import REPO, box_inertia, single_body, with_water

from urblc.compile.vehicle import compile_path
from urblc.errors import SimulationError
from urblc.resolve import find_profile
from urblc.runtime.commands import ConstantSource, ProfileSource
from urblc.runtime.compiled.integrator import CompiledIntegrator
from urblc.runtime.dynamics import System
from urblc.runtime.simulate import Timing, make_integrator, plan, simulate

ROUND_OFF = 1e-9  # [m], [m/s]: far below the step's error control (1e-6 per step)


def both(vehicle, source_factory, duration, timing=None, **kwargs):
    timing = timing or Timing.for_vehicle(vehicle)
    a = simulate(vehicle, source_factory(), duration, timing, engine="numpy", **kwargs)
    b = simulate(vehicle, source_factory(), duration, timing, engine="compiled", **kwargs)
    return a, b


def assert_same(a, b, atol=ROUND_OFF):
    assert a.steps == b.steps
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=atol)
    scale = np.maximum(1.0, np.abs(a.y).max(axis=0))  # rotor speeds ~300 rad/s, volts ~15 V
    np.testing.assert_allclose(b.y / scale, a.y / scale, rtol=0, atol=atol)
    np.testing.assert_array_equal(a.command, b.command)


@pytest.mark.parametrize("profile", ["forward", "yaw", "composite"])
@pytest.mark.parametrize("name", ["bluerov2", "bluerov2_fossen", "bluerov2_urbl"])
def test_bundled_vehicles_fly_the_same_on_both_engines(name, profile, request):
    vehicle = request.getfixturevalue(name)
    timing = Timing.for_vehicle(vehicle)
    loaded = find_profile(vehicle, profile)
    duration = 20.0
    a, b = both(vehicle, lambda: ProfileSource(loaded, vehicle, timing.control_period, 20.0), 20.0)
    assert_same(a, b)
    assert np.abs(a.q[-1, :3] - a.q[0, :3]).max() > 0.1  # it did fly somewhere
    assert duration == a.time[-1]


def test_fixed_steps_agree(bluerov2):
    timing = Timing(0.02, 0.1, 0.1, 0.0)
    a, b = both(bluerov2, lambda: ConstantSource(np.full(6, 0.4)), 5.0, timing)
    assert_same(a, b)


def test_table_thrusters_agree():
    """The benchmark's shared problem: linear table thrusters (the interpolated path)."""
    vehicle = compile_path(REPO / "benchmarks" / "peers" / "shared.yaml")
    u = np.array([0.8, -0.3, 0.5, -0.6, 0.2, -0.9])
    a, b = both(vehicle, lambda: ConstantSource(u), 10.0)
    assert_same(a, b)


def test_a_time_varying_current_agrees(tmp_path):
    series = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.3, -0.2, 0.1], [2.5, -0.1, 0.0, 0.0]]
    m, side = 1.0, 0.1
    body = single_body(
        tmp_path,
        m,
        box_inertia(m, side, side, side),
        {"density": 1000.0, "drag_area": 0.01, "drag_coefficient": 100.0},
        water={"density": 1000.0, "gravity": 9.81, "current": series},
    )
    a, b = both(body, lambda: ConstantSource(np.zeros(0)), 4.0, Timing(0.01, 0.01, 0.1, 1e-6))
    assert_same(a, b)
    assert np.abs(a.q[-1, 0]) > 0.01  # carried by the current


def test_the_current_past_the_propellers_agrees(bluerov2):
    drifting = with_water(bluerov2, current=np.array([0.4, -0.3, 0.0]))
    a, b = both(drifting, lambda: ConstantSource(np.array([0.6, 0.6, -0.6, -0.6, 0.3, 0.3])), 8.0)
    assert_same(a, b)


def test_floating_at_the_surface_agrees(bluerov2):
    """Released just below the surface it rises and floats: the surface's wrench acts."""
    shallow = with_water(bluerov2, surface=0.0, floor=-30.0)  # the bundled models, as flown
    position = np.array([0.0, 0.0, -0.3])
    a, b = both(shallow, lambda: ConstantSource(np.zeros(6)), 30.0, position=position)
    assert_same(a, b)
    assert a.q[-1, 2] > -0.3  # it rose to the surface


def test_resting_on_the_sea_floor_agrees(bluerov2):
    """Driven down onto a floor 2 m below: the floor's wrench and its Jacobian act."""
    from urblc.models.seabed import depths

    floored = with_water(bluerov2, surface=10.0, floor=-2.0)  # the surface far above
    down = np.array([0.0, 0.0, 0.0, 0.0, -1.0, -1.0])  # the vertical pair, full down
    a, b = both(floored, lambda: ConstantSource(down), 12.0, position=np.array([0.0, 0.0, -1.6]))
    assert_same(a, b)
    up = np.array([0.0, 0.0, 1.0])
    assert depths(floored.params("seabed"), a.q[-1, 2], up).max() > 0.0  # pressed into it


def test_the_engine_is_chosen_by_argument_and_environment(bluerov2, monkeypatch):
    monkeypatch.delenv("URBLC_ENGINE", raising=False)  # tests/conftest.py sets numpy
    system = System(bluerov2)
    timing = Timing.for_vehicle(bluerov2)
    cut = plan(1.0, timing)
    import urblc.runtime.simulate as simulate_module

    assert isinstance(make_integrator(system, timing, cut, "compiled"), CompiledIntegrator)
    assert not isinstance(make_integrator(system, timing, cut, "numpy"), CompiledIntegrator)
    # by default: compiled once numba is loaded (it is here), or for long runs
    assert isinstance(make_integrator(system, timing, cut), CompiledIntegrator)
    monkeypatch.delitem(sys.modules, "numba")
    assert not isinstance(make_integrator(system, timing, cut), CompiledIntegrator)
    steps = simulate_module.COMPILED_FROM_STEPS
    long_run = plan(steps * timing.step, timing)
    assert isinstance(make_integrator(system, timing, long_run), CompiledIntegrator)
    monkeypatch.setitem(sys.modules, "numba", __import__("numba"))
    monkeypatch.setenv("URBLC_ENGINE", "numpy")
    assert not isinstance(make_integrator(system, timing, cut), CompiledIntegrator)
    assert isinstance(make_integrator(system, timing, cut, "compiled"), CompiledIntegrator)


def test_an_unknown_engine_is_refused(bluerov2):
    with pytest.raises(SimulationError, match="engine must be one of compiled, numpy, got 'jax'"):
        simulate(bluerov2, ConstantSource(np.zeros(6)), 1.0, engine="jax")


def test_a_model_without_compiled_kernels_flies_numpy_or_is_refused(bluerov2, monkeypatch):
    monkeypatch.delenv("URBLC_ENGINE", raising=False)
    import dataclasses

    from urblc.models.base import CompiledModel, ForceModel

    def push(p, q, nu, rel, up, flow, out):
        out[:] = 0.0
        out[0] = 1.0
        return True

    toy = ForceModel(name="toy", params=tuple, compile=lambda ctx: None, wrench=push)
    vehicle = dataclasses.replace(bluerov2, models=(*bluerov2.models, CompiledModel(toy, ())))
    system = System(vehicle)
    timing = Timing.for_vehicle(vehicle)
    cut = plan(1.0, timing)
    assert not isinstance(make_integrator(system, timing, cut), CompiledIntegrator)
    with pytest.raises(SimulationError, match="one of its force models has no compiled kernels"):
        make_integrator(system, timing, cut, "compiled")


def test_a_stoppable_run_stops_between_strides(bluerov2):
    """``stop`` is asked every STRIDE steps: the run ends early with its rows so far."""
    from urblc.runtime.simulate import fly

    rows = []
    asked = [0]

    def stop() -> bool:
        asked[0] += 1
        return asked[0] > 3

    flight = fly(
        bluerov2,
        ConstantSource(np.full(6, 0.5)),
        60.0,
        sink=lambda t, q, y, u: rows.append(t),
        stop=stop,
        engine="compiled",
    )
    assert flight.stopped_at is not None and 0.0 < flight.stopped_at < 60.0
    assert rows == sorted(rows) and rows[-1] <= flight.stopped_at + 1e-9


def test_a_diverging_run_says_when(bluerov2):
    """A step far too long for fixed stepping blows up: the same message on both engines."""
    timing = Timing(2.0, 2.0, 2.0, 0.0)
    messages = []
    for engine in ("numpy", "compiled"):
        with pytest.raises(SimulationError, match="diverged") as err:
            simulate(bluerov2, ConstantSource(np.full(6, 1.0)), 200.0, timing, engine=engine)
        messages.append(str(err.value))
    assert messages[0] == messages[1]


@pytest.mark.parametrize("step", [0.05, 0.5])
def test_many_rows_per_step_and_per_stride_agree(bluerov2, step):
    """Rows every 10 ms under steps of up to 0.5 s, 4000 rows in one held interval: the
    compiled integrator hands them over a buffer at a time, none lost, none twice."""
    timing = Timing(step, 0.01, 0.01, 1e-6)
    a, b = both(bluerov2, lambda: ConstantSource(np.full(6, 0.3)), 40.0, timing)
    assert len(a.time) == 4001
    assert_same(a, b)


@pytest.mark.parametrize("stoppable", [False, True])
def test_streamed_rows_are_the_whole_runs(bluerov2, stoppable):
    """``fly`` (the rows streamed a buffer at a time, ``stop`` asked every STRIDE steps) and
    ``simulate`` (the run flown whole by ``fly_run``) give the same rows, bit for bit."""
    from urblc.runtime.simulate import fly

    timing = Timing(0.5, 0.01, 0.01, 1e-6)  # 3001 rows: the streaming buffer refills
    source = ConstantSource(np.full(6, 0.3))
    whole = simulate(bluerov2, source, 30.0, timing, engine="compiled")
    rows: list = []
    flight = fly(
        bluerov2,
        source,
        30.0,
        timing,
        sink=lambda t, q, y, u: rows.append((t, q, y, u)),
        stop=(lambda: False) if stoppable else None,
        engine="compiled",
    )
    assert flight.steps == whole.steps and len(rows) == len(whole.time)
    np.testing.assert_array_equal([r[0] for r in rows], whole.time)
    np.testing.assert_array_equal(np.array([r[1] for r in rows]), whole.q)
    np.testing.assert_array_equal(np.array([r[2] for r in rows]), whole.y)
    np.testing.assert_array_equal(np.array([r[3] for r in rows]), whole.command)
