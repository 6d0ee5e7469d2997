"""Metrics of one run from its CSV table: checked on tables whose answers are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from urblc.schema.yamlio import LineMap
from urblc.sweep.metrics import compute, energy, parse_metrics

STATE = ["time [s]", "x [m]", "y [m]", "z [m]", "qx [1]", "qy [1]", "qz [1]", "qw [1]",
         "roll [rad]", "pitch [rad]", "yaw [rad]", "u [m/s]", "v [m/s]", "w [m/s]",
         "p [rad/s]", "q [rad/s]", "r [rad/s]"]  # fmt: skip
THRUSTER = ["command [1]", "voltage [V]", "speed [rad/s]", "thrust [N]", "current [A]"]


def table(rows: int, thrusters: int = 2) -> tuple[list[str], np.ndarray]:
    names = STATE + [f"t{k}_{c}" for k in range(1, thrusters + 1) for c in THRUSTER]
    data = np.zeros((rows, len(names)))
    data[:, 0] = np.linspace(0.0, rows - 1.0, rows) * 0.5  # rows every 0.5 s
    data[:, names.index("qw [1]")] = 1.0
    return names, data


def metrics(*items):
    return parse_metrics(list(items), LineMap("sweep.yaml"))


def column(names, data, name):
    return data[:, names.index(name)]


def test_a_straight_flight_at_constant_speed():
    names, data = table(21)  # 10 s
    t = data[:, 0]
    data[:, names.index("x [m]")] = 0.5 * t  # 0.5 m/s along x
    data[:, names.index("y [m]")] = -0.2 * t
    data[:, names.index("z [m]")] = -20.0 + 0.01 * t**2  # rising, faster and faster
    data[:, names.index("u [m/s]")] = 0.5
    data[:, names.index("pitch [rad]")] = -0.1 * np.sin(t)
    m = metrics("final_x", "final_y", "final_z", "top_speed_u", "max_pitch", "depth_excursion",
                "distance", {"time_to_x": 2.0}, {"time_to_z": -19.5}, {"time_to_x": 99},
                "x [m]@3.25", "diverged")  # fmt: skip
    assert [x.name for x in m][7:11] == ["time_to_x=2", "time_to_z=-19.5", "time_to_x=99",
                                         "x [m]@3.25"]  # fmt: skip
    values = compute(m, names, data, diverged=False)
    final_x, final_y, final_z, top_u, max_pitch, excursion, dist, t_x, t_z, never, at, div = values
    assert final_x == pytest.approx(5.0) and final_y == pytest.approx(-2.0)
    assert final_z == pytest.approx(-19.0)
    assert top_u == 0.5
    assert max_pitch == pytest.approx(0.1 * np.max(np.abs(np.sin(t))))
    assert excursion == pytest.approx(1.0)
    # the path's length: the chord of each 0.5 s step, summed (>= the straight line's)
    steps = np.diff(data[:, 1:4], axis=0)
    assert dist == pytest.approx(np.sum(np.linalg.norm(steps, axis=1)))
    assert math.hypot(5.0, 2.0, 1.0) <= dist <= math.hypot(5.0, 2.0) + 1.0
    assert t_x == pytest.approx(4.0)  # x = 0.5 t reaches 2 m at 4 s
    # z = -20 + 0.01 t² reaches -19.5 at t = sqrt(50) = 7.07 s; linear between the rows
    # at 7.0 and 7.5 s
    z7, z75 = -20 + 0.01 * 49, -20 + 0.01 * 56.25
    assert t_z == pytest.approx(7.0 + 0.5 * (-19.5 - z7) / (z75 - z7))
    assert abs(t_z - math.sqrt(50)) < 0.01
    assert math.isnan(never)
    assert at == pytest.approx(1.625)  # x at 3.25 s, between rows
    assert div is False


def test_time_to_distance_and_a_target_behind():
    names, data = table(11)
    t = data[:, 0]
    data[:, names.index("x [m]")] = -1.0 * t  # going astern
    m = metrics({"time_to_x": -3}, {"time_to_distance": 3}, {"time_to_x": 1})
    back, dist, ahead = compute(m, names, data, diverged=False)
    assert back == pytest.approx(3.0) and dist == pytest.approx(3.0)
    assert math.isnan(ahead)  # it never goes forward


def test_energy_is_the_supplys_work():
    names, data = table(21)  # 10 s
    data[:, names.index("t1_voltage [V]")] = 12.0
    data[:, names.index("t1_current [A]")] = 2.0  # 24 W
    data[:, names.index("t2_voltage [V]")] = -6.0  # reversed: V and i both negative
    data[:, names.index("t2_current [A]")] = -1.0  # 6 W
    assert energy(names, data) == pytest.approx(300.0)  # (24 + 6) W × 10 s
    # a ramp of power, 0 to 30 W over 10 s: the trapezoidal rule is exact, 150 J
    ramp = data[:, 0] / 10.0
    data[:, names.index("t1_current [A]")] = 2.0 * ramp
    data[:, names.index("t2_current [A]")] = -1.0 * ramp
    (value,) = compute(metrics("energy"), names, data, diverged=False)
    assert value == pytest.approx(150.0)


def test_a_diverged_run_has_no_numbers():
    names, data = table(5)
    values = compute(metrics("final_x", "energy", "diverged"), names, data, diverged=True)
    assert math.isnan(values[0]) and math.isnan(values[1]) and values[2] is True
