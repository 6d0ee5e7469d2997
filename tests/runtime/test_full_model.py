"""The paper's full-model test (section 4.2) and the integrator's convergence order."""

from __future__ import annotations

import numpy as np
import pytest
import steady

from urblc.resolve import find_profile
from urblc.runtime.commands import ConstantSource, ProfileSource
from urblc.runtime.dynamics import System
from urblc.runtime.integrator import Stepper
from urblc.runtime.reference import reference_run
from urblc.runtime.simulate import Timing, simulate


@pytest.fixture(scope="module")
def forward(bluerov2):
    profile = find_profile(bluerov2, "forward")
    timing = Timing(0.02, 0.02, 0.1)  # fixed steps: the balances below are checked to 1e-5
    source = ProfileSource(profile, bluerov2, timing.control_period, profile.duration)
    return simulate(bluerov2, source, profile.duration, timing)


def test_forward_profile_is_steady_straight_and_rises_with_net_buoyancy(bluerov2, forward):
    traj = forward
    i30 = np.searchsorted(traj.time, 30.0)
    u30, u60 = traj.y[i30, 0], traj.y[-1, 0]
    assert u60 > 0.5  # m/s forward
    assert u60 == pytest.approx(u30, abs=1e-6)  # steady
    # straight: no lateral drift, no yaw, tiny roll (the vehicle is symmetric left/right)
    assert abs(traj.q[-1, 1]) < 1e-6
    system = System(bluerov2)
    q, y = traj.q[-1], traj.y[-1]
    e = system.up_in_body(q)  # world up in the body frame
    assert abs(e[1]) < 1e-9
    # force balance along body x and z at steady state, with thrusts solved by hand
    params = steady.bluerov2_thruster()
    damping = bluerov2.damping[0, 0]  # isotropic translational drag, Σ ν A [N·s/m]
    assert damping == pytest.approx(115.0 * 0.2723, rel=1e-3)
    net = bluerov2.net_buoyancy
    va = system.prop.G @ y[:6]
    force = np.zeros(3)
    for j, u in enumerate(traj.command[-1]):
        s = steady.rotor_speed(params, u, va[j])
        assert y[6 + j] * bluerov2.thrusters.direction[j] == pytest.approx(s, rel=1e-6, abs=1e-9)
        force += steady.thrust(params, s, va[j]) * bluerov2.thruster_axes[j]
    # the vertical rise is the net buoyancy against the drag (w = B e_z / ΣνA), plus what
    # the idle vertical thrusters windmill
    assert abs(force[2]) < 1e-3 * abs(net)
    assert y[2] == pytest.approx((force[2] + net * e[2]) / damping, rel=1e-5)
    assert y[0] == pytest.approx((force[0] + net * e[0]) / damping, rel=1e-5)
    # in the world, the rise is that heave plus the surge tilted by the small steady pitch
    pitch = -np.arcsin(e[0])
    assert 0 < pitch < np.radians(1.0)
    rise_rate = (traj.q[-1, 2] - traj.q[i30, 2]) / (traj.time[-1] - traj.time[i30])
    assert rise_rate == pytest.approx(np.cos(pitch) * y[2] - np.sin(pitch) * y[0], rel=1e-4)


def test_drifting_vehicle_rises_at_net_buoyancy_over_drag(bluerov2):
    traj = simulate(bluerov2, ConstantSource(np.zeros(6)), 10.0)  # default, adaptive steps
    w = (traj.q[-1, 2] - traj.q[-21, 2]) / (traj.time[-1] - traj.time[-21])
    assert w == pytest.approx(bluerov2.net_buoyancy / bluerov2.damping[2, 2], rel=1e-4)


def _errors(vehicle, demand, duration, steps):
    system = System(vehicle)
    q0, y0 = system.initial_state(np.zeros(3), np.zeros(3))
    u = vehicle.allocation.demand_to_command(np.asarray(demand))
    qr, yr = reference_run(system, q0, y0, lambda t: u, duration, duration)
    out = []
    for h in steps:
        q, y = q0.copy(), y0.copy()
        stepper = Stepper(system, h)
        for _ in range(round(duration / h)):
            q, y = stepper.step(q, y, u)
        out.append(np.linalg.norm(q[:3] - qr[-1, :3]) + np.linalg.norm(y[:6] - yr[-1, :6]))
    return np.array(out)


@pytest.mark.parametrize("name", ["bluerov2", "bluerov2_fossen"])
def test_integrator_converges_at_second_order(request, name):
    """Against Radau (rtol 1e-10) on a 3-D manoeuvre with the stiff rotors included (and
    with Fossen's added mass, Coriolis and quadratic damping: W's body block per step)."""
    vehicle = request.getfixturevalue(name)
    err = _errors(vehicle, [0.6, -0.3, 0.4, 0.0, 0.0, 0.3], 2.0, [0.04, 0.02, 0.01])
    ratios = err[:-1] / err[1:]
    assert np.all((ratios > 3.5) & (ratios < 4.6)), (err, ratios)
    assert err[1] < 1e-3  # the default-sized step is sub-millimetre here


def test_default_adaptive_timing_is_within_a_millimetre_of_the_reference(bluerov2):
    """The bundled defaults (adaptive steps, interpolated rows) against Radau."""
    u = bluerov2.allocation.demand_to_command(np.array([0.5, 0.2, -0.3, 0.0, 0.0, 0.3]))
    system = System(bluerov2)
    q0, y0 = system.initial_state(np.zeros(3), np.zeros(3))
    timing = Timing.for_vehicle(bluerov2)
    traj = simulate(bluerov2, ConstantSource(u), 8.0, timing, system)
    qr, _ = reference_run(system, q0, y0, lambda t: u, timing.output_period, 8.0)
    error = np.linalg.norm(traj.q[:, :3] - qr[:, :3], axis=1).max()
    assert error < 1e-3
