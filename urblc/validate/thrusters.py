"""Check 1 of ``urblc validate``: the thrusters' bollard curve against Blue Robotics' T200 data.

Also the helpers it rests on: the bundled 16 V data sheet (``t200_data``), the bundled T200
presets (``t200_presets``), which preset a thruster flies (``thruster_preset``) and its steady
bollard thrust at the data's supply (``bollard_thrust``).
"""

from __future__ import annotations

import functools
from importlib import resources

import numpy as np

from urblc.models.propeller.params import ThrusterParams, bollard_curve, one_thruster
from urblc.validate.bench import Bench
from urblc.validate.records import Check, Panel, Plot, Section, Series

BOLLARD_TITLE = "T200 bollard thrust at 16 V"
KGF = 9.80665  # [N] per kilogram-force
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
    """Thruster j's steady bollard thrust [N] at T200_VOLTAGE for each PWM [µs]."""
    return bollard_curve(params, j, T200_VOLTAGE, np.asarray(pwm, dtype=float))["thrust"]


def bollard(bench: Bench) -> Section:
    """1. The thrusters' bollard curve at 16 V against Blue Robotics' T200 data."""
    vehicle = bench.vehicle
    names = vehicle.thruster_names
    title = BOLLARD_TITLE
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
