"""Why the bundled Fossen variant keeps ``coriolis: false``: the Munk moment of Wu's added masses.

With C_A(ν_r) ν_r on, a body moving at u with a heave velocity w feels the pitch moment
(Z_ẇ − X_u̇) u w (Fossen 2011, §6.3: it turns a body broadside to the flow). A pitch angle θ
at speed u gives w ≈ u θ, so the Munk moment is a negative pitch stiffness (Z_ẇ − X_u̇) u²
against the hydrostatic righting stiffness m g BG: level flight is statically unstable above

    u_c = √(m g BG / (Z_ẇ − X_u̇))

which for the ballasted kit (BG = 25 mm, 11.04 kg) and Wu's added masses (14.6 and 5.5 kg)
is 0.55 m/s, far below the vehicle's 1.5 m/s. The tests show both sides of that speed.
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
    added = np.diag(vehicle.params("fossen").added_mass)
    bg = vehicle.cb[2] - vehicle.cg[2]
    return math.sqrt(vehicle.mass * vehicle.gravity * bg / (added[2] - added[0]))


def _surge(vehicle, demand: float, duration: float):
    u = vehicle.allocation.demand_to_command(np.array([demand, 0, 0, 0, 0, 0]))
    traj = simulate(vehicle, ConstantSource(u), duration)
    pitch = np.degrees(quat_to_rpy(traj.q[:, 3:7])[:, 1])
    return traj, pitch


def test_the_critical_speed_of_the_kit_with_wus_added_masses(munk):
    assert critical_speed(munk) == pytest.approx(0.55, abs=0.02)


def test_below_the_critical_speed_flight_settles(munk):
    traj, pitch = _surge(munk, 0.05, 40.0)
    speed = traj.y[-1, 0]
    assert speed < 0.75 * critical_speed(munk)
    assert abs(pitch).max() < 15.0  # pitched by the Munk moment of its buoyant rise, but held
    assert abs(pitch[-1] - pitch[-11]) < 0.05  # and steady


def test_above_the_critical_speed_pitch_runs_away(munk):
    traj, pitch = _surge(munk, 0.3, 20.0)
    assert traj.y[50:, 0].max() > 1.3 * critical_speed(munk)
    assert abs(pitch).max() > 60.0


def test_the_bundled_variant_without_coriolis_flies_level_at_full_demand(bluerov2_fossen):
    deep = with_water(bluerov2_fossen, surface=None, floor=None)
    traj, pitch = _surge(deep, 1.0, 40.0)
    assert traj.y[-1, 0] > 1.5
    assert abs(pitch[-50:]).max() < 5.0
