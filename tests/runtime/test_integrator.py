"""The stepper's fused derivative equals the plain one; steps are deterministic."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from urblc.compile.fossen import FossenTerms
from urblc.runtime.dynamics import System
from urblc.runtime.integrator import Stepper


def _fossen_terms() -> FossenTerms:
    """Full (coupled) Fossen matrices at a point off the root, Coriolis on."""
    rng = np.random.default_rng(11)
    a, d = rng.normal(size=(6, 6)), rng.normal(size=(6, 6))
    return FossenTerms(
        added_mass=a @ a.T + np.eye(6),
        linear_damping=d @ d.T,
        quadratic_damping=np.array([18.0, 21.0, 37.0, 1.5, 1.6, 1.7]),
        point=np.array([0.01, -0.02, 0.03]),
    )


WATERS = {
    "deep still water": {},
    "a current": {"current": np.array([0.3, -0.2, 0.1])},
    "a free surface": {"surface": 0.0},
    "Fossen terms in a current": {
        "fossen": _fossen_terms(),
        "current": np.array([0.3, -0.2, 0.1]),
    },
}


@pytest.mark.parametrize("water", list(WATERS))
def test_fused_rhs_matches_the_plain_equations(bluerov2, water):
    """On random states (depths within the surface's reach, all attitudes, any command)."""
    vehicle = dataclasses.replace(bluerov2, **WATERS[water])
    system = System(vehicle)
    stepper = Stepper(system, 0.02)
    rng = np.random.default_rng(7)
    scale = np.r_[np.ones(6), 300 * np.ones(6), 10 * np.ones(6), 14.8 * np.ones(6)]
    for _ in range(20):  # y: twist, rotor speeds [rad/s], currents [A], voltages [V]
        position = np.r_[rng.normal(size=2), rng.uniform(-0.2, 0.2)]
        q, _ = system.initial_state(position, rng.uniform(-1, 1, size=3))
        y = rng.normal(size=system.ny) * scale
        u = rng.uniform(-1, 1, size=6)
        fused = stepper.rhs(q, y, u * vehicle.thrusters.voltage)[0]
        plain = system.rhs(q, y, u)
        np.testing.assert_allclose(fused, plain, rtol=1e-12, atol=1e-9 * np.abs(plain).max())


def test_steps_are_deterministic(bluerov2):
    system = System(bluerov2)
    u = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2])
    runs = []
    for _ in range(2):
        stepper = Stepper(system, 0.02)
        q, y = system.initial_state(np.zeros(3), np.zeros(3))
        for _ in range(100):
            q, y = stepper.step(q, y, u)
        runs.append(np.concatenate((q, y)).tobytes())
    assert runs[0] == runs[1]
