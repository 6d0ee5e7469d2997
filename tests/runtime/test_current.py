"""A uniform water current: drag and propellers see the velocity relative to the water."""

from __future__ import annotations

import numpy as np
import pytest
from builders import box_inertia, single_body, with_water

from urblc.models import water_velocity
from urblc.runtime.commands import ConstantSource
from urblc.runtime.dynamics import System
from urblc.runtime.simulate import Timing, simulate

CURRENT = [0.3, -0.2, 0.1]  # [m/s], world ENU


def test_a_neutral_body_is_carried_by_the_current(tmp_path):
    """m v̇ = −νA (v − v_c): v(t) = v_c (1 − e^{−t/τ}), τ = m/(νA), exactly as for drag."""
    m, side, nu, area = 1.0, 0.1, 100.0, 0.01
    body = single_body(
        tmp_path,
        m,
        box_inertia(m, side, side, side),
        {"density": 1000.0, "drag_area": area, "drag_coefficient": nu},
        water={"density": 1000.0, "gravity": 9.81, "current": CURRENT},
    )
    tau = m / (nu * area)  # 1 s
    traj = simulate(body, ConstantSource(np.zeros(0)), 4.0, Timing(0.001, 0.01, 0.1))
    t = traj.time[:, None]
    expected = np.array(CURRENT) * (t - tau * (1 - np.exp(-t / tau)))
    np.testing.assert_allclose(traj.q[:, :3], expected, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(traj.y[-1, :3], np.array(CURRENT) * (1 - np.exp(-4.0)), rtol=1e-5)


def test_unpowered_bluerov2_drifts_with_the_current_and_rises(bluerov2_urbl):
    drifting = with_water(bluerov2_urbl, current=np.array([*CURRENT[:2], 0.0]))
    traj = simulate(drifting, ConstantSource(np.zeros(6)), 20.0)
    last = (traj.q[-1, :3] - traj.q[-11, :3]) / (traj.time[-1] - traj.time[-11])
    rise = bluerov2_urbl.net_buoyancy / bluerov2_urbl.params("field").damping[2, 2]
    np.testing.assert_allclose(last, [CURRENT[0], CURRENT[1], rise], rtol=1e-3, atol=1e-4)


def test_current_changes_thrust_as_the_water_speed_past_the_propeller(bluerov2):
    """Against the current the propellers see more axial inflow: less thrust at the same ω."""
    still = System(bluerov2)
    against = System(with_water(bluerov2, current=np.array([-0.5, 0.0, 0.0])))
    q, y = still.initial_state(bluerov2.run.initial_position, np.zeros(3))
    y[6:12] = 200.0 * bluerov2.thrusters.direction  # all spinning forward
    f_still = still.thruster_outputs(q, y)["thrust"]
    f_against = against.thruster_outputs(q, y)["thrust"]
    assert np.all(f_against[:4] < f_still[:4])  # horizontal ones
    np.testing.assert_allclose(f_against[4:], f_still[4:])  # vertical ones: no axial flow
    va = 0.5 * bluerov2.thruster_axes[:4, 0]  # axial speed through the water [m/s]
    # F = k_m |s| (k_r s − v_a): the loss is k_m |s| v_a
    km = bluerov2.thrusters.k_m[0]
    np.testing.assert_allclose(f_still[:4] - f_against[:4], km * 200.0 * va, rtol=1e-12)


def test_a_current_time_series_is_sampled_per_control_period(tmp_path):
    """Still water for 1 s, then a current: the drift starts at t = 1 s (exact, ZOH)."""
    m, side, nu, area = 1.0, 0.1, 100.0, 0.01
    series = [[0.0, 0.0, 0.0, 0.0], [0.999, 0.0, 0.0, 0.0], [1.0, *CURRENT]]
    body = single_body(
        tmp_path,
        m,
        box_inertia(m, side, side, side),
        {"density": 1000.0, "drag_area": area, "drag_coefficient": nu},
        water={"density": 1000.0, "gravity": 9.81, "current": series},
    )
    np.testing.assert_allclose(water_velocity(body.models, 0.5), 0.0)
    np.testing.assert_allclose(water_velocity(body.models, 7.0), CURRENT)
    tau = m / (nu * area)
    traj = simulate(body, ConstantSource(np.zeros(0)), 4.0, Timing(0.001, 0.01, 0.1))
    t = np.clip(traj.time - 1.0, 0.0, None)[:, None]
    expected = np.array(CURRENT) * (t - tau * (1 - np.exp(-t / tau)))
    np.testing.assert_allclose(traj.q[:, :3], expected, rtol=1e-5, atol=1e-8)


def test_a_current_series_must_run_forward_in_time(tmp_path):
    from urblc.errors import SpecError

    with pytest.raises(SpecError, match="the times of a current time series must increase"):
        single_body(
            tmp_path,
            1.0,
            (1e-3, 1e-3, 1e-3),
            {"density": 1000.0},
            water={"current": [[1.0, 0, 0, 0], [0.5, 1, 0, 0]]},
        )


def test_the_build_summary_names_the_water(bluerov2):
    from urblc.compile.summary import water

    deep = with_water(bluerov2, surface=None, floor=None)
    assert water(deep) == "no surface (deep water), no current"
    steady = with_water(deep, current=np.array([0.3, 0.0, -0.05]))
    assert water(steady) == "no surface (deep water), current (0.3, 0, -0.05) m/s"
    series = with_water(bluerov2, current=np.array([[0, 0, 0, 0], [10, 0.5, 0, 0.0]]))
    assert water(series) == (
        "surface at z = 0 m, floor 30 m below it (336 contact points), "
        "current: a time series of 2 rows"
    )
