"""A free surface: buoyant bodies surface and float at their waterline."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builders import cube, with_water

from urblc.models import surface
from urblc.runtime.commands import ConstantSource
from urblc.runtime.dynamics import System
from urblc.runtime.integrator import Stepper
from urblc.runtime.simulate import Timing, simulate

RHO, G = 1000.0, 9.81


def _cube(tmp_path, density: float, drag: float = 1.0, side: float = 0.1):
    return cube(tmp_path, side, density, drag, {"density": RHO, "gravity": G, "surface": 0.0})


@pytest.mark.parametrize("density", [500.0, 800.0])
def test_a_buoyant_cube_surfaces_and_floats_at_its_waterline(tmp_path, density):
    """Submerged fraction = ρ_body/ρ_water: the centre sits h(1/2 − ρ_b/ρ_w) above z_s."""
    body = _cube(tmp_path, density)
    traj = simulate(
        body, ConstantSource(np.zeros(0)), 30.0, Timing(0.01, 0.01, 0.1, 1e-6),
        position=np.array([0.0, 0.0, -1.0]),
    )  # fmt: skip
    waterline = 0.1 * (0.5 - density / RHO)
    assert traj.q[-1, 2] == pytest.approx(waterline, abs=1e-5)
    assert abs(traj.y[-1, 2]) < 1e-5  # at rest there (it may jump out first: no added mass)


def test_heave_at_the_surface_oscillates_with_the_waterplane_stiffness(tmp_path):
    """Drag off: m z'' = −ρ g A_wp z, A_wp = h²: period 2π √(m / (ρ g h²))."""
    side, density = 0.1, 500.0
    body = _cube(tmp_path, density, drag=0.0, side=side)
    m = density * side**3
    period = 2 * math.pi * math.sqrt(m / (RHO * G * side**2))  # 0.142 s
    system = System(body)
    q, y = system.initial_state(np.array([0.0, 0.0, 0.01]), np.zeros(3))  # 1 cm high
    stepper = Stepper(system, 1e-4)
    heights = []
    for _ in range(round(5 * period / 1e-4)):
        q, y = stepper.step(q, y, np.zeros(0))
        heights.append(q[2])
    z = np.array(heights)
    crossings = np.flatnonzero(np.diff(np.sign(z)) != 0)
    measured = 2 * np.mean(np.diff(crossings)) * 1e-4
    assert measured == pytest.approx(period, rel=1e-3)
    assert np.abs(z).max() == pytest.approx(0.01, rel=1e-3)  # no energy gained or lost


def test_the_bluerov2_floats_with_its_weight_of_water_submerged(bluerov2_urbl):
    floating = with_water(bluerov2_urbl, surface=0.0)
    system = System(floating)
    traj = simulate(
        floating, ConstantSource(np.zeros(6)), 60.0, system=system,
        position=np.array([0.0, 0.0, -1.0]),
    )  # fmt: skip
    q = traj.q[-1]
    fractions = surface.fractions(floating.params("surface"), q[2], system.up_in_body(q))
    volumes = np.array([link.volume for link in floating.links])
    submerged = float(fractions @ volumes)
    assert submerged == pytest.approx(floating.mass / RHO, rel=1e-4)  # Archimedes
    assert fractions.min() > 0 and fractions.max() == 1.0  # the top parts are out
    assert abs(traj.y[-1, 2]) < 1e-3


def test_the_surface_survives_the_build_artifact(bluerov2, tmp_path):
    from urblc.compile.artifact import load, save

    save(with_water(bluerov2, surface=-2.5), tmp_path / "s.urblc")
    assert float(load(tmp_path / "s.urblc").params("surface").level) == -2.5
    save(with_water(bluerov2, surface=None), tmp_path / "d.urblc")
    assert load(tmp_path / "d.urblc").params("surface") is None
