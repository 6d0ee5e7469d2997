"""``urblc thruster-curve``: one thruster's steady bollard curve against PWM, as CSV."""

from __future__ import annotations

import math
from pathlib import Path

import click

from urblc.cli.options import VEHICLE_HELP
from urblc.errors import UrblcError


def _pwm_range(text: str) -> tuple[float, float, float]:
    """'1100:1900:4' -> (start, stop, step) [µs]; a one-line error otherwise."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UrblcError(f"--pwm: expected START:STOP:STEP in µs, e.g. 1100:1900:4 (got {text!r})")
    start, stop, step = values
    if step <= 0 or stop < start:
        raise UrblcError(f"--pwm: need STEP > 0 and STOP >= START (got {text!r})")
    if (stop - start) / step > 1e6:
        raise UrblcError(f"--pwm: more than a million points (got {text!r})")
    return start, stop, step


@click.command("thruster-curve")
@click.option("--vehicle", "vehicle", type=click.Path(path_type=Path), help=VEHICLE_HELP)
@click.option("--thruster", "thruster", help="Thruster name or 1-based number. Default: the first.")
@click.option("--voltage", type=float, required=True, help="Supply voltage [V].")
@click.option(
    "--pwm",
    "pwm",
    default="1100:1900:4",
    show_default=True,
    help="PWM range START:STOP:STEP [µs] (command u = (PWM − 1500) / 400).",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="CSV to write (atomically). Default: standard output.",
)
def thruster_curve(
    vehicle: Path | None, thruster: str | None, voltage: float, pwm: str, output: Path | None
) -> None:
    """Steady bollard thrust, rotor speed and current of one thruster against PWM, as CSV.

    Solved from the model's steady equations (zero axial speed) at the given supply
    voltage; not interpolated from data. Columns: pwm_us, thrust_N, rpm, current_A (the
    supply's, through an ideal ESC) and motor_current_A.
    """
    import numpy as np

    from urblc.models.propeller.params import bollard_curve
    from urblc.resolve import load_any_vehicle

    if not (math.isfinite(voltage) and voltage > 0):
        raise UrblcError(f"--voltage must be a positive number of volts, got {voltage}")
    start, stop, step = _pwm_range(pwm)
    compiled = load_any_vehicle(vehicle)
    names = compiled.thruster_names
    if not names:
        raise UrblcError(f"{compiled.name} has no thrusters")
    if thruster is None:
        j = 0
    elif thruster in names:
        j = names.index(thruster)
    elif thruster.isdigit() and 1 <= int(thruster) <= len(names):
        j = int(thruster) - 1
    else:
        raise UrblcError(
            f"--thruster: no thruster {thruster!r} on {compiled.name}; give a name "
            f"({', '.join(names)}) or a number 1-{len(names)}"
        )
    count = math.floor((stop - start) / step + 1e-9) + 1
    curve = bollard_curve(compiled.thrusters, j, voltage, start + step * np.arange(count))
    lines = ["pwm_us,thrust_N,rpm,current_A,motor_current_A"]
    for row in zip(
        curve["pwm"],
        curve["thrust"],
        curve["rpm"],
        curve["supply_current"],
        curve["current"],
        strict=True,
    ):
        lines.append(",".join(f"{value:.6g}" for value in row))
    text = "\n".join(lines) + "\n"
    if output is None:
        click.echo(text, nl=False)
        return
    from urblc.atomic import atomic_write

    if not output.parent.exists():
        raise UrblcError(f"{output}: folder {output.parent} does not exist")
    with atomic_write(output) as out:
        out.write(text)
    click.echo(f"wrote {output} ({count} rows)", err=True)
