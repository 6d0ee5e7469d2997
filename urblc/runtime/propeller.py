"""The propeller model of paper section 2.3, per thruster, vectorised over thrusters.

State per thruster: rotor joint speed ω (in Pinocchio's v), motor current i and the lagged
supply voltage V. With s = direction · ω (see ``urblc.compile.thrusters``):

    dV/dt = (u · V_supply − V) / T                       command lag
    L di/dt = V − R i − k s                              motor EMF
    rotor joint torque = direction · (k i − d s + τ_load)   motor + damper + water on rotor
    F = k_m |s| (k_r s − v_a)                            thrust on the housing, along n
    τ_load = −k_m v_a (k_r s − v_a) / η − k_loss s       water on the rotor alone

The water's torque on the rotor is external: besides the rotor joint it appears in the
root's generalised torque (as τ_load n), which is how the propeller's reaction reaches the
vehicle. The motor torque is internal between housing and rotor.
"""

from __future__ import annotations

import numpy as np

from urblc.compile.hydro import skew
from urblc.compile.thrusters import ThrusterParams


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
        self.km_eta = p.k_m / p.efficiency
        self.vsup = p.voltage
        self.lag = p.lag
        # v_a = G ν: velocity of each rotor centre along its axis (ν = body twist)
        rows = [np.r_[n, np.cross(r, n)] for n, r in zip(axes, positions, strict=True)]
        self.G = np.array(rows).reshape(self.n, 6)
        # root wrench = Bt @ [F; direction·τ_load]: thrust at the rotor, load couple along n
        self.Bt = np.zeros((6, 2 * self.n))
        for j, (n, r) in enumerate(zip(axes, positions, strict=True)):
            self.Bt[:3, j] = n
            self.Bt[3:, j] = skew(r) @ n
            self.Bt[3:, self.n + j] = n

    def thrust(self, s: np.ndarray, va: np.ndarray) -> np.ndarray:
        """Thrust along each axis [N] (eq. 8)."""
        return self.km * np.abs(s) * (self.kr * s - va)

    def load_torque(self, s: np.ndarray, va: np.ndarray) -> np.ndarray:
        """Water torque on each rotor, in s coordinates [N·m] (eq. 10 as URBL implements it)."""
        return -self.km_eta * va * (self.kr * s - va) - self.kloss * s

    def speed_coefficient(self, va: np.ndarray) -> np.ndarray:
        """−∂(net rotor torque)/∂s [N·m·s/rad]: rotor damper, losses and the v_a term."""
        return self.d + self.kloss + self.km_eta * self.kr * va
