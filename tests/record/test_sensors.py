"""urblc.record.sensors: what an IMU, a Bar30 and the rotors read, from first principles.

A solid cube as dense as the water (weight and buoyancy cancel) with linear drag D and no
added mass: the only force that is not gravity's is what an accelerometer feels, so its
reading is (buoyancy − drag)/m, whatever the motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builders import cube

from urblc.record.sensors import ATMOSPHERE, SensorModel

RHO, G = 1025.0, 9.81
SIDE, DRAG = 0.5, 5.0  # [m], [N·s/m]
MASS = RHO * SIDE**3  # neutral: 128.125 kg


def state(model: SensorModel, z: float, roll: float = 0.0, nu=(0, 0, 0, 0, 0, 0)):
    q, y = model.system.initial_state(np.array([1.0, 2.0, z]), np.array([roll, 0.0, 0.0]))
    y[:6] = nu
    return q, y


@pytest.fixture(scope="module")
def deep(tmp_path_factory):
    vehicle = cube(tmp_path_factory.mktemp("deep"), SIDE, RHO, DRAG, {"density": RHO, "gravity": G})
    return SensorModel(vehicle)


@pytest.fixture(scope="module")
def shallow(tmp_path_factory):
    water = {"density": RHO, "gravity": G, "surface": 2.0}
    return SensorModel(cube(tmp_path_factory.mktemp("shallow"), SIDE, RHO, DRAG, water))


def test_at_rest_level_reads_plus_g_and_depth_pressure(deep):
    q, y = state(deep, -10.0)
    r = deep.read(3.0, q, y, np.zeros(0))
    np.testing.assert_allclose(r.specific_force, [0.0, 0.0, G], atol=1e-9)
    assert r.pressure == pytest.approx(101325.0 + RHO * G * 10.0, rel=1e-12)  # 10 m below z = 0
    assert r.time == 3.0
    np.testing.assert_array_equal(r.position, [1.0, 2.0, -10.0])
    np.testing.assert_allclose(r.orientation, [0, 0, 0, 1])
    assert r.thrust.shape == r.rotor_speed.shape == r.rotor_angle.shape == (0,)


def test_tilted_at_rest_reads_gravity_in_body_axes(deep):
    roll = math.radians(30.0)  # rolled right-side down: world up leans towards body +y
    q, y = state(deep, -10.0, roll=roll)
    r = deep.read(0.0, q, y, np.zeros(0))
    np.testing.assert_allclose(r.specific_force, [0.0, G * math.sin(roll), G * math.cos(roll)],
                               atol=1e-9)  # fmt: skip


def test_surge_deceleration_shows_on_x(deep):
    u = 0.8  # [m/s] forward; the drag −D u is the only non-gravitational force
    q, y = state(deep, -10.0, nu=(u, 0, 0, 0, 0, 0))
    r = deep.read(0.0, q, y, np.zeros(0))
    np.testing.assert_allclose(r.specific_force, [-DRAG * u / MASS, 0.0, G], atol=1e-9)
    np.testing.assert_allclose(r.linear, [u, 0, 0])


def test_turning_without_side_force_reads_no_lateral_acceleration(deep):
    """Surging at u while yawing at r with nothing pushing sideways: the body frame turns
    under the velocity (ν̇_y = −r u) but the accelerometer, which reads the forces, sees no
    sideways push: the transport term ω × v is in the reading."""
    u, r_yaw = 1.0, 0.5
    q, y = state(deep, -10.0, nu=(u, 0, 0, 0, 0, r_yaw))
    reading = deep.read(0.0, q, y, np.zeros(0))
    np.testing.assert_allclose(reading.specific_force, [-DRAG * u / MASS, 0.0, G], atol=1e-9)
    np.testing.assert_allclose(reading.angular, [0, 0, r_yaw])


def test_pressure_counts_depth_below_the_surface_and_is_atmospheric_above(shallow):
    q, y = state(shallow, -8.0)  # the surface is at z = 2 m: 10 m deep
    assert shallow.read(0.0, q, y, np.zeros(0)).pressure == pytest.approx(
        101325.0 + RHO * G * 10.0, rel=1e-12
    )
    q, y = state(shallow, 5.0)  # 3 m above the water
    assert shallow.read(0.0, q, y, np.zeros(0)).pressure == ATMOSPHERE == 101325.0


def test_rotors_and_thrust_per_thruster(bluerov2):
    model = SensorModel(bluerov2)
    q, y = model.system.initial_state(np.array([0.0, 0.0, -20.0]), np.zeros(3))
    n = model.n
    assert n == 6
    q[7:] = np.arange(n) * 0.5
    y[6 : 6 + n] = np.linspace(-100.0, 100.0, n)  # rotor speeds [rad/s]
    r = model.read(1.0, q, y, np.zeros(n))
    np.testing.assert_array_equal(r.rotor_angle, np.arange(n) * 0.5)
    np.testing.assert_array_equal(r.rotor_speed, np.linspace(-100.0, 100.0, n))
    expected = model.system.thruster_outputs(q, y)["thrust"]
    np.testing.assert_array_equal(r.thrust, expected)
    assert np.all(np.sign(r.thrust[r.rotor_speed != 0]) != 0)
