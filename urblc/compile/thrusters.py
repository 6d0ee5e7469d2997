"""Thruster geometry, steady-state bollard curves and the thrust allocation (paper 2.3, 3.3).

Signs: each thruster has a thrust axis n (positive command pushes along +n) and a
handedness ``direction`` (b_dir). With s = direction · ω (ω the rotor joint speed about n),
the motor and propeller equations are the same for both handednesses:

    L di/dt = V − R i − k s
    J ds/dt = k i − d s + τ_load(s, v_a)
    F = k_m |s| (k_r s − v_a)                                   (eq. 8)
    τ_load = −k_m v_a (k_r s − v_a) / η − k_loss s              (eq. 10, efficiency as in URBL)

v_a is the housing's velocity through the water along n. The load torque acts on the rotor
from the water; its reaction reaches the vehicle through the motor, so at steady state the
vehicle feels −direction · k_loss s about n (the propeller's reaction torque).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ThrusterParams:
    """Per-thruster constants as arrays of length n (SI units, see the overlay schema)."""

    resistance: np.ndarray
    inductance: np.ndarray
    constant: np.ndarray
    k_m: np.ndarray
    k_r: np.ndarray
    k_loss: np.ndarray
    efficiency: np.ndarray
    inertia: np.ndarray
    damping: np.ndarray
    voltage: np.ndarray
    lag: np.ndarray
    direction: np.ndarray

    FIELDS = (
        "resistance",
        "inductance",
        "constant",
        "k_m",
        "k_r",
        "k_loss",
        "efficiency",
        "inertia",
        "damping",
        "voltage",
        "lag",
        "direction",
    )


def steady_bollard(params: ThrusterParams, u: np.ndarray) -> dict[str, np.ndarray]:
    """Steady state at zero axial speed for commands u (broadcast over thrusters).

    With v_a = 0 the motor/rotor equations are linear: R i + k s = V and k i = (d + k_loss) s.
    """
    c = params.damping + params.k_loss
    volt = u * params.voltage
    s = volt * params.constant / (params.resistance * c + params.constant**2)
    current = c * s / params.constant
    thrust = params.k_m * np.abs(s) * params.k_r * s
    torque = -params.direction * params.k_loss * s  # on the vehicle, about n
    return {"speed": s, "current": current, "thrust": thrust, "reaction_torque": torque}


@dataclass(frozen=True)
class Allocation:
    """Thrust allocation at the vehicle's centre of gravity, body axes.

    ``matrix`` B (6×n) maps thrusts [N] to the wrench [N; N·m] they produce (rated-point
    reaction torques included); ``inverse`` is its pseudo-inverse (least squares where B is
    rank-deficient); ``wrench_max`` the wrench per axis that a demand of 1 stands for: the
    largest that B⁺ maps inside the thrust limits (0 where B makes less than REACHABLE_MIN
    of a pure demand on that axis, which is then not controlled);
    ``reachable`` the fraction of a pure-axis demand that B can produce (diagonal of the
    projector B B⁺: 1 = independent axis, < 1 = coupled to others); ``curve_u``/
    ``curve_thrust`` the steady bollard thrust against command, used to turn thrust into u.
    """

    matrix: np.ndarray
    inverse: np.ndarray
    rank: int
    condition: float
    wrench_max: np.ndarray
    reachable: np.ndarray
    thrust_max: np.ndarray  # [N] largest forward thrust per thruster
    thrust_min: np.ndarray  # [N] largest reverse thrust per thruster (negative)
    curve_u: np.ndarray
    curve_thrust: np.ndarray  # [len(curve_u), n]

    def thrust_to_command(self, thrust: np.ndarray) -> np.ndarray:
        """Command u per thruster giving ``thrust`` [N] at steady bollard (monotone curve).

        Interpolated in sign(F)·√|F|, in which a propeller's F ∝ u|u| is a straight line
        (exact for the paper's model, smooth for others).
        """
        root = np.sign(self.curve_thrust) * np.sqrt(np.abs(self.curve_thrust))
        wanted = np.atleast_1d(thrust)
        return np.array(
            [
                np.interp(np.sign(f) * np.sqrt(abs(f)), root[:, j], self.curve_u)
                for j, f in enumerate(wanted)
            ]
        )

    def demand_to_command(self, demand: np.ndarray) -> np.ndarray:
        """Normalised 6-DOF demand -> commands u, saturated keeping the wrench direction."""
        thrust = self.inverse @ (self.wrench_max * demand)
        # round-off of B⁺ (~1e-16 N) must not become a command (√ of it would be ~1e-8)
        thrust[np.abs(thrust) < 1e-9 * max(1.0, float(self.thrust_max.max(initial=0.0)))] = 0.0
        scale = 1.0
        for j, f in enumerate(thrust):
            limit = self.thrust_max[j] if f > 0 else -self.thrust_min[j]
            if limit > 0:
                scale = max(scale, abs(f) / limit)
        return self.thrust_to_command(thrust / scale)


RANK_TOL = 1e-6  # singular values below RANK_TOL·σ_max count as zero (rank, inverse)
REACHABLE_MIN = 0.5  # an axis of which B can make less than this fraction is not controlled


def allocation(
    params: ThrusterParams, axes: np.ndarray, positions: np.ndarray, cg: np.ndarray
) -> Allocation:
    """Build B (section 3.3 / Figure 12) with thrust in newtons as the input."""
    n = len(params.direction)
    curve_u = np.linspace(-1.0, 1.0, 201)
    curve = np.array([steady_bollard(params, np.full(n, u))["thrust"] for u in curve_u])
    rated = steady_bollard(params, np.ones(n))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(rated["thrust"] != 0, rated["reaction_torque"] / rated["thrust"], 0.0)
    B = np.zeros((6, n))
    for j in range(n):
        d = axes[j]
        B[:3, j] = d
        B[3:, j] = np.cross(positions[j] - cg, d) + ratio[j] * d
    if n == 0:
        return Allocation(
            B,
            B.T,
            0,
            float("inf"),
            np.zeros(6),
            np.zeros(6),
            np.zeros(0),
            np.zeros(0),
            curve_u,
            curve,
        )
    sv = np.linalg.svd(B, compute_uv=False)
    rank = int(np.sum(sv > RANK_TOL * sv[0])) if sv[0] > 0 else 0
    condition = (
        float(sv[0] / sv[-1]) if len(sv) == 6 and sv[-1] > RANK_TOL * sv[0] else float("inf")
    )
    inverse = np.linalg.pinv(B, rcond=RANK_TOL)
    thrust_max = curve.max(axis=0)
    thrust_min = curve.min(axis=0)
    wrench_max = np.zeros(6)
    reachable = np.clip(np.diag(B @ inverse), 0.0, 1.0)
    for axis in range(6):
        if reachable[axis] < REACHABLE_MIN:
            continue  # e.g. pitch on a BlueROV2: any thrust for it is mostly surge
        e = np.zeros(6)
        e[axis] = 1.0
        f = inverse @ e  # least squares: the nearest wrench B can make
        use = [
            abs(fj) / (thrust_max[j] if fj > 0 else -thrust_min[j])
            for j, fj in enumerate(f)
            if abs(fj) > 1e-12
        ]
        if use and max(use) > 1e-9:
            wrench_max[axis] = 1.0 / max(use)
    return Allocation(
        B, inverse, rank, condition, wrench_max, reachable, thrust_max, thrust_min, curve_u, curve
    )
