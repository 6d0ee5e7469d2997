"""The vehicle's equations of motion: Pinocchio's ABA with field and propeller forces.

Generalised coordinates are Pinocchio's: q = [position, quaternion (x y z w), rotor
angles], v = [body twist ν (linear, angular; Fossen's [u v w p q r]), rotor speeds ω].
The integrator state is (q, y) with y = [v, motor currents i, lagged voltages V].

``System.rhs`` is the derivative written plainly (the SciPy reference integrates it, and
the tests check the integrator's fused version against it); ``urblc.runtime.integrator``
holds the stepping.
"""

from __future__ import annotations

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.runtime.forces import FieldModel, ForceModel
from urblc.runtime.propeller import PropellerModel


def world_to_body(quat: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """R(quat)ᵀ vec for unit quaternions (x, y, z, w), one or rows of them."""
    x, y, z, w = np.moveaxis(np.asarray(quat, dtype=float), -1, 0)
    a, b, c = vec
    return np.stack(
        [
            (1 - 2 * (y * y + z * z)) * a + 2 * (x * y + w * z) * b + 2 * (x * z - w * y) * c,
            2 * (x * y - w * z) * a + (1 - 2 * (x * x + z * z)) * b + 2 * (y * z + w * x) * c,
            2 * (x * z + w * y) * a + 2 * (y * z - w * x) * b + (1 - 2 * (x * x + y * y)) * c,
        ],
        axis=-1,
    )


class System:
    """State layout, derivative and stiff-part solves for one compiled vehicle."""

    def __init__(self, vehicle: CompiledVehicle, forces: list[ForceModel] | None = None) -> None:
        import pinocchio as pin

        self.pin = pin
        self.vehicle = vehicle
        self.model = vehicle.model
        self.data = self.model.createData()
        self.flow = vehicle.current_at(0.0)  # [m/s] the water's velocity, world frame
        self.varying_current = vehicle.current.ndim == 2
        self.surface = None
        buoyancy = vehicle.buoyancy  # all of it submerged; the surface takes off the rest
        if vehicle.surface is not None:  # buoyancy per link, by its submerged fraction
            from urblc.runtime.surface import FreeSurface

            self.surface = FreeSurface(vehicle, vehicle.surface)
        self.seabed = None
        if vehicle.floor is not None:  # the vehicle rests where its contact points reach it
            from urblc.runtime.seabed import Seabed

            self.seabed = Seabed(vehicle, vehicle.floor)
        self.fossen = None
        damping = vehicle.damping
        if vehicle.fossen is not None:  # its linear damping joins the field's
            from urblc.runtime.fossen import FossenModel

            self.fossen = FossenModel(vehicle.fossen)
            damping = damping + self.fossen.linear_damping
        self.forces: list[ForceModel] = (
            forces if forces is not None else [FieldModel(damping, buoyancy)]
        )
        self.prop = PropellerModel(
            vehicle.thrusters, vehicle.thruster_axes, vehicle.thruster_positions
        )
        n = self.prop.n
        self.n = n
        self.lumped = vehicle.lumped
        self.nq = 7 + n  # position, quaternion, rotor angles (in the model or not)
        self.nv = 6 + n
        if self.model.nv != (6 if self.lumped is not None else 6 + n):
            raise ValueError("model must be a free-flyer with one rotor joint per thruster")
        self.ny = self.nv + 2 * n
        self.tau = np.zeros(self.nv)
        # M: the rigid mass matrix, constant in body axes (rigid vehicle, axisymmetric rotors)
        if self.lumped is not None:
            M = self.lumped.mass_matrix
        else:
            M = pin.crba(self.model, self.data, pin.neutral(self.model))
            M = np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle
        self.mass_map = None
        self.body_mass = M[:6, :6].copy()  # with the added mass, if any
        total = M.copy()
        if self.fossen is not None and self.fossen.has_added_mass:
            self.body_mass += self.fossen.added_mass
            total[:6, :6] += self.fossen.added_mass
            if self.lumped is None:
                from urblc.runtime.fossen import MassMap

                self.mass_map = MassMap(M, self.fossen.added_mass)
        if self.lumped is not None:  # the closed form of urblc.compile.lumped
            self.momentum = M[:6].copy()  # p = M[:6] v
            self.inverse_mass = np.linalg.inv(total)
            self.gravity = self.lumped.gravity
        # ν̇ ≈ −(M + M_A)⁻¹ D ν: the constant, linear body damping
        self.body_jacobian = -np.linalg.solve(
            self.body_mass, sum((f.damping for f in self.forces), np.zeros((6, 6)))
        )

    # --- state -----------------------------------------------------------------------
    def initial_state(self, position, rpy) -> tuple[np.ndarray, np.ndarray]:
        """At rest at ``position`` [m] with attitude ``rpy`` [rad], thrusters off."""
        pin = self.pin
        q = np.zeros(self.nq)
        q[:7] = pin.neutral(self.model)[:7]
        q[:3] = position
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(np.asarray(rpy, dtype=float)))
        q[3:7] = quat.coeffs()
        return q, np.zeros(self.ny)

    def flow_in_body(self, q: np.ndarray) -> np.ndarray:
        """The water's velocity in the body frame, R(q)ᵀ v_current [m/s] (see ``set_time``)."""
        return world_to_body(q[3:7], self.flow)

    def set_time(self, t: float) -> None:
        """Sample time-dependent inputs (the current) for the interval starting at t [s]."""
        self.flow = self.vehicle.current_at(t)

    def relative_twist(self, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Body twist relative to the water (the current only moves the linear part)."""
        rel = nu.copy()
        rel[:3] -= self.flow_in_body(q)
        return rel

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
        rel = self.relative_twist(q, nu)  # drag and propellers see the water's flow
        va = p.G @ rel
        thrust = p.thrust(s, va, volt)
        load = p.load_torque(s, va)
        tau = self.tau
        wrench = p.Bt @ np.concatenate((thrust, p.dir * load))
        if p.has_table:  # a table's reaction torque, about each axis
            wrench = wrench + p.Bt[:, n:] @ p.table_torque(volt)
        for force in self.forces:
            wrench = wrench + force.wrench(rel, up, t)
        if self.surface is not None:
            lost = self.surface.wrench(q[2], up)
            if lost is not None:
                wrench = wrench + lost
        if self.seabed is not None:
            contact = self.seabed.contact(q[2], up, nu)
            if contact is not None:
                wrench = wrench + contact[0]
        if self.fossen is not None:
            wrench = wrench + self.fossen.wrench(rel, self.flow_in_body(q))
        if self.lumped is not None:  # the multibody's gravity, folded like buoyancy
            wrench = wrench + self.gravity @ up
        tau[:6] = wrench
        tau[6:] = p.dir * (p.k * cur - p.d * s + load)
        out = np.empty(self.ny)
        out[:nv] = self.accelerations(q, v, tau)
        out[nv : nv + n] = (volt - p.R * cur - p.k * s) * p.inv_L
        out[nv + n :] = (p.target(u) - volt) / p.lag
        return out

    def accelerations(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """v̇ for generalised forces tau (gravity included by ABA; lumped: already in tau)."""
        if self.lumped is not None:
            p = self.momentum @ v
            px, py, pz, ax, ay, az = p.tolist()
            vx, vy, vz, wx, wy, wz = v[:6].tolist()
            bias = (  # ν ×* p = [ω × p_1 ; ω × p_2 + v × p_1]
                wy * pz - wz * py,
                wz * px - wx * pz,
                wx * py - wy * px,
                wy * az - wz * ay + vy * pz - vz * py,
                wz * ax - wx * az + vz * px - vx * pz,
                wx * ay - wy * ax + vx * py - vy * px,
            )
            rhs = tau.copy()
            rhs[:6] -= bias
            return self.inverse_mass @ rhs
        acc = self.pin.aba(self.model, self.data, q, v, tau)
        return acc if self.mass_map is None else self.mass_map(acc)

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The configuration q ⊕ dq: SE(3) exponential for the root, plain rotor angles."""
        if self.lumped is None:
            return self.pin.integrate(self.model, q, dq)
        out = np.empty(self.nq)
        out[:7] = self.pin.integrate(self.model, q[:7], dq[:6])
        out[7:] = q[7:] + dq[6:]
        return out

    def body_jacobian_at(self, q: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """∂ν̇/∂ν of the damping at this state.

        The constant part, plus Fossen's quadratic damping and the sea floor's damper and
        friction where they act.
        """
        quadratic = self.fossen is not None and self.fossen.has_quadratic
        contact = None
        if self.seabed is not None:
            contact = self.seabed.contact(float(q[2]), self.up_in_body(q), nu)
        if not quadratic and contact is None:
            return self.body_jacobian
        jacobian = -sum((f.damping for f in self.forces), np.zeros((6, 6)))
        if quadratic:
            assert self.fossen is not None
            jacobian = jacobian + self.fossen.quadratic_jacobian(self.relative_twist(q, nu))
        if contact is not None:
            jacobian = jacobian - contact[1]
        return np.linalg.solve(self.body_mass, jacobian)

    def varying_jacobian(self, q: np.ndarray) -> bool:
        """Whether ``body_jacobian_at`` differs from the constant ``body_jacobian`` here."""
        if self.fossen is not None and self.fossen.has_quadratic:
            return True
        seabed = self.seabed
        return seabed is not None and seabed.touching(float(q[2]), self.up_in_body(q))

    # --- outputs --------------------------------------------------------------------------
    def thruster_outputs(self, q: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
        """Rotor speed ω [rad/s], thrust [N], motor and supply current [A], voltage [V]."""
        p = self.prop
        nv, n = self.nv, self.n
        s = p.dir * y[6:nv]
        va = p.G @ self.relative_twist(q, y[:6])
        volt = y[nv + n :]
        return {
            "speed": y[6:nv].copy(),
            "thrust": p.thrust(s, va, volt),
            "current": y[nv : nv + n].copy(),
            "supply_current": p.supply_current(volt, y[nv : nv + n]),
            "voltage": volt.copy(),
        }
