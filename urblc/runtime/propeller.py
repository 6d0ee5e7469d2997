"""The propeller model of paper section 2.3, per thruster, vectorised over thrusters.

State per thruster: rotor joint speed ω (in Pinocchio's v), motor current i and the lagged
supply voltage V. With s = direction · ω (see ``urblc.compile.thrusters``):

    dV/dt = (esc_voltage(u) − V) / T                     command lag (the ESC's target)
    L di/dt = V − R i − k s                              motor EMF
    rotor joint torque = direction · (k i − d s + τ_load)   motor + damper + water on rotor
    F = ρ(s) k_m |s| (k_r s − v_a)                       thrust on the housing, along n
    τ_load = −ρ(s) k_m v_a (k_r s − v_a) / η − k_loss s − k_q s|s|   water on the rotor

ρ(s) = 1 for s ≥ 0, the reverse factor for s < 0. The water's torque on the rotor is
external: besides the rotor joint it appears in the root's generalised torque (as τ_load n),
which is how the propeller's reaction reaches the vehicle. The motor torque is internal
between housing and rotor. A table thruster's thrust is its table at V/V_s, with no motor
or rotor dynamics (its 1/L is 0 here, so its current stays 0; k, d, k_loss, k_q are 0).
"""

from __future__ import annotations

import numpy as np

from urblc.compile.hydro import skew
from urblc.compile.thrusters import ThrusterParams, esc_voltage, table_thrust


class PropellerModel:
    """Thrusters of one vehicle: forces from state, and the stiff block of the Jacobian."""

    name = "propeller"

    def __init__(self, params: ThrusterParams, axes: np.ndarray, positions: np.ndarray) -> None:
        p = params
        self.params = p
        self.n = len(p.direction)
        self.dir = p.direction.astype(float)
        self.k = p.constant
        self.R = p.resistance
        self.L = p.inductance
        self.J = p.inertia
        self.d = p.damping
        self.km = p.k_m
        self.kr = p.k_r
        self.kloss = p.k_loss
        self.kq = p.k_q
        self.reverse = p.reverse
        self.km_eta = p.k_m / p.efficiency
        self.vsup = p.voltage
        self.lag = p.lag
        self.table = p.is_table
        self.has_table = bool(self.table.any())
        self.has_reverse = bool(np.any(p.reverse != 1.0))
        self.has_kq = bool(np.any(p.k_q != 0.0))
        self.symmetric = p.symmetric.astype(bool)
        self.has_symmetric = bool(self.symmetric.any())
        self.inv_L = np.where(self.table, 0.0, 1.0 / p.inductance)  # no motor on a table
        # v_a = G ν: velocity of each rotor centre along its axis (ν = body twist)
        rows = [np.r_[n, np.cross(r, n)] for n, r in zip(axes, positions, strict=True)]
        self.G = np.array(rows).reshape(self.n, 6)
        # root wrench = Bt @ [F; direction·τ_load]: thrust at the rotor, load couple along n
        self.Bt = np.zeros((6, 2 * self.n))
        for j, (n, r) in enumerate(zip(axes, positions, strict=True)):
            self.Bt[:3, j] = n
            self.Bt[3:, j] = skew(r) @ n
            self.Bt[3:, self.n + j] = n

    def target(self, u: np.ndarray) -> np.ndarray:
        """The lag's voltage target for commands u [V] (the ESC map, one for all paths)."""
        return esc_voltage(self.params, u)

    def rho(self, s: np.ndarray) -> np.ndarray:
        """Thrust-coefficient factor: 1 ahead, the reverse factor astern [1]."""
        if not self.has_reverse:
            return np.ones_like(s)
        return np.where(s < 0, self.reverse, 1.0)

    def eta_factor(self, s: np.ndarray, va: np.ndarray) -> np.ndarray:
        """ρ(s) σ of the η power term: σ = sign(v_a) for a symmetric one, 1 for URBL's."""
        if not self.has_symmetric:
            return self.rho(s)
        return self.rho(s) * np.where(self.symmetric, np.sign(va), 1.0)

    def thrust(self, s: np.ndarray, va: np.ndarray, volt: np.ndarray) -> np.ndarray:
        """Thrust along each axis [N] (eq. 8; a table thruster: its table at V/V_s)."""
        out = self.rho(s) * self.km * np.abs(s) * (self.kr * s - va)
        if self.has_table:
            out = out + table_thrust(self.params, volt / self.vsup)[0]
        return out

    def table_torque(self, volt: np.ndarray) -> np.ndarray:
        """Reaction torque of the table thrusters on the vehicle about n [N·m] (0 others)."""
        return table_thrust(self.params, volt / self.vsup)[1]

    def load_torque(self, s: np.ndarray, va: np.ndarray) -> np.ndarray:
        """Water torque on each rotor, in s coordinates [N·m] (eq. 10, + k_q s|s|)."""
        return (
            -self.eta_factor(s, va) * self.km_eta * va * (self.kr * s - va)
            - self.kloss * s
            - self.kq * s * np.abs(s)
        )

    def supply_current(self, volt: np.ndarray, current: np.ndarray) -> np.ndarray:
        """The battery's current through an ideal ESC, (V/V_s)·i [A]."""
        return volt / self.vsup * current

    def speed_coefficient(self, s: np.ndarray, va: np.ndarray) -> np.ndarray:
        """−∂(net rotor torque)/∂s [N·m·s/rad]: damper, losses, k_q and the v_a term."""
        return (
            self.d
            + self.kloss
            + 2.0 * self.kq * np.abs(s)
            + self.eta_factor(s, va) * self.km_eta * self.kr * va
        )
