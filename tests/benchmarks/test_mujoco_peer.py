"""The MuJoCo peer of the speed benchmark flies the same problem as urblc (issue 12).

Both are compared against SciPy's Radau (rtol 1e-10) on urblc's own equations. MuJoCo's
RK4 at 1 ms has a global error of order h⁴: the benchmark measures 0.2 mm over 60 s at
80 ms, so at 1 ms it is (1/80)⁴ of that, ~1e-11 m, and Radau's rtol 1e-10 on metres-sized
positions gives ~1e-10 m. A bound of 10 nm is then loose for the same problem yet tight
enough to see a wrong model: locking the rotors to the body (their 1e-6 kg·m² axial
inertia on a 0.12 kg·m² body) already moves the mixed flight by ~1 µm in 2 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from peers import mujoco_peer as mp

SAME = 1e-8  # [m]
MIXED = np.array([0.3, -0.2, 0.5, 0.1, 0.4, -0.3])  # every thruster: turns about every axis


@pytest.fixture(scope="module")
def shared():
    return mp.shared_vehicle()


def test_forward_flight_is_the_same_problem(shared):
    commands, duration = mp.profile_commands(shared, "forward")
    assert duration == 60.0
    # surge at half demand: the four horizontal thrusters at half command (linear tables)
    np.testing.assert_allclose(commands, [0.5, 0.5, 0.5, 0.5, 0.0, 0.0], atol=1e-12)
    ref = mp.reference_trajectory(shared, 2.0, commands)
    assert ref.positions[-1, 0] - ref.positions[0, 0] > 2.0  # it flew forward, metres
    assert mp.mujoco_error(ref, 0.001) < SAME


def test_turning_flight_is_the_same_problem_and_sees_the_rotors(shared):
    ref = mp.reference_trajectory(shared, 2.0, MIXED)
    assert np.linalg.norm(ref.positions[-1] - ref.positions[0]) > 0.3
    assert mp.mujoco_error(ref, 0.001) < SAME
    assert mp.mujoco_error(ref, 0.001, None, "floats") < SAME
    locked = mp.mujoco_error(ref, 0.001, mp.build_mujoco(shared, free_rotors=False))
    assert locked > 10 * SAME


def test_free_joint_convention(shared):
    model, data = mp.build_mujoco(shared)
    assert mp.check_free_joint_convention(model, data) < 1e-12


def test_shared_terms_match_the_vehicle(shared):
    terms = mp.shared_terms(shared)
    assert terms.mass == pytest.approx(shared.mass, rel=1e-12)
    np.testing.assert_allclose(terms.com, shared.cg, atol=1e-12)
    np.testing.assert_allclose(terms.f_max, 46.46)
    np.testing.assert_allclose(terms.lag, 0.1)
    # RK4's real stability bound 2.785 / λ on the fastest drag mode, roll's D/I ≈ 3.3/0.12
    assert 0.08 < mp.rk4_stable_step(shared) < 0.12


def test_other_vehicles_are_refused_by_name():
    from urblc.bundled import vehicle_path
    from urblc.compile.vehicle import compile_path

    urbl = compile_path(vehicle_path("bluerov2/urbl"))
    with pytest.raises(ValueError, match=r"field model only, not \['surface', 'seabed'\]"):
        mp.shared_terms(urbl)


def test_changing_profiles_are_refused(shared):
    with pytest.raises(ValueError, match="profile 'composite' changes its commands"):
        mp.profile_commands(shared, "composite")


def test_reference_grid_is_enforced(shared):
    ref = mp.reference_trajectory(shared, 0.01, MIXED)
    with pytest.raises(ValueError, match="times must lie on the reference's grid"):
        mp.max_error(ref, np.array([0.0005]), np.zeros((1, 3)))
