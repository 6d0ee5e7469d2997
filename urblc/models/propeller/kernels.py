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

from typing import NamedTuple

import numpy as np

from urblc.models.propeller.params import ThrusterParams, esc_voltage, table_thrust
from urblc.rotations import skew


class Propeller(NamedTuple):
    """The thrusters of one vehicle as arrays (length n), and the geometry of their forces."""

    params: ThrusterParams  # the constants as compiled (the ESC map and the tables read it)
    n: int
    dir: np.ndarray  # handedness b_dir
    k: np.ndarray  # motor constant [N·m/A]
    R: np.ndarray  # [Ω]
    L: np.ndarray  # [H]
    J: np.ndarray  # rotor inertia [kg·m²]
    d: np.ndarray  # rotor damping [N·m·s/rad]
    km: np.ndarray
    kr: np.ndarray
    kloss: np.ndarray
    kq: np.ndarray
    reverse: np.ndarray
    km_eta: np.ndarray  # k_m / η
    vsup: np.ndarray  # supply voltage [V]
    lag: np.ndarray  # command lag [s]
    table: np.ndarray  # bool: table thrusters
    has_table: bool
    has_reverse: bool
    has_kq: bool
    symmetric: np.ndarray  # bool: symmetric η term
    has_symmetric: bool
    inv_L: np.ndarray  # 1/L, 0 for a table thruster (no motor)
    G: np.ndarray  # n×6: v_a = G ν, each rotor centre's velocity along its axis
    Bt: np.ndarray  # 6×2n: root wrench = Bt @ [F; direction·τ_load]


def propeller(params: ThrusterParams, axes: np.ndarray, positions: np.ndarray) -> Propeller:
    """The arrays of thrusters with constants ``params`` along ``axes`` at ``positions``."""
    p = params
    n_thrusters = len(p.direction)
    table = p.is_table
    symmetric = p.symmetric.astype(bool)
    # v_a = G ν: velocity of each rotor centre along its axis (ν = body twist)
    rows = [np.r_[n, np.cross(r, n)] for n, r in zip(axes, positions, strict=True)]
    # root wrench = Bt @ [F; direction·τ_load]: thrust at the rotor, load couple along n
    Bt = np.zeros((6, 2 * n_thrusters))
    for j, (n, r) in enumerate(zip(axes, positions, strict=True)):
        Bt[:3, j] = n
        Bt[3:, j] = skew(r) @ n
        Bt[3:, n_thrusters + j] = n
    return Propeller(
        params=p,
        n=n_thrusters,
        dir=p.direction.astype(float),
        k=p.constant,
        R=p.resistance,
        L=p.inductance,
        J=p.inertia,
        d=p.damping,
        km=p.k_m,
        kr=p.k_r,
        kloss=p.k_loss,
        kq=p.k_q,
        reverse=p.reverse,
        km_eta=p.k_m / p.efficiency,
        vsup=p.voltage,
        lag=p.lag,
        table=table,
        has_table=bool(table.any()),
        has_reverse=bool(np.any(p.reverse != 1.0)),
        has_kq=bool(np.any(p.k_q != 0.0)),
        symmetric=symmetric,
        has_symmetric=bool(symmetric.any()),
        inv_L=np.where(table, 0.0, 1.0 / p.inductance),  # no motor on a table
        G=np.array(rows).reshape(n_thrusters, 6),
        Bt=Bt,
    )


def target(p: Propeller, u: np.ndarray) -> np.ndarray:
    """The lag's voltage target for commands u [V] (the ESC map, one for all paths)."""
    return esc_voltage(p.params, u)


def rho(p: Propeller, s: np.ndarray) -> np.ndarray:
    """Thrust-coefficient factor: 1 ahead, the reverse factor astern [1]."""
    if not p.has_reverse:
        return np.ones_like(s)
    return np.where(s < 0, p.reverse, 1.0)


def eta_factor(p: Propeller, s: np.ndarray, va: np.ndarray) -> np.ndarray:
    """ρ(s) σ of the η power term: σ = sign(v_a) for a symmetric one, 1 for URBL's."""
    if not p.has_symmetric:
        return rho(p, s)
    return rho(p, s) * np.where(p.symmetric, np.sign(va), 1.0)


def thrust(p: Propeller, s: np.ndarray, va: np.ndarray, volt: np.ndarray) -> np.ndarray:
    """Thrust along each axis [N] (eq. 8; a table thruster: its table at V/V_s)."""
    out = rho(p, s) * p.km * np.abs(s) * (p.kr * s - va)
    if p.has_table:
        out = out + table_thrust(p.params, volt / p.vsup)[0]
    return out


def table_torque(p: Propeller, volt: np.ndarray) -> np.ndarray:
    """Reaction torque of the table thrusters on the vehicle about n [N·m] (0 others)."""
    return table_thrust(p.params, volt / p.vsup)[1]


def load_torque(p: Propeller, s: np.ndarray, va: np.ndarray) -> np.ndarray:
    """Water torque on each rotor, in s coordinates [N·m] (eq. 10, + k_q s|s|)."""
    return (
        -eta_factor(p, s, va) * p.km_eta * va * (p.kr * s - va) - p.kloss * s - p.kq * s * np.abs(s)
    )


def supply_current(p: Propeller, volt: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The battery's current through an ideal ESC, (V/V_s)·i [A]."""
    return volt / p.vsup * current


def speed_coefficient(p: Propeller, s: np.ndarray, va: np.ndarray) -> np.ndarray:
    """−∂(net rotor torque)/∂s [N·m·s/rad]: damper, losses, k_q and the v_a term."""
    return p.d + p.kloss + 2.0 * p.kq * np.abs(s) + eta_factor(p, s, va) * p.km_eta * p.kr * va
