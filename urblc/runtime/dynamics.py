"""The vehicle's equations of motion: Pinocchio's ABA with field and propeller forces.

Generalised coordinates are Pinocchio's: q = [position, quaternion (x y z w), rotor
angles], v = [body twist ν (linear, angular; Fossen's [u v w p q r]), rotor speeds ω].
The integrator state is (q, y) with y = [v, motor currents i, lagged voltages V].

``System.rhs`` is the exact derivative; ``System.solve_w`` solves with the matrix
W = I − γh·J̃ of a Rosenbrock-W method, where J̃ keeps only the stiff parts of the
Jacobian: the rotor/motor coupling per thruster (time constants of microseconds with
URBL's 1e-6 kg·m² rotor), the command lag, and the body's field damping.
"""

from __future__ import annotations

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.runtime.forces import FieldModel, ForceModel
from urblc.runtime.propeller import PropellerModel


class System:
    """State layout, derivative and stiff-part solves for one compiled vehicle."""

    def __init__(self, vehicle: CompiledVehicle, forces: list[ForceModel] | None = None) -> None:
        import pinocchio as pin

        self.pin = pin
        self.vehicle = vehicle
        self.model = vehicle.model
        self.data = self.model.createData()
        self.forces: list[ForceModel] = (
            forces if forces is not None else [FieldModel(vehicle.damping, vehicle.buoyancy)]
        )
        self.prop = PropellerModel(
            vehicle.thrusters, vehicle.thruster_axes, vehicle.thruster_positions
        )
        n = self.prop.n
        self.n = n
        self.nq = self.model.nq
        self.nv = self.model.nv
        if self.nv != 6 + n:
            raise ValueError("model must be a free-flyer with one rotor joint per thruster")
        self.ny = self.nv + 2 * n
        self.tau = np.zeros(self.nv)
        # body block of J̃: ν̇ ≈ −M⁻¹ D ν (M: rigid-body mass matrix, constant in body axes)
        M = pin.crba(self.model, self.data, pin.neutral(self.model))[:6, :6]
        M = 0.5 * (M + M.T)
        self.body_jacobian = -np.linalg.solve(M, sum(f.damping for f in self.forces))
        self._w_cache: dict[float, np.ndarray] = {}

    # --- state -----------------------------------------------------------------------
    def initial_state(self, position, rpy) -> tuple[np.ndarray, np.ndarray]:
        """At rest at ``position`` [m] with attitude ``rpy`` [rad], thrusters off."""
        pin = self.pin
        q = pin.neutral(self.model)
        q[:3] = position
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float)))
        q[3:7] = quat.coeffs()
        return q, np.zeros(self.ny)

    @staticmethod
    def up_in_body(q: np.ndarray) -> np.ndarray:
        """World +z expressed in the body frame (third row of R(q))."""
        x, y, z, w = q[3], q[4], q[5], q[6]
        return np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])

    # --- derivative -------------------------------------------------------------------
    def rhs(self, q: np.ndarray, y: np.ndarray, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """dy/dt for commands u ∈ [−1, 1]^n held constant."""
        p = self.prop
        n, nv = self.n, self.nv
        v = y[:nv]
        nu = v[:6]
        s = p.dir * v[6:]
        cur = y[nv : nv + n]
        volt = y[nv + n :]
        up = self.up_in_body(q)
        va = p.G @ nu
        slip = p.kr * s - va
        thrust = p.km * np.abs(s) * slip
        load = -p.km_eta * va * slip - p.kloss * s
        tau = self.tau
        wrench = p.Bt @ np.concatenate((thrust, p.dir * load))
        for force in self.forces:
            wrench = wrench + force.wrench(nu, up, t)
        tau[:6] = wrench
        tau[6:] = p.dir * (p.k * cur - p.d * s + load)
        out = np.empty(self.ny)
        out[:nv] = self.pin.aba(self.model, self.data, q, v, tau)
        out[nv : nv + n] = (volt - p.R * cur - p.k * s) / p.L
        out[nv + n :] = (u * p.vsup - volt) / p.lag
        return out

    # --- stiff part ---------------------------------------------------------------------
    def body_w_inverse(self, gh: float) -> np.ndarray:
        """(I − γh J̃_body)⁻¹ for the body twist, cached per γh."""
        inv = self._w_cache.get(gh)
        if inv is None:
            inv = np.linalg.inv(np.eye(6) - gh * self.body_jacobian)
            self._w_cache[gh] = inv
        return inv

    def w_factors(self, q: np.ndarray, y: np.ndarray, gh: float) -> tuple:
        """Per-step pieces of W = I − γh J̃.

        J̃ is block lower-triangular: body twist ν (field damping, constant), then per
        thruster the rotor speed ω and current i (a 2×2 block, coupled by the motor constant)
        with their exact couplings to ν (through the axial speed v_a) and to the lagged
        voltage V. Keeping every coupling *into* the stiff rows exact is what keeps the
        method second order when those rows are stiff (algebraic in the limit).
        """
        p = self.prop
        nu = y[:6]
        s = p.dir * y[6 : self.nv]
        va = p.G @ nu
        inv_j = 1.0 / p.J
        a = gh * p.speed_coefficient(va) * inv_j  # −∂ω̇/∂ω · γh
        b = gh * p.R / p.L  # −∂i̇/∂i · γh
        cj = gh * p.dir * p.k * inv_j  # ∂ω̇/∂i · γh
        cl = gh * p.dir * p.k / p.L  # −∂i̇/∂ω · γh
        det = (1.0 + a) * (1.0 + b) + cj * cl
        # ∂ω̇/∂ν · γh = direction · ∂τ_load/∂v_a / J · G
        c_nu = (gh * p.dir * inv_j * (-p.km_eta * (p.kr * s - 2.0 * va)))[:, None] * p.G
        return (
            self.body_w_inverse(gh),
            1.0 + a,
            1.0 + b,
            cj,
            cl,
            1.0 / det,
            c_nu,
            gh / p.L,
            1.0 / (1.0 + gh / p.lag),
        )

    def solve_w(self, factors: tuple, r: np.ndarray) -> np.ndarray:
        """Solve W k = r by block forward substitution (see ``w_factors``)."""
        winv, one_a, one_b, cj, cl, inv_det, c_nu, gh_l, vfac = factors
        nv, n = self.nv, self.n
        k = np.empty_like(r)
        k_nu = winv @ r[:6]
        k[:6] = k_nu
        k_v = r[nv + n :] * vfac
        k[nv + n :] = k_v
        rw = r[6:nv] + c_nu @ k_nu
        ri = r[nv : nv + n] + gh_l * k_v
        k[6:nv] = (one_b * rw + cj * ri) * inv_det
        k[nv : nv + n] = (one_a * ri - cl * rw) * inv_det
        return k

    # --- outputs --------------------------------------------------------------------------
    def thruster_outputs(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Rotor speed ω [rad/s], thrust [N], current [A], voltage [V] per thruster."""
        p = self.prop
        nv, n = self.nv, self.n
        s = p.dir * y[6:nv]
        va = p.G @ y[:6]
        return {
            "speed": y[6:nv].copy(),
            "thrust": p.thrust(s, va),
            "current": y[nv : nv + n].copy(),
            "voltage": y[nv + n :].copy(),
        }
