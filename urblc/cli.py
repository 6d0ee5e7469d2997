"""The ``urblc`` command line: a thin click layer over the library.

Only this module knows click. Every ``UrblcError`` becomes one line on stderr and exit
status 1; click's own usage errors exit with 2.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import click

from urblc import __version__
from urblc.errors import UrblcError

VEHICLE_HELP = (
    "Vehicle: an overlay YAML (compiled on the fly) or a build artifact from `urblc build`. "
    "Default: the bundled BlueROV2."
)


class _Group(click.Group):
    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except UrblcError as err:
            click.echo(f"urblc: error: {err}", err=True)
            sys.exit(1)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="urblc")
def main() -> None:
    """Compile underwater vehicles (URDF + YAML overlay) into Pinocchio models and fly them.

    \b
    Typical session:
      urblc build vehicles/bluerov2/vehicle.yaml   # check and compile, print the summary
      urblc profiles                               # what the bundled BlueROV2 can fly
      urblc run --profile forward -o forward.csv   # fly it, write the trajectory

    Units are SI; the world frame is ENU (z up) and the body frame FLU (x forward, y left,
    z up), as in ROS REP-103.
    """


@main.command()
@click.argument("vehicle", required=False, type=click.Path(dir_okay=True, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Build artifact to write. Default: <vehicle name>.urblc in the current folder.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--no-artifact", is_flag=True, help="Only validate and print the summary.")
def build(vehicle: Path | None, output: Path | None, as_json: bool, no_artifact: bool) -> None:
    """Validate and compile VEHICLE (an overlay YAML; default: the bundled BlueROV2).

    Prints mass, displaced volume, net buoyancy, centres of gravity and buoyancy, the
    thrust allocation matrix with its rank and condition number, and warnings. Writes a
    build artifact that `urblc run --vehicle` loads without re-reading the URDF.
    """
    from urblc.bundled import vehicle_path
    from urblc.compile.summary import format_summary, summary
    from urblc.compile.vehicle import compile_path

    path = vehicle if vehicle is not None else vehicle_path()
    if path.is_dir():
        path = path / "vehicle.yaml"
    compiled = compile_path(path)
    target = None
    if not no_artifact:
        from urblc.compile.artifact import save

        target = output if output is not None else Path(f"{compiled.name}.urblc")
        if target.parent and not target.parent.exists():
            raise UrblcError(f"{target}: folder {target.parent} does not exist")
        save(compiled, target)
    if as_json:
        data = summary(compiled)
        data["artifact"] = str(target) if target else None
        click.echo(json.dumps(data, indent=2))
    else:
        click.echo(format_summary(compiled))
        if target:
            click.echo(f"wrote {target}")


@main.command()
@click.option("--vehicle", "vehicle", type=click.Path(path_type=Path), help=VEHICLE_HELP)
@click.option(
    "--profile",
    required=True,
    help="A profile name of the vehicle (see `urblc profiles`) or a profile YAML file.",
)
@click.option(
    "--duration",
    type=float,
    help="Simulated time [s]. Default: the profile's duration.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="CSV to write. Default: <profile>.csv in the current folder.",
)
@click.option(
    "--step", type=float, help="Largest integrator step [s] (adaptive). Default: the vehicle's."
)
@click.option(
    "--output-period", type=float, help="Seconds between CSV rows. Default: the vehicle's."
)
@click.option(
    "--tolerance",
    type=float,
    help="Local error per step [m, rad, m/s]; 0 = fixed steps of --step. Default: the vehicle's.",
)
def run(
    vehicle: Path | None,
    profile: str,
    duration: float | None,
    output: Path | None,
    step: float | None,
    output_period: float | None,
    tolerance: float | None,
) -> None:
    """Fly a vehicle through a command profile and write its trajectory as CSV.

    \b
    The CSV has one row per output period: time; position (world ENU); quaternion and
    roll/pitch/yaw; body-frame (FLU) linear and angular velocity; and per thruster its
    command, voltage, rotor speed, thrust and current. Units are in the header.
    """
    from urblc.resolve import find_profile, load_any_vehicle
    from urblc.runtime.commands import ProfileSource
    from urblc.runtime.recorder import write_csv
    from urblc.runtime.simulate import Timing, simulate

    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise UrblcError(f"duration must be a positive number of seconds, got {duration}")
    compiled = load_any_vehicle(vehicle)
    prof = find_profile(compiled, profile)
    length = duration if duration is not None else prof.duration
    timing = Timing.for_vehicle(
        compiled, step=step, output_period=output_period, tolerance=tolerance
    )
    target = output if output is not None else Path(f"{prof.name}.csv")
    if not target.parent.exists():
        raise UrblcError(f"{target}: folder {target.parent} does not exist")
    source = ProfileSource(prof, compiled, timing.control_period, length)
    start = time.perf_counter()
    traj = simulate(compiled, source, length, timing)
    wall = time.perf_counter() - start
    write_csv(compiled, traj, target)
    end = traj.q[-1]
    click.echo(
        f"{compiled.name} / {prof.name}: {traj.time[-1]:.2f} s simulated in {wall:.3f} s "
        f"({traj.time[-1] / max(wall, 1e-9):.0f}x real time, {traj.steps} steps); "
        f"final position ({end[0]:+.3f}, {end[1]:+.3f}, {end[2]:+.3f}) m"
    )
    click.echo(f"wrote {target} ({len(traj.time)} rows)")


@main.command()
@click.argument("csv_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Image to write, .png or .svg. Default: the CSV's name with .png.",
)
def plot(csv_file: Path, output: Path | None) -> None:
    """Plot a run's CSV: position, attitude, body velocities, thruster commands and thrusts."""
    from urblc.runtime.plot import plot_csv

    target = plot_csv(csv_file, output if output is not None else csv_file.with_suffix(".png"))
    click.echo(f"wrote {target}")


@main.command()
@click.option("--vehicle", "vehicle", type=click.Path(path_type=Path), help=VEHICLE_HELP)
def profiles(vehicle: Path | None) -> None:
    """List the command profiles of a vehicle (default: the bundled BlueROV2)."""
    from urblc.resolve import vehicle_profiles
    from urblc.schema.profile import load_profile

    name, folder, paths = vehicle_profiles(vehicle)
    if not paths:
        click.echo(f"{name} has no profiles in {folder}")
        return
    for path in paths:
        prof = load_profile(path)
        click.echo(f"{prof.name:<14} {prof.duration:7.1f} s  {prof.spec.description}")


if __name__ == "__main__":
    main()
