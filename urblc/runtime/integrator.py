"""A two-stage, second-order, L-stable Rosenbrock-W method on the Lie group of q.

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
linear damping (constant, plus where a force model's Jacobian acts, e.g. Fossen's
quadratic damping or the sea floor, evaluated each step), and per thruster the rotor
speed / motor current 2×2 block with its exact couplings to the body twist (through the
axial speed) and to the lagged supply voltage, and the command lag itself — so W⁻¹ is
block triangular and cheap, and each step costs two ABA calls. Every coupling *into* a
stiff row is exact: that is what keeps second order when those rows are stiff (algebraic
in the limit). (Advancing the linear command lag exactly instead, and feeding it to the
motor rows as a known input through f_t, was tried and is worse: the stiff current then
lags its input by O(h²) per step, an order reduction to 1 that the convergence test
catches.)

For the configuration q (where W = I) the scheme is Heun's method, advanced with
``pin.integrate``, the exponential map of SE(3) × rotor angles.
"""

from __future__ import annotations

import math

import numpy as np

from urblc.models.propeller import kernels
from urblc.runtime.dynamics import System

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)


class Stepper:
    """Rosenbrock-W steps of size h for one system, with its fused operators and work arrays.

    The derivative is evaluated as one matrix product for everything linear in
    z = [ν, ω, i, V, e] (the models' constant damping and buoyancy, motor equations, the
    axial speeds and the propeller slip k_r s − v_a) plus the two bilinear propeller terms
    and the models' nonlinear wrenches, then ABA.
    ``tests/runtime/test_integrator.py`` checks it against ``System.rhs``.
    """

    def __init__(self, system: System, h: float, tolerance: float = 1e-6) -> None:
        self.system = system
        self.h = h
        p = system.prop
        n, nv = system.n, system.nv
        self.n, self.nv = n, nv
        self.ns = nv + n  # v and currents; then the lagged voltages
        ny = system.ny
        D, K = system.damping, system.buoyancy  # the models' constant linear part
        w = np.arange(6, nv)  # rotor speeds in z
        i = np.arange(nv, nv + n)  # currents
        V = np.arange(nv + n, ny)  # lagged voltages
        rows = np.arange(n)
        # lin = L @ z, z = [y, e, Rᵀv_current, u·V_s]; rows of lin:
        #   [tau (nv) | dy/dt of currents and voltages (2n) | k_m ω (n) | k_m/η v_a (n)
        #    | slip (n) | slip (n) | v_a (n)]
        self.r_rates = slice(nv, nv + 2 * n)
        self.r_kmw = slice(nv + 2 * n, nv + 3 * n)
        self.r_kva = slice(nv + 3 * n, nv + 4 * n)
        self.r_slip2 = slice(nv + 4 * n, nv + 6 * n)
        self.r_slip = slice(nv + 4 * n, nv + 5 * n)
        self.r_va = slice(nv + 6 * n, nv + 7 * n)
        L = np.zeros((nv + 7 * n, ny + 6 + n))
        e = slice(ny, ny + 3)
        flow = slice(ny + 3, ny + 6)  # the water's velocity in the body frame
        target = np.arange(ny + 6, ny + 6 + n)
        L[:6, :6] = -D
        L[:6, e] = K if system.lumped is None else K + system.gravity  # lumped: weight too
        L[:6, w] = -p.Bt[:, n:] * p.kloss  # −k_loss s, as a couple on the root
        L[6 + rows, i] = p.dir * p.k
        L[6 + rows, w] = -(p.d + p.kloss)
        L[nv + rows, V] = p.inv_L
        L[nv + rows, i] = -p.R * p.inv_L
        L[nv + rows, w] = -p.k * p.dir * p.inv_L
        L[nv + n + rows, target] = 1.0 / p.lag
        L[nv + n + rows, V] = -1.0 / p.lag
        L[nv + 2 * n + rows, w] = p.km
        L[nv + 3 * n : nv + 4 * n, :6] = p.km_eta[:, None] * p.G
        for block in (4, 5):
            L[nv + block * n + rows, w] = p.kr * p.dir
            L[nv + block * n : nv + (block + 1) * n, :6] = -p.G
        L[nv + 6 * n :, :6] = p.G
        # drag and propellers see ν − [flow; 0]: each ν column's linear part, negated
        for part in (slice(0, 6), slice(nv + 3 * n, nv + 7 * n)):
            L[part, flow] = -L[part, :3]
        self.L = L
        self.has_current = system.time_varying or bool(np.any(system.flow != 0.0))
        self.wrenches = system.wrenches  # the models' nonlinear wrenches, in registry order
        self.stiff = bool(system.jacobians)  # some model's Jacobian may join W's body block
        self.out = np.zeros(6)
        # tau += N @ [thrust; k_m/η v_a slip]
        N = np.zeros((nv, 2 * n))
        N[:6, :n] = p.Bt[:, :n]
        N[:6, n:] = -p.Bt[:, n:] * p.dir
        N[6 + rows, n + rows] = -p.dir
        self.N = N
        self.z = np.zeros(ny + 6 + n)
        self.ny = ny
        self.tn = np.zeros(2 * n)
        self.G = p.G
        self.prop = p
        self.dir = p.dir
        self.kq = p.kq
        self._coef: dict[float, tuple] = {}
        # error weights of the embedded first-order solution: position/attitude tangent
        # [m, rad], body twist [m/s, rad/s], lagged voltages [fraction of the supply];
        # rotor speeds and currents are slaved to those (stiff) and left out
        self.atol_q = tolerance
        self.atol_nu = tolerance
        self.atol_v = tolerance * p.vsup

    def _coefficients(self, h: float) -> tuple:
        """The parts of W that depend on h only (cached per step size)."""
        coef = self._coef.get(h)
        if coef is None:
            p = self.system.prop
            gh = GAMMA * h
            inv_j = 1.0 / p.J
            one_b = 1.0 + gh * p.R * p.inv_L
            cj = gh * p.dir * p.k * inv_j
            cl = gh * p.dir * p.k * p.inv_L
            coef = (
                np.linalg.inv(np.eye(6) - gh * self.system.body_jacobian),
                1.0 + gh * (p.d + p.kloss) * inv_j,  # 1 + a, less its v_a part
                gh * p.km_eta * p.kr * inv_j,  # ∂a/∂v_a
                one_b,
                cj,
                cl,
                cj * cl,
                -gh * p.dir * inv_j * p.km_eta,  # × (slip − v_a): γh ∂ω̇/∂v_a
                gh * p.inv_L,  # −γh ∂(di/dt)/∂V
                1.0 / (1.0 + gh / p.lag),  # the command lag's (diagonal) block
                2.0 * gh * p.kq * inv_j,  # ∂a/∂|s|: the k_q s|s| torque's −2 k_q |s|
            )
            if len(self._coef) > 64:
                self._coef.clear()
            self._coef[h] = coef
        return coef

    def rhs(
        self, q: np.ndarray, y: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dy/dt at (q, y) for the lag's voltage targets (``kernels.target(prop, u)``) [V].

        Also returns the axial speeds and slips (for W).
        """
        nv, ny = self.nv, self.ny
        x, yy, zz, w = q[3:7].tolist()
        z = self.z
        z[:ny] = y
        z[ny : ny + 3] = (
            2.0 * (x * zz - w * yy),
            2.0 * (yy * zz + w * x),
            1.0 - 2.0 * (x * x + yy * yy),
        )
        if self.has_current:
            z[ny + 3 : ny + 6] = self.system.flow_in_body(q)
        z[ny + 6 :] = target
        lin = self.L @ z
        n = self.n
        p = self.prop
        tn = self.tn  # [thrust = ρ k_m |ω| slip ; ρ k_m/η v_a slip + k_q s|s|]
        np.abs(lin[self.r_kmw], out=tn[:n])
        tn[n:] = lin[self.r_kva]
        tn *= lin[self.r_slip2]
        if p.has_reverse or p.has_kq or p.has_table or p.has_symmetric:
            s = self.dir * y[6:nv]
            if p.has_reverse or p.has_symmetric:
                tn[:n] *= kernels.rho(p, s)
                tn[n:] *= kernels.eta_factor(p, s, lin[self.r_va], lin[self.r_slip])
            if p.has_kq:
                tn[n:] += self.kq * s * np.abs(s)
        sysm = self.system
        if p.has_table:
            volt = y[nv + n :]
            tn[:n] += kernels.thrust(
                p, np.zeros(n), np.zeros(n), volt
            )  # the tables (k_m = 0 there)
            tau = lin[:nv] + self.N @ tn
            tau[:6] += p.Bt[:, n:] @ kernels.table_torque(p, volt)
        else:
            tau = lin[:nv] + self.N @ tn
        if self.wrenches:
            up = z[ny : ny + 3]
            flow = z[ny + 3 : ny + 6]
            nu = y[:6]
            rel = nu
            if self.has_current:  # the twist relative to the water
                rel = nu.copy()
                rel[:3] -= flow
            out = self.out
            for kernel, params in self.wrenches:
                if kernel(params, q, nu, rel, up, flow, out):
                    tau[:6] += out
        acc = sysm.accelerations(q, y[:nv], tau)
        return np.concatenate((acc, lin[self.r_rates])), lin[self.r_va], lin[self.r_slip]

    def step(
        self, q: np.ndarray, y: np.ndarray, u: np.ndarray, h: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, y) by h (default: the stepper's) with commands u held."""
        q_next, y_next, _, _ = self.step_with_error(q, y, u, self.h if h is None else h, False)
        return q_next, y_next

    def step_with_error(
        self, q: np.ndarray, y: np.ndarray, u: np.ndarray, h: float, estimate: bool = True
    ) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """One step, its error estimate, and the tangent the configuration moved along.

        The estimate is y_{n+1} − (y_n + h k1) = h (k1 + k2) / 2, scaled component-wise
        by tol·(1 + |y|) (see ``__init__``), max norm: ≤ 1 accepts. q_{n+1} is
        ``integrate(q_n, tangent)``; ``integrate(q_n, θ·tangent)`` is the path between.
        """
        nv, ns = self.nv, self.ns
        integrate = self.system.integrate
        (winv, one_a0, a1, one_b, cj, cl, cjcl, cw0, gh_l, vfac, a_q) = self._coefficients(h)
        p = self.prop
        target = kernels.target(p, u)
        f0, va, slip = self.rhs(q, y, target)
        if self.stiff:  # a model's Jacobian may act here: W's body block at this state
            z, ny = self.z, self.ny  # up and flow at q, from f0 = rhs(q, ...)
            flow = z[ny + 3 : ny + 6] if self.has_current else None
            jacobian = self.system.body_jacobian_at(q, y[:6], z[ny : ny + 3], flow)
            if jacobian is not None:
                winv = np.linalg.inv(np.eye(6) - GAMMA * h * jacobian)
        # per-thruster 2×2 blocks of W⁻¹ and the coupling of ω to ν
        s = self.dir * y[6:nv]
        eta = kernels.eta_factor(p, s, va, slip)
        one_a = one_a0 + a1 * eta * va
        if p.has_kq:  # the k_q s|s| torque's exact −2 k_q |s|
            one_a = one_a + a_q * np.abs(s)
        inv_det = 1.0 / (one_a * one_b + cjcl)
        P = one_b * inv_det
        Q = cj * inv_det
        R = one_a * inv_det
        S = cl * inv_det
        cw = cw0 * eta * (slip - va)
        G = self.G

        def solve(r: np.ndarray) -> np.ndarray:
            k_nu = winv @ r[:6]
            k_v = r[ns:] * vfac
            rw = r[6:nv] + cw * (G @ k_nu)
            ri = r[nv:ns] + gh_l * k_v
            return np.concatenate((k_nu, P * rw + Q * ri, R * ri - S * rw, k_v))

        k1 = solve(f0)
        y1 = y + h * k1
        q1 = integrate(q, h * y[:nv])
        f1 = self.rhs(q1, y1, target)[0]
        f1 -= 2.0 * k1
        k2 = solve(f1)
        tangent = (0.5 * h) * (y[:nv] + y1[:nv])
        q_next = integrate(q, tangent)
        y_next = y + h * (1.5 * k1 + 0.5 * k2)
        if not estimate:
            return q_next, y_next, 0.0, tangent
        half = 0.5 * h
        e_q = np.abs(half * (y1[:6] - y[:6])) / (self.atol_q + self.atol_q * np.abs(y[:6]))
        e_nu = np.abs(half * (k1[:6] + k2[:6])) / (self.atol_nu + self.atol_nu * np.abs(y[:6]))
        e_v = np.abs(half * (k1[ns:] + k2[ns:])) / (self.atol_v + self.atol_v * np.abs(y[ns:]))
        err = max(e_q.max(), e_nu.max(), e_v.max() if len(e_v) else 0.0)
        return q_next, y_next, err, tangent
