"""The mechanical and magnetic energy of a vehicle's state, and its rate of change.

For a state (q, y) of ``urblc.runtime.dynamics.System`` (y = [v, motor currents i, lagged
voltages V], v = [body twist ν, rotor speeds ω]):

    E = ½ vᵀ (M + M_A) v  +  ½ Σ L_j i_j²  +  g (m z_G − ρ V z_B)

the kinetic energy of body and rotors (M the rigid mass matrix, constant in body axes;
M_A the force models' added mass on the body block), the energy stored in the motor
windings, and the hydrostatic potential of weight and buoyancy (z_G, z_B the world heights
of the centres of gravity and buoyancy; valid while the vehicle is fully submerged, i.e.
in deep water). Where the supply is at zero, nothing feeds the vehicle: drag, the
propellers, the rotor losses and the motors' resistance may only take energy out, so
dE/dt ≤ 0 (the passivity the thruster model promises, docs/thrusters.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from urblc.runtime.dynamics import System


def mass_matrix(system: System) -> np.ndarray:
    """The (nv × nv) mass matrix of body and rotors, with the added mass on the body block."""
    if system.lumped is not None:
        M = np.array(system.lumped.mass_matrix, dtype=float)
    else:
        pin = system.pin
        M = pin.crba(system.model, system.data, pin.neutral(system.model))
        M = np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle
    M[:6, :6] = system.body_mass  # M_RB + M_A (System keeps the sum)
    return M


def heights(system: System, q: np.ndarray) -> tuple[float, float]:
    """World heights z_G and z_B [m] of the centres of gravity and buoyancy at q."""
    vehicle = system.vehicle
    up = system.up_in_body(q)
    return float(q[2] + up @ vehicle.cg), float(q[2] + up @ vehicle.cb)


def energy_parts(
    system: System, q: np.ndarray, y: np.ndarray, mass: np.ndarray | None = None
) -> tuple[float, float, float]:
    """(kinetic, hydrostatic potential, magnetic) energy [J] of one state.

    ``mass``: ``mass_matrix(system)`` if the caller has it (it is constant).
    """
    vehicle = system.vehicle
    M = mass_matrix(system) if mass is None else mass
    nv, n = system.nv, system.n
    v = y[:nv]
    kinetic = 0.5 * float(v @ M @ v)
    z_g, z_b = heights(system, q)
    potential = vehicle.gravity * (
        vehicle.mass * z_g - vehicle.fluid_density * vehicle.volume * z_b
    )
    current = y[nv : nv + n]
    magnetic = 0.5 * float(np.sum(system.prop.L * current * current))
    return kinetic, potential, magnetic


def energy(system: System, q: np.ndarray, y: np.ndarray, mass: np.ndarray | None = None) -> float:
    """Total energy E [J] of one state (see the module's docstring)."""
    return float(sum(energy_parts(system, q, y, mass)))


def power(
    system: System,
    q: np.ndarray,
    y: np.ndarray,
    mass: np.ndarray | None = None,
    commands: np.ndarray | None = None,
) -> float:
    """dE/dt [W] at (q, y) from the plain derivative ``System.rhs``.

    ``commands`` held (default: all zero, i.e. the supply's target at zero); with the
    lagged voltages at zero too, the vehicle is unpowered and the result must be ≤ 0.
    """
    vehicle = system.vehicle
    M = mass_matrix(system) if mass is None else mass
    nv, n = system.nv, system.n
    u = np.zeros(n) if commands is None else np.asarray(commands, dtype=float)
    dy = system.rhs(q, y, u)
    nu = y[:6]
    up = system.up_in_body(q)
    rate_g = up @ (nu[:3] + np.cross(nu[3:], vehicle.cg))  # dz_G/dt
    rate_b = up @ (nu[:3] + np.cross(nu[3:], vehicle.cb))  # dz_B/dt
    potential = vehicle.gravity * (
        vehicle.mass * rate_g - vehicle.fluid_density * vehicle.volume * rate_b
    )
    magnetic = float(np.sum(system.prop.L * y[nv : nv + n] * dy[nv : nv + n]))
    return float(y[:nv] @ M @ dy[:nv]) + magnetic + potential
