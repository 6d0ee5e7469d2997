"""ROS2: a two-stage, second-order, L-stable Rosenbrock-W method on the Lie group of q.

Verwer, Spee, Blom, Hundsdorfer, "A second-order Rosenbrock method applied to
photochemical dispersion problems", SIAM J. Sci. Comput. 20 (1999):

    W k1 = f(y_n)
    W k2 = f(y_n + h k1) − 2 k1
    y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2,       W = I − γ h J̃

It is of order 2 for any matrix J̃ (a W-method), and L-stable where J̃ is the true
Jacobian, for both roots γ = 1 ± 1/√2 of 2γ² − 4γ + 1 = 0 (R(∞) = 0). We take
γ = 1 − 1/√2: on y' = λy its local error is (γ − γ² − 1/6)(hλ)³ = 0.040 (hλ)³, 34 times
smaller than with Verwer's γ = 1 + 1/√2 (−1.37 (hλ)³), which was chosen there for
positivity of concentrations, a property we do not need. J̃ here holds only the stiff parts (rotor/motor per thruster, command lag, body
damping; see ``System.w_factors``), so the rest of the dynamics is handled explicitly
(for the configuration q, where W = I, the scheme is Heun's method, advanced with
``pin.integrate``, the exponential map of SE(3) × rotor angles). Why this method: the
rotor's time constants (J/c ≈ 1e-5 s) are a thousand times shorter than the step we want
(1e-2 s); explicit methods would need microsecond steps and an implicit solver of the
whole system would need Newton iterations on the multibody. Each step costs two ABA calls
and closed-form 2×2 solves.
"""

from __future__ import annotations

import math

import numpy as np

from urblc.runtime.dynamics import System

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)


def ros2_step(
    system: System, q: np.ndarray, y: np.ndarray, u: np.ndarray, h: float, t: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Advance (q, y) by one step h with commands u held."""
    integrate = system.pin.integrate
    model = system.model
    nv = system.nv
    factors = system.w_factors(q, y, GAMMA * h)
    k1 = system.solve_w(factors, system.rhs(q, y, u, t))
    q1 = integrate(model, q, h * y[:nv])
    y1 = y + h * k1
    k2 = system.solve_w(factors, system.rhs(q1, y1, u, t + h) - 2.0 * k1)
    q_next = integrate(model, q, (0.5 * h) * (y[:nv] + y1[:nv]))
    return q_next, y + h * (1.5 * k1 + 0.5 * k2)
