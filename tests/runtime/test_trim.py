"""The bundled BlueROV2 flies like a BlueROV2 (issue #10's must-show, deep water, no current).

Bounds, not the code's own figures: Blue Robotics' published top speed (1.5 m/s, 3 knots,
accepted 1.3-1.7 m/s), level flight at full demand (|pitch|, |roll| <= 5°, climb within
0.1 m/s of the buoyant drift at zero demand), and roll and pitch that oscillate and decay
when released at 10°, as a vehicle with its centre of buoyancy above its centre of gravity
and light damping does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builders import with_water

from urblc.rotations import quat_to_rpy
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import simulate

DEMANDS = {
    "forward": [1.0, 0, 0, 0, 0, 0],
    "reverse": [-1.0, 0, 0, 0, 0, 0],
    "sway left": [0, 1.0, 0, 0, 0, 0],
    "sway right": [0, -1.0, 0, 0, 0, 0],
}


@pytest.fixture(scope="module")
def deep(bluerov2):
    return with_water(bluerov2, surface=None, floor=None)


def _fly(vehicle, demand, duration, rpy=None):
    u = vehicle.allocation.demand_to_command(np.array(demand, dtype=float))
    traj = simulate(
        vehicle, ConstantSource(u), duration, rpy=None if rpy is None else np.array(rpy)
    )
    roll, pitch, _ = quat_to_rpy(traj.q[:, 3:7]).T
    return traj, np.degrees(roll), np.degrees(pitch)


def _steady(traj, roll, pitch):
    """Means over the last 5 s: body velocity, roll, pitch [°], climb rate [m/s]."""
    last = traj.time >= traj.time[-1] - 5.0
    climb = np.gradient(traj.q[:, 2], traj.time)
    return traj.y[last, :6].mean(axis=0), roll[last].mean(), pitch[last].mean(), climb[last].mean()


@pytest.fixture(scope="module")
def drift(deep):
    return _steady(*_fly(deep, [0.0] * 6, 40.0))[3]


def test_the_buoyant_drift_is_net_buoyancy_over_the_heave_drag(deep, drift):
    """At zero demand it rises at w with B − W = Z_w w + Z_w|w| w² (field ν ΣA and Fossen's
    d_w), within 5 % (the idle vertical thrusters' windmilling takes a little)."""
    linear = deep.params("field").damping[2, 2]
    quadratic = deep.params("fossen").quadratic_damping[2]
    net = deep.net_buoyancy
    w = (-linear + math.sqrt(linear**2 + 4 * quadratic * net)) / (2 * quadratic)
    assert drift == pytest.approx(w, rel=0.05)


@pytest.mark.parametrize("name", list(DEMANDS))
def test_full_demand_is_level_flight_at_the_published_speed(deep, drift, name):
    demand = DEMANDS[name]
    nu, roll, pitch, climb = _steady(*_fly(deep, demand, 40.0))
    axis = 0 if demand[0] else 1
    speed = nu[axis] * np.sign(sum(demand))
    if name == "forward":
        assert 1.3 <= speed <= 1.7  # Blue Robotics: 1.5 m/s flat out
    else:
        assert speed > 1.0
    assert abs(pitch) <= 5.0 and abs(roll) <= 5.0
    assert abs(climb - drift) <= 0.1


@pytest.mark.parametrize("axis", [0, 1], ids=["roll", "pitch"])
def test_released_at_ten_degrees_it_oscillates_and_decays(deep, axis):
    rpy = [0.0, 0.0, 0.0]
    rpy[axis] = math.radians(10.0)
    traj, roll, pitch = _fly(deep, [0.0] * 6, 30.0, rpy=rpy)
    trim = _steady(traj, roll, pitch)[1 + axis]  # where it settles (CB and CG not quite aligned)
    assert abs(trim) < 1.0
    angle = (roll, pitch)[axis] - trim
    crossings = np.flatnonzero(np.diff(np.sign(angle)) != 0)
    assert len(crossings) >= 2  # through zero and back: an oscillation, not a creep
    first = angle[crossings[0] : crossings[1] + 1]
    overshoot = -first.min() if angle[0] > 0 else first.max()
    assert 0.5 < overshoot < 10.0  # it overshoots, by less than it started from
    assert abs(angle[-20:]).max() < 0.1 * overshoot  # and decays
