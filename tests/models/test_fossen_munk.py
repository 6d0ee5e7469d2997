"""Why the bundled Fossen variant keeps ``coriolis: false``: the Munk moment of Wu's added masses.

With C_A(ν_r) ν_r on, a body moving at U with a heave velocity w feels the pitch moment
(m33 − m11) U w (Fossen 2011, §6.3: it turns a body broadside to the flow). Linearised
(docs/physics.md, "Fossen hydrodynamics"; the general threshold is tested in
tests/runtime/test_fossen.py), level flight is unstable above

    U* = √(m g BG (m + m33) / ((m33 − m11)(m + m11)))

which for the ballasted kit (BG = 25.3 mm, 11.04 kg) and Wu's added masses (m33 = 14.6,
m11 = 5.5 kg) is 0.69 m/s, below the 1.5 m/s of its full forward demand: the trim that
makes the vehicle realistic does not make Wu's potential-flow Munk moment harmless.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builders import with_water

from urblc.rotations import quat_to_rpy
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import simulate


@pytest.fixture(scope="module")
def munk(bluerov2_fossen):
    """The Fossen variant in deep water with Coriolis (and so the Munk moment) on."""
    p = bluerov2_fossen.params("fossen")
    switches = p.switches.copy()
    switches[0] = 1.0
    return with_water(
        bluerov2_fossen, surface=None, floor=None, fossen=p._replace(switches=switches)
    )


def critical_speed(vehicle) -> float:
    m11, _, m33 = np.diag(vehicle.params("fossen").added_mass)[:3]
    m, bg = vehicle.mass, vehicle.cb[2] - vehicle.cg[2]
    return math.sqrt(m * vehicle.gravity * bg * (m + m33) / ((m33 - m11) * (m + m11)))


def _surge(vehicle, demand: float, duration: float):
    u = vehicle.allocation.demand_to_command(np.array([demand, 0, 0, 0, 0, 0]))
    traj = simulate(vehicle, ConstantSource(u), duration)
    pitch = np.degrees(quat_to_rpy(traj.q[:, 3:7])[:, 1])
    return traj, pitch


def test_the_critical_speed_of_the_kit_with_wus_added_masses(munk):
    assert critical_speed(munk) == pytest.approx(0.69, abs=0.01)


def test_below_the_critical_speed_flight_settles(munk):
    traj, pitch = _surge(munk, 0.05, 40.0)
    speed = traj.y[-1, 0]
    assert speed < 0.75 * critical_speed(munk)
    assert abs(pitch).max() < 15.0  # pitched by the Munk moment of its buoyant rise, but held
    assert abs(pitch[-1] - pitch[-11]) < 0.05  # and steady


def test_at_full_demand_pitch_runs_away(munk):
    traj, pitch = _surge(munk, 1.0, 10.0)
    assert traj.y[5:, 0].max() > 1.5 * critical_speed(munk)
    assert abs(pitch).max() > 60.0


def test_the_bundled_variant_without_coriolis_flies_level_at_full_demand(bluerov2_fossen):
    deep = with_water(bluerov2_fossen, surface=None, floor=None)
    traj, pitch = _surge(deep, 1.0, 40.0)
    assert traj.y[-1, 0] > 1.5
    assert abs(pitch[-50:]).max() < 5.0
