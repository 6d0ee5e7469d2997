"""Thruster geometry, the ESC map, steady-state bollard curves and the allocation (2.3, 3.3).

Signs: each thruster has a thrust axis n (positive command pushes along +n) and a
handedness ``direction`` (b_dir). With s = direction · ω (ω the rotor joint speed about n),
the motor and propeller equations are the same for both handednesses:

    V_target = esc_voltage(u)                                   ESC: dead band δ, gain g
    L di/dt = V − R i − k s
    J ds/dt = k i − d s + τ_load(s, v_a)
    F = ρ(s) k_m |s| (k_r s − v_a)                              (eq. 8)
    τ_load = −ρ(s) σ k_m v_a (k_r s − v_a) / η − k_loss s − k_q s|s|   (eq. 10 + ω|ω|)

ρ(s) is 1 for s ≥ 0 and the ``reverse`` factor for s < 0 (a propeller pushes less astern);
σ is 1 (the paper's and URBL's eq. 10) or sign(v_a) (``advance_torque: symmetric``): eq.
9's power balance τ s η = F v_a for thrust along the motion in both directions, and one
stable windmilling speed s = v_a / k_r either way; URBL's form instead lets the water drive
a rotor that pushes astern while the vehicle moves astern.
With k_q = 0, ρ = 1, δ = 0 and g = 1 this is exactly the paper's model. v_a is the
housing's velocity through the water along n. The load torque acts on the rotor from the
water; its reaction reaches the vehicle through the motor, so at steady bollard the vehicle
feels −direction · (k_loss s + k_q s|s|) about n (the propeller's reaction torque).

A *table* thruster (``ThrusterParams.tables``) has no motor or rotor dynamics: its thrust
is the table interpolated at the lagged command V/V_supply (rotor speed and current stay 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ThrusterTable:
    """Steady thrust (and optionally reaction torque) against command, from data."""

    command: np.ndarray  # [1] u ∈ [−1, 1], strictly increasing
    thrust: np.ndarray  # [N] along the thrust axis
    torque: np.ndarray  # [N·m] on the vehicle about the thrust axis (zeros: none)


@dataclass(frozen=True)
class ThrusterParams:
    """Per-thruster constants as arrays of length n (SI units, see the overlay schema).

    ``tables`` is empty (all propeller thrusters) or holds, per thruster, its
    ``ThrusterTable`` (table model) or None (propeller model). A table thruster's motor and
    propeller constants are inert: k = k_m = k_loss = k_q = d = R = 0.
    """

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
    k_q: np.ndarray
    reverse: np.ndarray
    dead_band: np.ndarray
    gain: np.ndarray
    symmetric: np.ndarray  # 1: η term × sign(v_a) (advance_torque: symmetric); 0: URBL's
    tables: tuple[ThrusterTable | None, ...] = field(default=())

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
        "k_q",
        "reverse",
        "dead_band",
        "gain",
        "symmetric",
    )

    @property
    def is_table(self) -> np.ndarray:
        """Boolean mask of the table thrusters."""
        n = len(self.direction)
        return np.array([bool(self.tables) and self.tables[j] is not None for j in range(n)])


def esc_voltage(params: ThrusterParams, u: np.ndarray) -> np.ndarray:
    """The ESC's voltage target for commands u ∈ [−1, 1] [V].

    V_target = V_s · g · sign(u) · max(0, |u| − δ) / (1 − δ): zero inside the dead band δ,
    linear outside it, g · V_s at full command. The only command → voltage map: the plain
    derivative, the integrator and the steady curves all use it. With δ = 0 and g = 1 it is
    the paper's u · V_s, bit for bit.
    """
    u = np.asarray(u, dtype=float)
    band = params.dead_band
    if not np.any(band):
        return u * (params.gain * params.voltage)
    duty = np.sign(u) * np.maximum(0.0, np.abs(u) - band) / (1.0 - band)
    return duty * (params.gain * params.voltage)


def table_thrust(params: ThrusterParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Thrust [N] and reaction torque [N·m] of the table thrusters at lagged commands x.

    x = V / V_supply per thruster (last axis); propeller thrusters get 0 here.
    """
    x = np.asarray(x, dtype=float)
    thrust = np.zeros_like(x)
    torque = np.zeros_like(x)
    for j, table in enumerate(params.tables):
        if table is not None:
            thrust[..., j] = np.interp(x[..., j], table.command, table.thrust)
            torque[..., j] = np.interp(x[..., j], table.command, table.torque)
    return thrust, torque


def rotor_speed_at_bollard(params: ThrusterParams, volt: np.ndarray) -> np.ndarray:
    """Steady s [rad/s] at zero axial speed for motor voltages ``volt`` [V].

    R i + k s = V and k i = c s + k_q s|s| (c = d + k_loss) give
    (k_q R/k) s|s| + (R c/k + k) s = V, solved in the cancellation-free form
    s = 2 V k / (R c + k² + √((R c + k²)² + 4 k_q R k |V|)), which for k_q = 0 is the
    paper's V k / (R c + k²) exactly.
    """
    c = params.damping + params.k_loss
    b = params.resistance * c + params.constant**2
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(
            b * b + 4.0 * params.k_q * params.resistance * params.constant * np.abs(volt)
        )
        s = 2.0 * volt * params.constant / (b + root)
    return np.where(params.is_table, 0.0, s)


def steady_bollard(params: ThrusterParams, u: np.ndarray) -> dict[str, np.ndarray]:
    """Steady state at zero axial speed for commands u (broadcast over thrusters).

    Keys: ``speed`` s [rad/s], ``current`` motor current [A], ``supply_current`` the
    battery's current (V/V_s)·i [A] (an ideal ESC), ``voltage`` the motor voltage [V],
    ``thrust`` [N] and ``reaction_torque`` on the vehicle about n [N·m].
    """
    volt = esc_voltage(params, u)
    s = rotor_speed_at_bollard(params, volt)
    table = params.is_table
    c = params.damping + params.k_loss
    spin = params.k_q * s * np.abs(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        current = np.where(table, 0.0, (c * s + spin) / params.constant)
    supply_current = volt / params.voltage * current
    rho = np.where(s < 0, params.reverse, 1.0)
    thrust = rho * params.k_m * np.abs(s) * params.k_r * s
    torque = -params.direction * (params.k_loss * s + spin)  # on the vehicle, about n
    if table.any():
        f, t = table_thrust(params, np.broadcast_to(volt / params.voltage, thrust.shape))
        thrust = np.where(table, f, thrust)
        torque = np.where(table, t, torque)
    return {
        "speed": s,
        "current": current,
        "supply_current": supply_current,
        "voltage": volt,
        "thrust": thrust,
        "reaction_torque": torque,
    }


def command_for_thrust(params: ThrusterParams, thrust: np.ndarray) -> np.ndarray:
    """The command u giving steady bollard ``thrust`` [N]: the steady equations inverted.

    s from F = ρ k_m k_r s|s|, the motor voltage from V = R i + k s with
    k i = c s + k_q s|s|, then u from the ESC map (clipped to [−1, 1]). Exact for the
    propeller model; table thrusters get 0 here (``Allocation.thrust_to_command`` reads
    their tables).
    """
    f = np.asarray(thrust, dtype=float)
    rho = np.where(f < 0, params.reverse, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.sign(f) * np.sqrt(np.abs(f) / (rho * params.k_m * params.k_r))
        current = ((params.damping + params.k_loss) * s + params.k_q * s * np.abs(s)) / (
            params.constant
        )
        duty = (params.resistance * current + params.constant * s) / (params.gain * params.voltage)
    band = params.dead_band
    u = np.where(duty != 0, np.sign(duty) * (band + np.abs(duty) * (1.0 - band)), 0.0)
    u = np.where(params.is_table | ~np.isfinite(u), 0.0, u)
    return np.clip(u, -1.0, 1.0)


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
    params: ThrusterParams | None = None  # the steady equations, inverted exactly

    def thrust_to_command(self, thrust: np.ndarray) -> np.ndarray:
        """Command u per thruster giving ``thrust`` [N] at steady bollard.

        Propeller thrusters: the steady equations inverted (``command_for_thrust``). Table
        thrusters: their monotone curve, see ``_curve_command``.
        """
        wanted = np.atleast_1d(np.asarray(thrust, dtype=float))
        if self.params is None:
            return self._curve_command(wanted)
        exact = command_for_thrust(self.params, wanted)
        table = self.params.is_table
        if not table.any():
            return exact
        return np.where(table, self._curve_command(wanted), exact)

    def _curve_command(self, thrust: np.ndarray) -> np.ndarray:
        """Command u per thruster giving ``thrust`` [N] on the steady bollard curve.

        Interpolated in sign(F)·√|F|, in which a propeller's F ∝ u|u| is a straight line
        (exact for the paper's model, smooth for others). Zero thrust is u = 0; a forward
        (reverse) thrust is looked up on the curve from the dead band's edge on, so a small
        thrust is not lost inside the dead band.
        """
        root = np.sign(self.curve_thrust) * np.sqrt(np.abs(self.curve_thrust))
        wanted = np.atleast_1d(thrust)
        out = np.zeros(len(wanted))
        for j, f in enumerate(wanted):
            col = np.maximum.accumulate(root[:, j])  # monotone, whatever a data table does
            if f > 0 and col[-1] > 0:
                first = max(int(np.argmax(col > 0)) - 1, 0)
                out[j] = np.interp(np.sqrt(f), col[first:], self.curve_u[first:])
            elif f < 0 and col[0] < 0:
                last = int(np.flatnonzero(col < 0)[-1]) + 2
                out[j] = np.interp(-np.sqrt(-f), col[:last], self.curve_u[:last])
        return out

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


RANK_TOL = 1e-6  # singular values below RANK_TOL·σ_max count as zero (rank, condition)
# Directions of the wrench space that B makes with less than WEAK·σ_max are left out of the
# inverse B⁺: a demand there would spend the whole thrust budget on a fraction of a newton-
# metre. On the standard BlueROV2 that is pitch (σ/σ_max = 1/87), made only by the
# propellers' reaction torques and the 6 mm between the thrust plane and the CG; ArduSub's
# mixer has no pitch on this frame either. Units: N and N·m, i.e. a 1 N force direction
# against a lever of WEAK·√2 m ≈ 7 cm.
WEAK = 0.05
REACHABLE_MIN = 0.5  # an axis of which B can make less than this fraction is not controlled


def allocation(
    params: ThrusterParams, axes: np.ndarray, positions: np.ndarray, cg: np.ndarray
) -> Allocation:
    """Build B (section 3.3 / Figure 12) with thrust in newtons as the input."""
    n = len(params.direction)
    # the curve's commands: a regular grid plus each dead band's edges and table points,
    # so that the piecewise-linear curve has the exact corners
    extra = [params.dead_band, -params.dead_band]
    extra += [t.command for t in params.tables if t is not None]
    curve_u = np.unique(np.clip(np.concatenate([np.linspace(-1.0, 1.0, 201), *extra]), -1, 1))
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
    # which axes B controls: those it makes at least REACHABLE_MIN of, weak directions left
    # out; the inverse then solves the controlled rows exactly (least squares if coupled)
    weak_inverse = np.linalg.pinv(B, rcond=WEAK)
    reachable = np.clip(np.diag(B @ weak_inverse), 0.0, 1.0)
    controlled = reachable >= REACHABLE_MIN
    inverse = np.zeros((n, 6))
    if controlled.any():
        inverse[:, controlled] = np.linalg.pinv(B[controlled], rcond=RANK_TOL)
    thrust_max = curve.max(axis=0)
    thrust_min = curve.min(axis=0)
    wrench_max = np.zeros(6)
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
        B,
        inverse,
        rank,
        condition,
        wrench_max,
        reachable,
        thrust_max,
        thrust_min,
        curve_u,
        curve,
        params,
    )


def one_thruster(params: ThrusterParams, j: int) -> ThrusterParams:
    """Thruster j's constants alone (arrays of length 1)."""
    from dataclasses import replace

    arrays = {name: getattr(params, name)[j : j + 1].copy() for name in ThrusterParams.FIELDS}
    tables = (params.tables[j],) if params.tables and params.tables[j] is not None else ()
    return replace(params, **arrays, tables=tables)


def bollard_curve(
    params: ThrusterParams, j: int, voltage: float, pwm: np.ndarray
) -> dict[str, np.ndarray]:
    """Steady bollard state of thruster j on a ``voltage`` [V] supply against PWM [µs].

    u = (PWM − 1500) / 400 (ArduSub), clipped to [−1, 1]; keys as ``steady_bollard``'s plus
    ``pwm`` [µs], ``command`` [1] and ``rpm`` [1/min] (rotor speed magnitude).
    """
    from dataclasses import replace

    one = one_thruster(params, j)
    one = replace(one, voltage=np.array([float(voltage)]))
    pwm = np.asarray(pwm, dtype=float)
    u = np.clip((pwm - 1500.0) / 400.0, -1.0, 1.0)
    state = steady_bollard(one, u)
    state = {key: np.broadcast_to(value, u.shape).copy() for key, value in state.items()}
    state["pwm"] = pwm
    state["command"] = u
    state["rpm"] = np.abs(state["speed"]) * 60.0 / (2.0 * np.pi)
    return state
