"""The checks of ``urblc validate``: each a small function of a ``Bench`` returning a Section.

Every figure is computed from the vehicle as compiled (its thrusters, masses, damping,
allocation), so the report follows the vehicle wherever its numbers move. What each check
is, its reference and the source of that reference are in docs/validate.md; the same words
are in the records (``urblc.validate.records``) the report prints.

Flights are in deep, still water (``scenarios.deep_water``) from rest, level, at the
vehicle's initial position, with the vehicle's own integrator settings; only the
surfacing check keeps the free surface.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from importlib import resources

import numpy as np

from urblc.compile.summary import righting_moment
from urblc.compile.vehicle import CompiledVehicle
from urblc.models import linear_terms
from urblc.models.fossen import twist_transform
from urblc.models.propeller.params import ThrusterParams, bollard_curve, one_thruster
from urblc.runtime.energy import energy_parts, mass_matrix
from urblc.runtime.simulate import Timing
from urblc.validate.records import Check, Panel, Plot, Section, Series, Status
from urblc.validate.scenarios import (
    Box,
    Run,
    box_vehicle,
    deep_water,
    fine_timing,
    fly,
    log_fit,
    surface_only,
)

FLIGHT = 40.0  # [s] a flight to steady state under a constant demand
WINDOW = 10.0  # [s] steady values are the mean over the flight's last WINDOW seconds
KGF = 9.80665  # [N] per kilogram-force

# check 1
T200_VOLTAGE = 16.0  # [V] the data's supply
T200_RMS_MAX = 0.03  # rms thrust error, fraction of full scale
T200_SOURCE = (
    "Blue Robotics, T200 public performance data, 16 V sheet of "
    "T200-Public-Performance-Data-10-20V-September-2019.xlsx (urblc/data/t200_16V.csv)"
)
# the fields of ThrusterParams that decide the steady bollard curve at a given supply
BOLLARD_FIELDS = (
    "resistance",
    "constant",
    "k_m",
    "k_r",
    "k_loss",
    "k_q",
    "reverse",
    "dead_band",
    "gain",
    "damping",
)

# check 2
TOP_SPEED = 1.5  # [m/s] Blue Robotics' published maximum forward speed of the BlueROV2
TOP_SPEED_BAND = (1.3, 1.7)  # [m/s] pass
TOP_SPEED_SOURCE = (
    "Blue Robotics, BlueROV2 technical specifications (the BlueROV2 product page): maximum "
    "forward speed 1.5 m/s (3 knots), standard 6-thruster configuration"
)
SPEED_AXES = (  # (key, demand axis, twist component, symbol, unit)
    ("surge", 0, 0, "u", "m/s"),
    ("sway", 1, 1, "v", "m/s"),
    ("heave", 2, 2, "w", "m/s"),
    ("yaw", 5, 5, "r", "rad/s"),
)

# check 3
ATTITUDE_LIMIT = 5.0  # [deg] steady |pitch| and |roll| at full speed
CLIMB_TOLERANCE = 0.1  # [m/s] steady climb against the buoyant drift's
ATTITUDE_RUNS = (  # (key, title, demand)
    ("forward", "full forward", (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
    ("reverse", "full reverse", (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
    ("sway_right", "full sway right", (0.0, -1.0, 0.0, 0.0, 0.0, 0.0)),
    ("sway_left", "full sway left", (0.0, 1.0, 0.0, 0.0, 0.0, 0.0)),
)

# check 4
DECAY_ANGLE = 10.0  # [deg] released at rest at this roll (pitch)
DECAY_DURATION = 30.0  # [s]
DECAY_PERIOD_TOLERANCE = 0.15  # measured period against the linear closed form
SIGNIFICANT = 0.005  # an overshoot counts above this fraction of the release angle

# check 5
SURFACING_DURATION = 60.0  # [s]
SURFACING_START = 0.05  # [m] the root this far below the height where all is submerged
WATERLINE_TOLERANCE = 1e-3  # [m]

# check 6
RELEASE_TWIST = (0.5, 0.0, 0.0, 0.0, 0.0, 0.3)  # [m/s, rad/s] surge and yaw
ENERGY_DURATION = 30.0  # [s]

# check 7
CLOSED_FORM_TOLERANCE = 0.005  # relative


TITLES = {  # each check's section title, by its function's name
    "bollard": "T200 bollard thrust at 16 V",
    "top_speed": "Top speed",
    "attitude": "Attitude and climb in full-speed flight",
    "free_decay": "Roll and pitch free decay",
    "surfacing": "Surfacing waterline",
    "energy_balance": "Energy balance of a passive run",
    "single_body": "Single-body closed forms",
}


class Bench:
    """The vehicle under test and the flights several checks share (each flown once)."""

    def __init__(self, vehicle: CompiledVehicle) -> None:
        self.vehicle = vehicle
        self.deep = deep_water(vehicle)
        self._flights: dict[tuple[float, ...], Run] = {}

    def flight(self, demand: tuple[float, ...]) -> Run:
        """FLIGHT seconds in deep water from rest under a constant ``demand``."""
        key = tuple(float(d) for d in demand)
        if key not in self._flights:
            self._flights[key] = fly(self.deep, FLIGHT, demand=np.array(key))
        return self._flights[key]

    @property
    def drift(self) -> Run:
        """The flight at zero demand: the buoyant drift and the equilibrium attitude."""
        return self.flight((0.0,) * 6)


def _pct(x: float) -> str:
    return f"{100.0 * x:+.1f} %"


def _deg(x: float) -> str:
    return f"{math.degrees(x):+.2f}°"


def _relative(x: float) -> str:
    return f"{x:+.1e} relative ({100.0 * x:+.3f} %)"


# --- 1. T200 bollard ---------------------------------------------------------------------


def t200_data() -> dict[str, np.ndarray]:
    """Blue Robotics' 16 V bollard data: PWM [µs], thrust [N], rotor speed [1/min]."""
    path = resources.files("urblc.data") / "t200_16V.csv"
    with path.open(encoding="utf-8") as handle:
        table = np.genfromtxt(handle, delimiter=",", names=True)
    return {"pwm": table["pwm_us"], "thrust": table["force_kgf"] * KGF, "rpm": table["rpm"]}


@functools.cache
def t200_presets() -> dict[str, ThrusterParams]:
    """The bundled T200 presets (``t200*`` of urblc/data/thrusters.yaml) as one thruster each."""
    from urblc.models.propeller.params import thruster_params
    from urblc.models.propeller.schema import Thruster
    from urblc.schema.presets import thruster_presets

    out = {}
    for name, entry in thruster_presets().items():
        if name.startswith("t200"):
            thruster = Thruster(link="preset", axis=(1.0, 0.0, 0.0), direction=1, **entry)
            out[name] = thruster_params([thruster])
    return out


def _same_bollard(a: ThrusterParams, b: ThrusterParams) -> bool:
    """Whether two single thrusters have the same steady bollard curve at any supply."""
    if bool(a.is_table[0]) != bool(b.is_table[0]):
        return False
    if a.is_table[0]:
        ta, tb = a.tables[0], b.tables[0]
        assert ta is not None and tb is not None
        return all(
            x.shape == y.shape and np.allclose(x, y, rtol=1e-9, atol=1e-12)
            for x, y in ((ta.command, tb.command), (ta.thrust, tb.thrust))
        )
    return all(
        np.allclose(getattr(a, f), getattr(b, f), rtol=1e-9, atol=0.0) for f in BOLLARD_FIELDS
    )


def thruster_preset(params: ThrusterParams, j: int) -> str | None:
    """The T200 preset thruster j flies with (supply voltage aside), or None."""
    one = one_thruster(params, j)
    for name, preset in t200_presets().items():
        if _same_bollard(one, preset):
            return name
    return None


def bollard_thrust(params: ThrusterParams, j: int, pwm: np.ndarray) -> np.ndarray:
    """Thruster j's steady bollard thrust [N] at T200_VOLTAGE for each PWM [µs].

    The PWMs are passed as a column (one row each, the thruster on the last axis):
    ``steady_bollard`` interpolates a table thruster along the last axis only, so a flat
    array of PWMs would give the table's thrust at the first PWM alone.
    """
    column = np.asarray(pwm, dtype=float).reshape(-1, 1)
    return bollard_curve(params, j, T200_VOLTAGE, column)["thrust"].ravel()


def bollard(bench: Bench) -> Section:
    """1. The thrusters' bollard curve at 16 V against Blue Robotics' T200 data."""
    vehicle = bench.vehicle
    names = vehicle.thruster_names
    title = TITLES["bollard"]
    what = (
        "The steady bollard thrust against PWM that the vehicle's thruster model gives at a "
        "16 V supply (its own steady equations, as `urblc thruster-curve`), against the "
        "thrust Blue Robotics measured on a T200."
    )
    data = t200_data()
    setup = (
        f"Solved at {T200_VOLTAGE:g} V (the data's supply, whatever the vehicle's battery) for "
        "each PWM of the data sheet, u = (PWM − 1500)/400; rms of model − data over all "
        f"{len(data['pwm'])} points, divided by the largest measured |thrust|. Only for "
        "thrusters that fly one of the bundled T200 presets (matched on the constants that "
        "set the bollard curve)."
    )
    presets = [thruster_preset(vehicle.thrusters, j) for j in range(len(names))]
    groups: dict[str, list[int]] = {}
    for j, preset in enumerate(presets):
        if preset is not None:
            groups.setdefault(preset, []).append(j)
    if not groups:
        model = "no thrusters" if not names else "not a T200 preset: " + ", ".join(names)
        check = Check(
            "bollard",
            title,
            what,
            "none for these thrusters",
            T200_SOURCE,
            model,
            "—",
            "T200 presets only; reported only",
            "info",
        )
        return Section(1, "bollard", title, setup, (check,))
    full = float(np.abs(data["thrust"]).max())
    fine = np.arange(1100.0, 1900.0 + 0.5, 2.0)
    curves = [Series("Blue Robotics 16 V data", data["pwm"], data["thrust"], "points")]
    residuals = []
    checks = []
    others = [names[j] for j, p in enumerate(presets) if p is None]
    for preset, members in groups.items():
        j = members[0]
        at_data = bollard_thrust(vehicle.thrusters, j, data["pwm"])
        error = at_data - data["thrust"]
        rms = float(np.sqrt(np.mean(error**2))) / full
        worst = float(np.abs(error).max()) / full
        who = ", ".join(names[k] for k in members)
        line = bollard_thrust(vehicle.thrusters, j, fine)
        curves.append(Series(f"model, preset {preset} ({who})", fine, line))
        residuals.append(Series(f"{preset}", data["pwm"], error, "points"))
        note = f"; not T200 presets: {', '.join(others)}" if others else ""
        checks.append(
            Check(
                f"bollard.{preset}",
                f"{title} ({preset})",
                what,
                f"measured curve, full scale {full:.1f} N",
                T200_SOURCE,
                f"{who}: preset {preset}; max thrust {line.max():.1f} N, min {line.min():.1f} N"
                + note,
                f"rms {100 * rms:.2f} % of full scale (max {100 * worst:.2f} %)",
                f"rms < {100 * T200_RMS_MAX:g} % of full scale",
                "pass" if rms < T200_RMS_MAX else "fail",
                {"rms_fraction": rms, "max_fraction": worst, "full_scale_N": full},
            )
        )
    plot = Plot(
        "bollard",
        f"Bollard thrust at {T200_VOLTAGE:g} V",
        (
            Panel("Thrust against PWM", "PWM [µs]", "thrust [N]", tuple(curves)),
            Panel("Model − data", "PWM [µs]", "thrust error [N]", tuple(residuals)),
        ),
    )
    return Section(1, "bollard", title, setup, tuple(checks), (plot,))


# --- 2. Top speed ------------------------------------------------------------------------


def _no_thrusters(number: int, key: str, title: str, setup: str) -> Section:
    """The section of a flight check for a vehicle that has nothing to fly with."""
    check = Check(
        key,
        title,
        "Flights under a demand need thrusters.",
        "none",
        "—",
        "no thrusters: the vehicle can only drift",
        "—",
        "vehicles with thrusters only; reported only",
        "info",
    )
    return Section(number, key.split(".")[0], title, setup, (check,))


def _unit(axis: int, sign: float = 1.0) -> tuple[float, ...]:
    demand = [0.0] * 6
    demand[axis] = sign
    return tuple(demand)


def top_speed(bench: Bench) -> Section:
    """2. Steady speed at full demand in surge, sway, heave (up) and the steady yaw rate."""
    title = TITLES["top_speed"]
    setup = (
        f"Demand 1.0 on one axis, the others 0, through the vehicle's allocation (as a "
        f"profile's demand); {FLIGHT:g} s from rest in deep still water; the steady value is "
        f"the mean body-axis speed over the last {WINDOW:g} s (± half its range there)."
    )
    if not bench.vehicle.thruster_names:
        return _no_thrusters(2, "top_speed", title, setup)
    checks = []
    panels = []
    for key, axis, component, symbol, unit in SPEED_AXES:
        run = bench.flight(_unit(axis))
        values = run.twist[:, component]
        speed = run.steady(values, WINDOW)
        last = run.time >= run.time[-1] - WINDOW - 1e-9
        spread = 0.5 * float(np.ptp(values[last]))
        figure = f"{speed:.3f} ± {spread:.3f} {unit}"
        if key == "yaw":
            figure += f" ({math.degrees(speed):.0f}°/s)"
        what = (
            f"The steady {key} {'rate' if key == 'yaw' else 'speed'} {symbol} at full {key} demand."
        )
        series = [Series(f"{symbol} (demand {key} 1.0)", run.time, values)]
        if key == "surge":
            lo, hi = TOP_SPEED_BAND
            status: Status = "pass" if lo <= speed <= hi else "fail"
            checks.append(
                Check(
                    "top_speed.surge",
                    "Top speed, surge",
                    what,
                    f"{TOP_SPEED:g} m/s (3 knots)",
                    TOP_SPEED_SOURCE,
                    figure,
                    f"{speed - TOP_SPEED:+.3f} m/s ({_pct(speed / TOP_SPEED - 1.0)})",
                    f"{lo:g}–{hi:g} m/s",
                    status,
                    {"speed_m_s": speed, "spread": spread},
                )
            )
            ends = run.time[[0, -1]]
            series.append(Series("published 1.5 m/s", ends, np.full(2, TOP_SPEED), "reference"))
            series.append(Series(f"pass band {lo:g}–{hi:g} m/s", ends, np.full(2, lo), "guide"))
            series.append(Series("", ends, np.full(2, hi), "guide"))
        else:
            checks.append(
                Check(
                    f"top_speed.{key}",
                    "Top yaw rate" if key == "yaw" else f"Top speed, {key}",
                    what,
                    "none published",
                    "—",
                    figure,
                    "—",
                    "no reference: reported only",
                    "info",
                    {"speed": speed, "spread": spread},
                )
            )
        panels.append(Panel(f"{key} (demand 1.0)", "time [s]", f"{symbol} [{unit}]", tuple(series)))
    plot = Plot("top_speed", "Speed at full demand, per axis", tuple(panels))
    return Section(2, "top_speed", title, setup, tuple(checks), (plot,))


# --- 3. Attitude and climb in full-speed flight ------------------------------------------


def attitude(bench: Bench) -> Section:
    """3. Steady pitch, roll and climb at full forward, reverse and sway either way."""
    title = TITLES["attitude"]
    drift = bench.drift
    drift_climb = drift.steady(drift.climb, WINDOW)
    setup = (
        f"Full demand on one axis ({FLIGHT:g} s from rest, deep still water; steady values "
        f"are means over the last {WINDOW:g} s). The climb is the world vertical speed of the "
        f"root; the reference climb is the zero-demand run's (the buoyant drift, "
        f"{drift_climb:+.3f} m/s)."
    )
    if not bench.vehicle.thruster_names:
        return _no_thrusters(3, "attitude", title, setup)
    checks = []
    pitch_series, roll_series, climb_series = [], [], []
    for key, label, demand in ATTITUDE_RUNS:
        run = bench.flight(demand)
        rpy = run.rpy
        roll = run.steady(rpy[:, 0], WINDOW)
        pitch = run.steady(rpy[:, 1], WINDOW)
        climb = run.steady(run.climb, WINDOW)
        excess = climb - drift_climb
        ok = (
            abs(math.degrees(pitch)) <= ATTITUDE_LIMIT
            and abs(math.degrees(roll)) <= ATTITUDE_LIMIT
            and abs(excess) <= CLIMB_TOLERANCE
        )
        checks.append(
            Check(
                f"attitude.{key}",
                f"Attitude and climb, {label}",
                f"The steady pitch, roll and climb rate at {label}: a vehicle that flies level "
                "does not nose up or down, heel, or climb off its drift.",
                f"|pitch|, |roll| ≤ {ATTITUDE_LIMIT:g}°; climb {drift_climb:+.3f} m/s "
                "(zero demand)",
                "the zero-demand run of the same vehicle (buoyant drift); limits: this check's",
                f"pitch {_deg(pitch)}, roll {_deg(roll)}, climb {climb:+.3f} m/s",
                f"climb {excess:+.3f} m/s off the drift",
                f"|pitch|, |roll| ≤ {ATTITUDE_LIMIT:g}° and |climb − drift| ≤ "
                f"{CLIMB_TOLERANCE:g} m/s",
                "pass" if ok else "fail",
                {
                    "pitch_rad": pitch,
                    "roll_rad": roll,
                    "climb_m_s": climb,
                    "drift_m_s": drift_climb,
                },
            )
        )
        pitch_series.append(Series(label, run.time, np.degrees(rpy[:, 1])))
        roll_series.append(Series(label, run.time, np.degrees(rpy[:, 0])))
        climb_series.append(Series(label, run.time, run.climb))
    climb_series.append(Series("zero demand", drift.time, drift.climb, "reference"))
    for series in (pitch_series, roll_series):
        for value in (ATTITUDE_LIMIT, -ATTITUDE_LIMIT):
            label = f"±{ATTITUDE_LIMIT:g}°" if value > 0 else ""
            series.append(Series(label, drift.time[[0, -1]], np.full(2, value), "guide"))
    plot = Plot(
        "attitude",
        "Attitude and climb at full demand",
        (
            Panel("Pitch (positive: nose down)", "time [s]", "pitch [deg]", tuple(pitch_series)),
            Panel("Roll", "time [s]", "roll [deg]", tuple(roll_series)),
            Panel("Climb rate (world, up)", "time [s]", "climb [m/s]", tuple(climb_series)),
        ),
        columns=3,
    )
    return Section(3, "attitude", title, setup, tuple(checks), (plot,))


# --- 4. Roll and pitch free decay --------------------------------------------------------


def _refine(t: np.ndarray, a: np.ndarray, i: int) -> tuple[float, float]:
    """Time and value of the extremum at sample i, by a parabola through its neighbours."""
    if i <= 0 or i >= len(a) - 1:
        return float(t[i]), float(a[i])
    y0, y1, y2 = float(a[i - 1]), float(a[i]), float(a[i + 1])
    curvature = y0 - 2.0 * y1 + y2
    if curvature == 0.0:
        return float(t[i]), y1
    offset = 0.5 * (y0 - y2) / curvature
    return float(t[i] + offset * (t[i + 1] - t[i])), y1 - 0.25 * (y0 - y2) * offset


def extrema(t: np.ndarray, a: np.ndarray) -> list[tuple[float, float]]:
    """The release (t[0], a[0]) and the significant extrema after each zero crossing.

    One per half swing: the largest |a| between consecutive zero crossings, refined by a
    parabola; the list stops at the first swing below SIGNIFICANT of the release angle or
    one still in progress at the end of the run.
    """
    out = [(float(t[0]), float(a[0]))]
    threshold = SIGNIFICANT * abs(float(a[0]))
    above = a >= 0.0  # an exact zero counts with the positive side
    crossings = np.flatnonzero(above[:-1] != above[1:]) + 1
    bounds = [*crossings.tolist(), len(a)]
    for start, end in itertools.pairwise(bounds):
        i = start + int(np.argmax(np.abs(a[start:end])))
        if i == len(a) - 1 or abs(float(a[i])) <= threshold:
            break
        out.append(_refine(t, a, i))
    return out


def _release_response(t: np.ndarray, a0: float, omega: float, zeta: float) -> np.ndarray:
    """The linear oscillator released at rest from a0: x'' + 2ζω x' + ω² x = 0."""
    if zeta < 1.0 - 1e-9:
        wd = omega * math.sqrt(1.0 - zeta * zeta)
        return (
            a0
            * np.exp(-zeta * omega * t)
            * (np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta * zeta) * np.sin(wd * t))
        )
    if zeta <= 1.0 + 1e-9:
        return a0 * (1.0 + omega * t) * np.exp(-omega * t)
    root = math.sqrt(zeta * zeta - 1.0)
    r1, r2 = -omega * (zeta - root), -omega * (zeta + root)
    return a0 * (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)


def _inertia_and_damping(bench: Bench, axis: int) -> tuple[float, float]:
    """(I, c) about the body axis through the CG: rigid + added inertia, linear damping."""
    from urblc.runtime.dynamics import System

    vehicle = bench.deep
    system = System(vehicle)
    to_origin = twist_transform(-vehicle.cg)  # the twist at the root from the one at the CG
    at_cg = to_origin.T @ system.body_mass @ to_origin
    damping = to_origin.T @ linear_terms(vehicle.models)[0] @ to_origin
    return float(at_cg[3 + axis, 3 + axis]), float(damping[3 + axis, 3 + axis])


def _decay_one(bench: Bench, axis: int) -> tuple[Check, Panel]:
    name = ("roll", "pitch")[axis]
    vehicle = bench.deep
    equilibrium = bench.drift.steady(bench.drift.rpy[:, axis], WINDOW)
    rpy = np.zeros(3)
    rpy[axis] = math.radians(DECAY_ANGLE)
    run = fly(vehicle, DECAY_DURATION, rpy=rpy, timing=fine_timing(vehicle))
    t = run.time
    a = run.rpy[:, axis] - equilibrium
    swings = extrema(t, a)
    magnitudes = [abs(v) for _, v in swings]
    oscillates = len(swings) >= 2
    decreasing = all(b < c for b, c in zip(magnitudes[1:], magnitudes[:-1], strict=True))
    stiffness = righting_moment(vehicle)
    inertia, damping = _inertia_and_damping(bench, axis)
    values: dict[str, float] = {
        "stiffness_Nm_per_rad": stiffness,
        "inertia_kg_m2": inertia,
        "linear_damping_Nms_per_rad": damping,
        "equilibrium_rad": equilibrium,
        "overshoots": float(len(swings) - 1),
    }
    what = (
        f"Released at rest at {DECAY_ANGLE:g}° {name} with no demand, the {name} must swing "
        "through its equilibrium and die out, with the period of the linear righting oscillator."
    )
    source = (
        "linear closed form of a damped oscillator: ω_n = √(K/I), K = ρ V g BG (the "
        "righting stiffness of `urblc build`), I = rigid + added inertia about the CG, "
        "ω_d = ω_n √(1 − ζ²), ζ = δ/√(4π² + δ²) from the measured logarithmic decrement δ"
    )
    series = [Series(f"{name} − equilibrium (simulated)", t, np.degrees(a))]
    if stiffness <= 0 or inertia <= 0:
        check = Check(
            f"decay.{name}",
            f"Free decay, {name}",
            what,
            "no righting moment (K = ρ V g BG ≤ 0): no oscillation",
            source,
            f"{len(swings) - 1} overshoots",
            "—",
            "oscillates, decays, period within 15 % of the closed form",
            "fail",
            values,
        )
        return check, Panel(
            f"{name} released at {DECAY_ANGLE:g}°", "time [s]", "[deg]", tuple(series)
        )
    omega = math.sqrt(stiffness / inertia)
    natural = 2.0 * math.pi / omega
    zeta_linear = damping / (2.0 * math.sqrt(stiffness * inertia))
    values.update(natural_period_s=natural, zeta_linear=zeta_linear)
    criterion = (
        f"at least one overshoot through zero, each swing smaller, period within "
        f"{100 * DECAY_PERIOD_TOLERANCE:g} % of 2π/ω_d"
    )
    if not oscillates:
        series.append(
            Series(
                f"linear closed form, ζ = {zeta_linear:.2f} (linear damping)",
                t,
                np.degrees(_release_response(t - t[0], float(a[0]), omega, zeta_linear)),
                "reference",
            )
        )
        kind = "overdamped" if zeta_linear >= 1 else "underdamped"
        check = Check(
            f"decay.{name}",
            f"Free decay, {name}",
            what,
            f"T_n = 2π√(I/K) = {natural:.3f} s (K {stiffness:.3f} N·m/rad, I {inertia:.4f} "
            f"kg·m²); with the linear damping c = {damping:.3f} N·m·s/rad, ζ = c/(2√(K I)) = "
            f"{zeta_linear:.2f}: {kind}",
            source,
            "no overshoot through zero: the angle returns without oscillating",
            "—",
            criterion,
            "fail",
            values,
        )
        return check, Panel(
            f"{name} released at {DECAY_ANGLE:g}°", "time [s]", f"{name} [deg]", tuple(series)
        )
    times = [s for s, _ in swings]
    period = 2.0 * (times[-1] - times[0]) / (len(swings) - 1)
    decrement = 2.0 * float(np.mean([math.log(b / c) for b, c in itertools.pairwise(magnitudes)]))
    zeta = decrement / math.sqrt(4.0 * math.pi**2 + decrement**2)
    damped = natural / math.sqrt(1.0 - zeta * zeta) if zeta < 1 else float("inf")
    error = period / damped - 1.0
    ok = decreasing and abs(error) <= DECAY_PERIOD_TOLERANCE
    values.update(
        period_s=period, closed_form_period_s=damped, decrement=decrement, zeta=zeta, error=error
    )
    series.append(
        Series(
            f"linear closed form, measured ζ = {zeta:.3f}",
            t,
            np.degrees(_release_response(t - t[0], float(a[0]), omega, zeta)),
            "reference",
        )
    )
    trend = "each swing smaller" if decreasing else "swings do NOT shrink"
    check = Check(
        f"decay.{name}",
        f"Free decay, {name}",
        what,
        f"T = 2π/ω_d = {damped:.3f} s (K {stiffness:.3f} N·m/rad, I {inertia:.4f} kg·m², "
        f"ζ {zeta:.3f}; T_n {natural:.3f} s)",
        source,
        f"period {period:.3f} s, {len(swings) - 1} overshoots, {trend}; δ = {decrement:.2f}",
        f"{_pct(error)} (period)",
        criterion,
        "pass" if ok else "fail",
        values,
    )
    return check, Panel(
        f"{name} released at {DECAY_ANGLE:g}°", "time [s]", f"{name} [deg]", tuple(series)
    )


def free_decay(bench: Bench) -> Section:
    """4. Roll and pitch released at 10°: oscillation, decay, period against the closed form."""
    title = TITLES["free_decay"]
    setup = (
        f"Released at rest at {DECAY_ANGLE:g}° roll (then {DECAY_ANGLE:g}° pitch), no demand, "
        f"deep still water, {DECAY_DURATION:g} s with a row every control period. Angles are "
        "taken from the zero-demand equilibrium (the drift run's steady attitude). Period: "
        "twice the mean time between successive extrema; logarithmic decrement δ: twice the "
        "mean log ratio of successive extrema. Pass within 15 %: the closed form is one "
        "axis, linear and viscous, and leaves out the coupling of roll with sway (pitch with "
        "surge) through drag and added mass acting away from the CG, the quadratic damping "
        "(δ then depends on the amplitude) and the 10° amplitude (sin θ ≈ θ: +0.2 % period)."
    )
    roll, roll_panel = _decay_one(bench, 0)
    pitch, pitch_panel = _decay_one(bench, 1)
    plot = Plot("decay", "Free decay from 10°", (roll_panel, pitch_panel))
    return Section(4, "decay", title, setup, (roll, pitch), (plot,))


# --- 5. Surfacing waterline --------------------------------------------------------------


def static_lift(vehicle: CompiledVehicle, height: float, quaternion: np.ndarray) -> float:
    """Net upward force [N] at rest with the root at ``height`` [m] and that attitude.

    The models' constant buoyancy K e plus every model's own wrench kernel at zero twist
    (the surface's takes off what is above water), projected on world up, minus the weight.
    """
    from urblc.runtime.dynamics import System

    q = np.zeros(7 + len(vehicle.thruster_names))
    q[:3] = (0.0, 0.0, height)
    q[3:7] = quaternion
    up = System.up_in_body(q)
    buoyancy = linear_terms(vehicle.models)[1]
    wrench = buoyancy @ up
    zero = np.zeros(6)
    out = np.zeros(6)
    for m in vehicle.models:
        if m.model.wrench is not None:
            out[:] = 0.0
            if m.model.wrench(m.params, q, zero, zero, up, np.zeros(3), out):
                wrench = wrench + out
    return float(up @ wrench[:3]) - vehicle.mass * vehicle.gravity


def _submerged_height(vehicle: CompiledVehicle, level: float, quaternion: np.ndarray) -> float:
    """A root height at which every part is under water (the lift is the submerged one)."""
    full = (vehicle.fluid_density * vehicle.volume - vehicle.mass) * vehicle.gravity
    step = max(0.05, 0.5 * float(np.cbrt(vehicle.volume)))
    height = level - step
    for _ in range(400):
        if abs(static_lift(vehicle, height, quaternion) - full) <= 1e-9 * (1.0 + abs(full)):
            return height
        height -= step
    raise ArithmeticError("the surface model keeps acting however deep the vehicle is")


def waterline(vehicle: CompiledVehicle, quaternion: np.ndarray) -> float:
    """The root height [m] where the lift at that attitude equals the weight (brentq)."""
    from scipy.optimize import brentq

    level = float(vehicle.params("surface").level)
    low = _submerged_height(vehicle, level, quaternion)
    high = level
    step = max(0.05, float(np.cbrt(vehicle.volume)))
    for _ in range(400):
        if static_lift(vehicle, high, quaternion) < 0:
            break
        high += step
    else:
        raise ArithmeticError("the vehicle floats however high it is")
    return float(
        brentq(lambda h: static_lift(vehicle, h, quaternion), low, high, xtol=1e-10, rtol=1e-12)
    )


def surfacing(bench: Bench) -> Section:
    """5. A buoyant vehicle settles at its static Archimedes waterline."""
    title = TITLES["surfacing"]
    vehicle = bench.vehicle
    what = (
        "Started just under the surface with no demand, a buoyant vehicle rises and settles "
        "where the buoyancy of its submerged part equals its weight."
    )
    reference_source = (
        "Archimedes: the root height where the static lift (the models' buoyancy and the "
        "surface model's own wrench, at the settled attitude) equals the weight, solved by "
        "scipy.optimize.brentq"
    )
    setup = (
        f"The vehicle under its own free surface (no floor, no current), at rest, level, "
        f"{SURFACING_START:g} m below the height at which all of it is submerged; "
        f"{SURFACING_DURATION:g} s with no demand. The settled height is the mean over the "
        f"last {WINDOW:g} s, the settled attitude the last row's."
    )
    surface = vehicle.params("surface")
    buoyant = vehicle.net_buoyancy > 0
    if surface is None or not buoyant:
        why = "no free surface (deep water)" if surface is None else "not net buoyant"
        check = Check(
            "surfacing",
            title,
            what,
            "none",
            reference_source,
            f"{why} (net buoyancy {vehicle.net_buoyancy:+.3f} N)",
            "—",
            "buoyant vehicles under a surface only; reported only",
            "info",
        )
        return Section(5, "surfacing", title, setup, (check,))
    floating = surface_only(vehicle)
    level = float(surface.level)
    level_quat = np.array([0.0, 0.0, 0.0, 1.0])
    start = _submerged_height(floating, level, level_quat) - SURFACING_START
    run = fly(floating, SURFACING_DURATION, position=np.array([0.0, 0.0, start]), rpy=np.zeros(3))
    final = run.trajectory.q[-1]
    settled = run.steady(run.position[:, 2], WINDOW)
    target = waterline(floating, final[3:7])
    error = settled - target
    rpy = run.rpy[-1]
    speed = float(run.climb[-1])
    check = Check(
        "surfacing",
        title,
        what,
        f"root at z = {target:+.4f} m (surface at {level:g} m), at the settled attitude "
        f"(roll {_deg(rpy[0])}, pitch {_deg(rpy[1])})",
        reference_source,
        f"root at z = {settled:+.4f} m (mean of the last {WINDOW:g} s of "
        f"{SURFACING_DURATION:g} s; vertical speed at the end {speed:+.1e} m/s)",
        f"{1000 * error:+.3f} mm",
        f"within {1000 * WATERLINE_TOLERANCE:g} mm",
        "pass" if abs(error) <= WATERLINE_TOLERANCE else "fail",
        {"settled_m": settled, "waterline_m": target, "error_m": error, "climb_m_s": speed},
    )
    plot = Plot(
        "surfacing",
        "Surfacing",
        (
            Panel(
                "Height of the root",
                "time [s]",
                "z [m]",
                (
                    Series("simulated", run.time, run.position[:, 2]),
                    Series(
                        "Archimedes waterline",
                        run.time[[0, -1]],
                        np.array([target] * 2),
                        "reference",
                    ),
                    Series("surface", run.time[[0, -1]], np.array([level] * 2), "guide"),
                ),
            ),
            Panel(
                "Attitude",
                "time [s]",
                "[deg]",
                (
                    Series("roll", run.time, np.degrees(run.rpy[:, 0])),
                    Series("pitch", run.time, np.degrees(run.rpy[:, 1])),
                ),
            ),
        ),
    )
    return Section(5, "surfacing", title, setup, (check,), (plot,))


# --- 6. Energy balance of a passive run --------------------------------------------------


def _refined(timing: Timing) -> Timing:
    """The same rows with about ten times less integration error.

    A tenth of the tolerance; for fixed steps a quarter of the step (second order: 1/16).
    """
    if timing.tolerance > 0:
        return Timing(
            timing.step, timing.control_period, timing.output_period, timing.tolerance / 10
        )
    return Timing(timing.step / 4, timing.control_period, timing.output_period, 0.0)


def _energies(run: Run) -> np.ndarray:
    """Rows of (kinetic, potential, magnetic) energy [J] of a run."""
    M = mass_matrix(run.system)
    q, y = run.trajectory.q, run.trajectory.y
    return np.array([energy_parts(run.system, q[k], y[k], M) for k in range(len(q))])


def energy_balance(bench: Bench) -> Section:
    """6. An unpowered vehicle released with a twist never gains energy."""
    title = TITLES["energy_balance"]
    vehicle = bench.deep
    twist = np.array(RELEASE_TWIST)
    timing = Timing.for_vehicle(vehicle)
    run = fly(vehicle, ENERGY_DURATION, twist=twist, timing=timing)
    reference = fly(vehicle, ENERGY_DURATION, twist=twist, timing=_refined(timing))
    parts = _energies(run)
    total = parts.sum(axis=1)
    integration = float(np.abs(total - _energies(reference).sum(axis=1)).max())
    roundoff = 1e-12 * (1.0 + float(np.abs(total).max()))
    allowed = 2.0 * integration + roundoff
    rise = float(np.diff(total).max())
    setup = (
        f"Deep still water, every thruster at zero, released at the initial position with "
        f"u = {twist[0]:g} m/s and r = {twist[5]:g} rad/s; {ENERGY_DURATION:g} s with the "
        "vehicle's integrator settings. E = ½ vᵀ(M + M_A)v (body, added mass and rotors) + "
        "m g z_G − ρ V g z_B + ½ Σ L i² (urblc.runtime.energy). Tolerance on any rise between "
        "rows: twice the integration error of E, estimated as its largest difference from "
        "the same run with ten times less integration error, plus 1e-12 (1 + |E|) of round-off."
    )
    check = Check(
        "energy",
        title,
        "With the supply at zero nothing feeds the vehicle: drag, propellers, rotor losses "
        "and the motors' resistance may only take energy out, so E never increases.",
        "dE/dt ≤ 0 (passivity; the propeller's in all four quadrants, docs/thrusters.md)",
        "energy balance of the equations of motion (no external source)",
        f"E {total[0]:.3f} J → {total[-1]:.3f} J; largest change between rows {rise:+.2e} J",
        f"rise {rise:+.1e} J" if rise > 0 else "none: E decreases at every row",
        f"no rise between rows above {allowed:.1e} J",
        "pass" if rise <= allowed else "fail",
        {"largest_rise_J": rise, "allowed_J": allowed, "integration_error_J": integration},
    )
    t = run.time
    plot = Plot(
        "energy",
        "Energy of the passive run",
        (
            Panel(
                "Energy change since release",
                "time [s]",
                "E − E(0) [J]",
                (
                    Series("total", t, total - total[0]),
                    Series("kinetic", t, parts[:, 0] - parts[0, 0]),
                    Series("hydrostatic", t, parts[:, 1] - parts[0, 1]),
                    Series("magnetic", t, parts[:, 2] - parts[0, 2]),
                ),
            ),
            Panel(
                "Change of E between rows",
                "time [s]",
                "ΔE [J]",
                (
                    Series("ΔE", t[1:], np.diff(total)),
                    Series("allowed rise", t[[1, -1]], np.array([allowed] * 2), "guide"),
                ),
            ),
        ),
    )
    return Section(6, "energy", title, setup, (check,), (plot,))


# --- 7. Single-body closed forms ---------------------------------------------------------


def single_body(bench: Bench) -> Section:
    """7. A one-link box: terminal velocity and the decay of a released velocity."""
    title = TITLES["single_body"]
    vehicle = bench.vehicle
    rho, g = vehicle.fluid_density, vehicle.gravity
    timing = fine_timing(vehicle)
    sinking = Box((0.2, 0.2, 0.2), 1.1 * rho, 100.0, 0.04)
    coasting = Box((0.2, 0.2, 0.2), rho, 100.0, 0.04, added_mass=0.5 * rho * 0.008)
    setup = (
        f"A solid 0.2 m box of one link (no thrusters) built in memory, in this vehicle's "
        f"water (ρ = {rho:g} kg/m³, g = {g:g} m/s²) and flown with this vehicle's "
        f"integrator settings (largest step {timing.step:g} s, tolerance {timing.tolerance:g}): "
        f"(a) {sinking.density:g} kg/m³, linear drag ν A = {sinking.damping:g} N·s/m, released "
        f"at rest; (b) neutrally buoyant with Fossen added mass X_u̇ = {coasting.added_mass:g} kg "
        f"in surge, released at 1 m/s. They check the solver, not the vehicle."
    )
    # (a) terminal velocity
    body = box_vehicle(sinking, rho, g)
    tau_a = sinking.mass / sinking.damping
    terminal = (rho * sinking.volume - sinking.mass) * g / sinking.damping
    run = fly(body, 15.0 * tau_a, position=np.zeros(3), timing=timing)
    measured = float(run.climb[-1])
    error_a = measured / terminal - 1.0
    check_a = Check(
        "closed_form.terminal_velocity",
        "Terminal velocity of a sinking box",
        "A box heavier than water, released at rest, reaches the velocity at which linear "
        "drag balances its net weight.",
        f"v_t = (ρV − m) g / (ν A) = {terminal:+.4f} m/s",
        "closed form (force balance of linear drag; paper eq. 1–2)",
        f"{measured:+.4f} m/s after {15 * tau_a:.0f} s (15 τ)",
        _relative(error_a),
        f"within {100 * CLOSED_FORM_TOLERANCE:g} %",
        "pass" if abs(error_a) <= CLOSED_FORM_TOLERANCE else "fail",
        {"terminal_m_s": terminal, "measured_m_s": measured, "error": error_a},
    )
    # (b) time constant of a released velocity
    body = box_vehicle(coasting, rho, g)
    tau = (coasting.mass + coasting.added_mass) / coasting.damping
    run_b = fly(
        body, 5.0 * tau, position=np.zeros(3), twist=np.array([1.0, 0, 0, 0, 0, 0]), timing=timing
    )
    u = run_b.twist[:, 0]
    window = (run_b.time <= 4.0 * tau) & (u > 0)
    fitted, _ = log_fit(run_b.time[window], u[window])
    error_b = fitted / tau - 1.0
    check_b = Check(
        "closed_form.time_constant",
        "Decay of a released velocity",
        "A neutrally buoyant box released at 1 m/s slows as e^{−t/τ}.",
        f"τ = (m + X_u̇) / (ν A) = {tau:.4f} s",
        "closed form (linear drag, added mass in the mass matrix)",
        f"τ = {fitted:.4f} s (log-linear fit over 4 τ)",
        _relative(error_b),
        f"within {100 * CLOSED_FORM_TOLERANCE:g} %",
        "pass" if abs(error_b) <= CLOSED_FORM_TOLERANCE else "fail",
        {"tau_s": tau, "fitted_s": fitted, "error": error_b},
    )
    plot = Plot(
        "closed_forms",
        "Single-body closed forms",
        (
            Panel(
                "(a) sinking box",
                "time [s]",
                "vertical velocity [m/s]",
                (
                    Series("simulated", run.time, run.climb),
                    Series(
                        "closed form v_t (1 − e^(−t/τ))",
                        run.time,
                        terminal * (1.0 - np.exp(-run.time / tau_a)),
                        "reference",
                    ),
                ),
            ),
            Panel(
                "(b) released box",
                "time [s]",
                "surge speed [m/s]",
                (
                    Series("simulated", run_b.time, u),
                    Series(
                        "closed form e^(−t/τ)", run_b.time, np.exp(-run_b.time / tau), "reference"
                    ),
                ),
            ),
        ),
    )
    return Section(7, "closed_form", title, setup, (check_a, check_b), (plot,))


CHECKS: tuple[Callable[[Bench], Section], ...] = (
    bollard,
    top_speed,
    attitude,
    free_decay,
    surfacing,
    energy_balance,
    single_body,
)
