"""ROS2: a two-stage, second-order, L-stable Rosenbrock-W method on the Lie group of q.

Verwer, Spee, Blom, Hundsdorfer, "A second-order Rosenbrock method applied to
photochemical dispersion problems", SIAM J. Sci. Comput. 20 (1999):

    W k1 = f(y_n)
    W k2 = f(y_n + h k1) − 2 k1
    y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2,        W = I − γh J̃

It is of order 2 for any matrix J̃ (a W-method) and L-stable where J̃ is the true Jacobian,
for both roots γ = 1 ± 1/√2 of 2γ² − 4γ + 1 = 0. We take γ = 1 − 1/√2: on y' = λy its
local error is (γ − γ² − 1/6)(hλ)³ = 0.040 (hλ)³, 34 times smaller than with Verwer's
γ = 1 + 1/√2 (−1.37 (hλ)³), which was chosen there for positivity, not needed here.

Why this method: with URBL's rotor (1e-6 kg·m²) the rotor/motor time constants are
micro- to milliseconds, a thousand times shorter than the step a vehicle needs (1e-2 s);
explicit methods would need microsecond steps, and a fully implicit solver would need
Newton iterations through the multibody. Here J̃ holds only the stiff parts — the body's
field damping (constant), and per thruster the rotor speed / motor current 2×2 block with
its exact couplings to the body twist (through the axial speed) and to the lagged supply
voltage, and the command lag itself — so W⁻¹ is block triangular and cheap, and each
step costs two ABA calls. Every coupling *into* a stiff row is exact: that is what keeps
second order when those rows are stiff (algebraic in the limit). (Advancing the linear
command lag exactly instead, and feeding it to the motor rows as a known input through
f_t, was tried and is worse: the stiff current then lags its input by O(h²) per step, an
order reduction to 1 that the convergence test catches.)

For the configuration q (where W = I) the scheme is Heun's method, advanced with
``pin.integrate``, the exponential map of SE(3) × rotor angles.
"""

from __future__ import annotations

import math

import numpy as np

from urblc.runtime.dynamics import System

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)


class Stepper:
    """ROS2 steps of size h for one system, with its fused operators and work arrays.

    The derivative is evaluated as one matrix product for everything linear in
    z = [ν, ω, i, V, e] (field drag and buoyancy, motor equations, the axial speeds and
    the propeller slip k_r s − v_a) plus the two bilinear propeller terms, then ABA.
    ``tests/runtime/test_integrator.py`` checks it against ``System.rhs``.
    """

    def __init__(self, system: System, h: float) -> None:
        if system.forces and any(type(f).__name__ != "FieldModel" for f in system.forces):
            raise ValueError("the fused stepper knows the field model only")
        self.system = system
        self.h = h
        p = system.prop
        n, nv = system.n, system.nv
        self.n, self.nv = n, nv
        self.ns = nv + n  # v and currents; then the lagged voltages
        ny = system.ny
        field = system.forces[0] if system.forces else None
        D = field.damping if field is not None else np.zeros((6, 6))
        K = field.buoyancy if field is not None else np.zeros((6, 3))
        w = np.arange(6, nv)  # rotor speeds in z
        i = np.arange(nv, nv + n)  # currents
        V = np.arange(nv + n, ny)  # lagged voltages
        rows = np.arange(n)
        # L @ z, z = [y, e]: rows [tau (nv) | di/dt (n) | v_a (n) | slip (n)]
        L = np.zeros((nv + 3 * n, ny + 3))
        L[:6, :6] = -D
        L[:6, ny:] = K
        L[:6, w] = -p.Bt[:, n:] * p.kloss  # −k_loss s, as a couple on the root
        L[6 + rows, i] = p.dir * p.k
        L[6 + rows, w] = -(p.d + p.kloss)
        L[nv + rows, V] = 1.0 / p.L
        L[nv + rows, i] = -p.R / p.L
        L[nv + rows, w] = -p.k * p.dir / p.L
        L[nv + n : nv + 2 * n, :6] = p.G
        L[nv + 2 * n + rows, w] = p.kr * p.dir
        L[nv + 2 * n :, :6] = -p.G
        self.L = L
        # tau += N @ [thrust; k_m/η v_a slip]
        N = np.zeros((nv, 2 * n))
        N[:6, :n] = p.Bt[:, :n]
        N[:6, n:] = -p.Bt[:, n:] * p.dir
        N[6 + rows, n + rows] = -p.dir
        self.N = N
        self.z = np.zeros(ny + 3)
        self.tn = np.zeros(2 * n)
        # W pieces for this h
        gh = GAMMA * h
        self.gh = gh
        self.body_winv = np.linalg.inv(np.eye(6) - gh * system.body_jacobian)
        inv_j = 1.0 / p.J
        self.a0 = gh * (p.d + p.kloss) * inv_j
        self.a1 = gh * p.km_eta * p.kr * inv_j
        self.one_b = 1.0 + gh * p.R / p.L
        self.cj = gh * p.dir * p.k * inv_j
        self.cl = gh * p.dir * p.k / p.L
        self.cjcl = self.cj * self.cl
        self.cw = -gh * p.dir * inv_j * p.km_eta  # × (slip − v_a): γh ∂ω̇/∂v_a
        self.G = p.G
        self.gh_l = gh / p.L  # −γh ∂(di/dt)/∂V
        self.vfac = 1.0 / (1.0 + gh / p.lag)  # the command lag's (diagonal) block
        self.inv_lag = 1.0 / p.lag
        self.vsup = p.vsup
        self.kmv = p.km
        self.km_eta = p.km_eta

    def rhs(
        self, q: np.ndarray, y: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dy/dt at (q, y) for supply voltage targets u·V_s, and the axial speeds and slips."""
        n, nv = self.n, self.nv
        x, yy, zz, w = q[3:7].tolist()
        z = self.z
        z[: len(y)] = y
        z[len(y) :] = (2.0 * (x * zz - w * yy), 2.0 * (yy * zz + w * x), 1.0 - 2.0 * (x * x + yy * yy))
        lin = self.L @ z
        va = lin[nv + n : nv + 2 * n]
        slip = lin[nv + 2 * n :]
        tn = self.tn
        np.multiply(self.kmv * np.abs(y[6:nv]), slip, out=tn[:n])
        np.multiply(self.km_eta * va, slip, out=tn[n:])
        tau = lin[:nv] + self.N @ tn
        f = np.empty(len(y))
        sysm = self.system
        f[:nv] = sysm.pin.aba(sysm.model, sysm.data, q, y[:nv], tau)
        f[nv : self.ns] = lin[nv : nv + n]
        f[self.ns :] = (target - y[self.ns :]) * self.inv_lag
        return f, va, slip

    def step(self, q: np.ndarray, y: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, y) by h with commands u held."""
        h, nv, ns = self.h, self.nv, self.ns
        integrate = self.system.pin.integrate
        model = self.system.model
        target = u * self.vsup
        f0, va, slip = self.rhs(q, y, target)
        # per-thruster 2×2 blocks of W⁻¹ and the coupling of ω to ν
        one_a = 1.0 + self.a0 + self.a1 * va
        inv_det = 1.0 / (one_a * self.one_b + self.cjcl)
        P = self.one_b * inv_det
        Q = self.cj * inv_det
        R = one_a * inv_det
        S = self.cl * inv_det
        cw = self.cw * (slip - va)
        winv, G, gh_l, vfac = self.body_winv, self.G, self.gh_l, self.vfac

        def solve(r: np.ndarray) -> np.ndarray:
            k_nu = winv @ r[:6]
            k_v = r[ns:] * vfac
            rw = r[6:nv] + cw * (G @ k_nu)
            ri = r[nv:ns] + gh_l * k_v
            return np.concatenate((k_nu, P * rw + Q * ri, R * ri - S * rw, k_v))

        k1 = solve(f0)
        y1 = y + h * k1
        q1 = integrate(model, q, h * y[:nv])
        f1 = self.rhs(q1, y1, target)[0]
        f1 -= 2.0 * k1
        k2 = solve(f1)
        q_next = integrate(model, q, (0.5 * h) * (y[:nv] + y1[:nv]))
        return q_next, y + h * (1.5 * k1 + 0.5 * k2)
