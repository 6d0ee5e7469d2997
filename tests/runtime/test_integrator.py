"""The stepper's fused derivative equals the plain one; steps are deterministic."""

from __future__ import annotations

import numpy as np

from urblc.runtime.dynamics import System
from urblc.runtime.integrator import Stepper


def test_fused_rhs_matches_the_plain_equations(bluerov2):
    system = System(bluerov2)
    stepper = Stepper(system, 0.02)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, _ = system.initial_state(rng.normal(size=3), rng.uniform(-1, 1, size=3))
        y = rng.normal(size=system.ny)
        y[6:12] *= 300.0  # rotor speeds [rad/s]
        y[12:18] *= 10.0  # currents [A]
        y[18:] *= 14.8  # voltages [V]
        u = rng.uniform(-1, 1, size=6)
        fused = stepper.rhs(q, y, u * bluerov2.thrusters.voltage)[0]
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
