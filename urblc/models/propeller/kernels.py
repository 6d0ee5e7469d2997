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

S_BLEND = 10.0  # [rad/s] half-width of the η term's reverse-factor blend (~3 % of a T200's top)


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
    eta_sq: np.ndarray  # η²: the η power term's κ where the water drives the rotor
    vsup: np.ndarray  # supply voltage [V]
    lag: np.ndarray  # command lag [s]
    table: np.ndarray  # bool: table thrusters
    has_table: bool
    has_reverse: bool
    has_kq: bool
    symmetric: np.ndarray  # bool: symmetric η term
    has_symmetric: bool
    all_symmetric: bool
    inv_L: np.ndarray  # 1/L, 0 for a table thruster (no motor)
    G: np.ndarray  # n×6: v_a = G ν, each rotor centre's velocity along its axis
    Bt: np.ndarray  # 6×2n: root wrench = Bt @ [F; direction·τ_load]


def propeller(params: ThrusterParams, axes: np.ndarray, positions: np.ndarray) -> Propeller:
    """The arrays of thrusters with constants ``params`` along ``axes`` at ``positions``."""
    p = params
    n_thrusters = len(p.direction)
    table = p.is_table
    symmetric = p.symmetric.astype(bool)
    # v_a = G ν: velocity of each rotor centre along its axis (ν = body twist): [n, r × n]
    axes = np.asarray(axes, dtype=float).reshape(n_thrusters, 3)
    positions = np.asarray(positions, dtype=float).reshape(n_thrusters, 3)
    G = np.hstack((axes, np.cross(positions, axes).reshape(n_thrusters, 3)))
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
        eta_sq=p.efficiency * p.efficiency,
        vsup=p.voltage,
        lag=p.lag,
        table=table,
        has_table=bool(table.any()),
        has_reverse=bool(np.any(p.reverse != 1.0)),
        has_kq=bool(np.any(p.k_q != 0.0)),
        symmetric=symmetric,
        has_symmetric=bool(symmetric.any()),
        all_symmetric=bool(symmetric.all()),
        inv_L=np.where(table, 0.0, 1.0 / p.inductance),  # no motor on a table
        G=G,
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


def eta_factor(p: Propeller, s: np.ndarray, va: np.ndarray, slip: np.ndarray) -> np.ndarray:
    """ρ(s) σ κ of the η power term (``slip`` = k_r s − v_a).

    URBL's form (the paper's eq. 10): σ = κ = 1, ρ(s). The symmetric form, eq. 9's power
    balance in all four quadrants, with ρ blended through s = 0 (``blended_rho``):
    σ = sign(v_a); κ = 1 where the propeller pushes the vehicle, and
    κ = η² where its thrust opposes the flow (slip · v_a < 0): a rotor the water drives
    gains η times the power the vehicle loses (not 1/η times it), one braking against the
    flow takes η times it. κ switches only where the term is zero (slip = 0), so the load
    stays continuous, and no state of rotor and inflow gains energy (tested).
    """
    if not p.has_symmetric:
        return rho(p, s)
    out = np.where(slip * va < 0.0, p.eta_sq, 1.0)
    out *= np.sign(va)
    if p.has_reverse:
        out *= blended_rho(p, s)
    return out if p.all_symmetric else np.where(p.symmetric, out, rho(p, s))


def blended_rho(p: Propeller, s: np.ndarray) -> np.ndarray:
    """The reverse factor of the symmetric η term: ρ(s), blended linearly over |s| < S_BLEND.

    The η term does not vanish at s = 0 (a stopped rotor in a flow feels the water's
    torque), so a ρ that jumps there would make the torque jump, and a rotor braking
    through s = 0 could be held at 0 by it (a sliding mode no step size resolves). Thrust
    and power are ∝ |s| and nil there; the blend keeps the load continuous and, while the
    reverse factor is at least η, passive.
    """
    if not p.has_reverse:
        return np.ones_like(s)
    weight = np.minimum(np.maximum(0.5 + s * (0.5 / S_BLEND), 0.0), 1.0)
    weight *= 1.0 - p.reverse
    weight += p.reverse
    return weight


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
        -eta_factor(p, s, va, p.kr * s - va) * p.km_eta * va * (p.kr * s - va)
        - p.kloss * s
        - p.kq * s * np.abs(s)
    )


def supply_current(p: Propeller, volt: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The battery's current through an ideal ESC, (V/V_s)·i [A]."""
    return volt / p.vsup * current
