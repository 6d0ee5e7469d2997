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
    "Vehicle: an overlay YAML (compiled on the fly), a build artifact from `urblc build`, "
    "or a bundled vehicle by name (bluerov2, bluerov2/fossen). Default: the bundled BlueROV2."
)


class _Group(click.Group):
    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except UrblcError as err:
            click.echo(f"urblc: error: {err}", err=True)
            sys.exit(1)
        except KeyboardInterrupt:
            click.echo("urblc: interrupted; nothing written", err=True)
            sys.exit(130)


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
@click.option(
    "--lumped",
    is_flag=True,
    help="Merge the rotors into the body too: one rigid body, rotor spins as states, "
    "dynamics in closed form (the paper's 5.2.2; same trajectories).",
)
def build(
    vehicle: Path | None, output: Path | None, as_json: bool, no_artifact: bool, lumped: bool
) -> None:
    """Validate and compile VEHICLE (an overlay YAML or a bundled name; default: bluerov2).

    Prints mass, displaced volume, net buoyancy, centres of gravity and buoyancy, the
    thrust allocation matrix with its rank and condition number, and warnings. Writes a
    build artifact that `urblc run --vehicle` loads without re-reading the URDF.
    """
    from urblc.compile.summary import format_summary, summary
    from urblc.compile.vehicle import compile_path
    from urblc.resolve import vehicle_file

    compiled = compile_path(vehicle_file(vehicle))
    if lumped:
        from urblc.compile.lumped import lump

        compiled = lump(compiled)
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


def _timing_options(func):
    """Options shared by the commands that fly a vehicle."""
    options = [
        click.option("--vehicle", "vehicle", type=click.Path(path_type=Path), help=VEHICLE_HELP),
        click.option(
            "-o",
            "--output",
            type=click.Path(dir_okay=False, path_type=Path),
            help="CSV to write. Default: <profile, bag or 'live'>.csv in the current folder.",
        ),
        click.option(
            "--step", type=float, help="Largest integrator step [s]. Default: the vehicle's."
        ),
        click.option(
            "--output-period", type=float, help="Seconds between CSV rows. Default: the vehicle's."
        ),
        click.option(
            "--tolerance",
            type=float,
            help="Local error per step [m, rad, m/s]; 0 = fixed steps of --step. "
            "Default: the vehicle's.",
        ),
        click.option("--plot", is_flag=True, help="Also write <csv>.png (see `urblc plot`)."),
        click.option("--view", is_flag=True, help="Also write <csv>.html (see `urblc view`)."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _link_logging() -> None:
    """Show the live link's news (linked, dropped, rejected frames) on stderr, one line each."""
    import logging

    log = logging.getLogger("urblc.link")
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("urblc: %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False


def _vehicle_and_timing(vehicle, step, output_period, tolerance):
    """The vehicle a command flies, and its timing with the command line's overrides."""
    from urblc.resolve import load_any_vehicle
    from urblc.runtime.simulate import Timing

    compiled = load_any_vehicle(vehicle)
    return compiled, Timing.for_vehicle(
        compiled, step=step, output_period=output_period, tolerance=tolerance
    )


def _check_duration(duration: float | None) -> None:
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise UrblcError(f"duration must be a positive number of seconds, got {duration}")


def _fly(compiled, source, length, timing, target, label, realtime=None, plot=False, view=False):
    """Simulate, write the CSV (and plot/view), report one line."""
    from urblc.record.csv import write_csv
    from urblc.runtime.simulate import simulate

    if not target.parent.exists():
        raise UrblcError(f"{target}: folder {target.parent} does not exist")
    start = time.perf_counter()
    traj = simulate(compiled, source, length, timing, realtime=realtime)
    wall = time.perf_counter() - start
    write_csv(compiled, traj, target)
    end = traj.q[-1]
    click.echo(
        f"{compiled.name} / {label}: {traj.time[-1]:.2f} s simulated in {wall:.3f} s "
        f"({traj.time[-1] / max(wall, 1e-9):.0f}x real time, {traj.steps} steps); "
        f"final position ({end[0]:+.3f}, {end[1]:+.3f}, {end[2]:+.3f}) m"
    )
    click.echo(f"wrote {target} ({len(traj.time)} rows)")
    if plot:
        from urblc.record.plot import plot_csv

        click.echo(f"wrote {plot_csv(target, target.with_suffix('.png'))}")
    if view:
        from urblc.view.html import playback_view, write_html

        html = target.with_suffix(".html")
        write_html(html, playback_view(compiled, target))
        click.echo(f"wrote {html}")


@main.command()
@click.option(
    "--profile",
    help="A profile name of the vehicle (see `urblc profiles`) or a profile YAML file.",
)
@click.option(
    "--control",
    metavar="URL",
    help="Fly from a live controller instead of a profile: tcp://HOST:PORT (a controller "
    "serving urblc protocol commands, see docs/protocol.md) or modelica://HOST:PORT (the "
    "original URBL modelica_bridge node).",
)
@click.option(
    "--duration",
    type=float,
    help="Simulated time [s]. Default: the profile's; 60 s with --control.",
)
@click.option(
    "--realtime",
    type=float,
    help="Pace the run: simulated seconds per wall second (1 = real time). "
    "Default: 1 with --control, as fast as possible otherwise.",
)
@click.option(
    "--hold",
    type=float,
    default=0.5,
    show_default=True,
    help="With --control: seconds the last command is held after the link drops, then zero.",
)
@_timing_options
def run(
    vehicle: Path | None,
    profile: str | None,
    control: str | None,
    duration: float | None,
    realtime: float | None,
    hold: float,
    output: Path | None,
    step: float | None,
    output_period: float | None,
    tolerance: float | None,
    plot: bool,
    view: bool,
) -> None:
    """Fly a vehicle through a command profile (or from a live controller), write a CSV.

    \b
    The CSV has one row per output period: time; position (world ENU); quaternion and
    roll/pitch/yaw; body-frame (FLU) linear and angular velocity; and per thruster its
    command, voltage, rotor speed, thrust and current. Units are in the header.
    """
    from urblc.resolve import find_profile
    from urblc.runtime.commands import ProfileSource

    _check_duration(duration)
    if (profile is None) == (control is None):
        raise UrblcError("give exactly one of --profile or --control")
    compiled, timing = _vehicle_and_timing(vehicle, step, output_period, tolerance)
    if profile is not None:
        prof = find_profile(compiled, profile)
        length = duration if duration is not None else prof.duration
        target = output if output is not None else Path(f"{prof.name}.csv")
        source = ProfileSource(prof, compiled, timing.control_period, length)
        _fly(compiled, source, length, timing, target, prof.name, realtime, plot, view)
        return
    from urblc.link.url import open_control_url
    from urblc.runtime.commands import command_mapper

    assert control is not None
    _link_logging()
    target = output if output is not None else Path("live.csv")
    live = open_control_url(
        control,
        compiled.thruster_names,
        timing.control_period,
        compiled.name,
        command_mapper(compiled),
        hold=hold,
    )
    with live:
        click.echo(f"flying {compiled.name} from {control} (Ctrl-C stops)", err=True)
        _fly(
            compiled,
            live,
            duration if duration is not None else 60.0,
            timing,
            target,
            control,
            realtime if realtime is not None else 1.0,
            plot,
            view,
        )


@main.command()
@click.option("--port", type=int, default=9093, show_default=True, help="TCP port to listen on.")
@click.option(
    "--host",
    default="127.0.0.1",
    show_default=True,
    help="Address to listen on (loopback by default; 0.0.0.0 exposes the simulator).",
)
@click.option("--duration", type=float, default=60.0, show_default=True, help="Simulated time [s].")
@click.option(
    "--realtime",
    type=float,
    default=1.0,
    show_default=True,
    help="Simulated seconds per wall second.",
)
@click.option(
    "--hold",
    type=float,
    default=0.5,
    show_default=True,
    help="Seconds the last command is held after a controller drops, then zero.",
)
@_timing_options
def serve(
    vehicle: Path | None,
    port: int,
    host: str,
    duration: float,
    realtime: float,
    hold: float,
    output: Path | None,
    step: float | None,
    output_period: float | None,
    tolerance: float | None,
    plot: bool,
    view: bool,
) -> None:
    """Listen for a controller (docs/protocol.md) and fly the vehicle from it, paced.

    The run starts at once and lasts --duration; until a controller connects (and after
    one drops, past --hold) the thrusters are off. A new controller replaces the current
    one.
    """
    from urblc.link.server import TcpServerSource
    from urblc.runtime.commands import command_mapper

    _check_duration(duration)
    compiled, timing = _vehicle_and_timing(vehicle, step, output_period, tolerance)
    target = output if output is not None else Path("live.csv")
    _link_logging()
    server = TcpServerSource(
        port,
        host,
        thrusters=compiled.thruster_names,
        control_period=timing.control_period,
        vehicle_name=compiled.name,
        to_command=command_mapper(compiled),
        hold=hold,
    )
    with server:
        click.echo(f"listening on {host}:{server.port} for a controller", err=True)
        _fly(
            compiled,
            server,
            duration,
            timing,
            target,
            f"serve :{server.port}",
            realtime,
            plot,
            view,
        )


@main.command()
@click.argument("bag", type=click.Path(path_type=Path))
@click.option(
    "--topic",
    help="Topic to replay (sensor_msgs/Joy, mavros_msgs/OverrideRCIn or "
    "std_msgs/Float64MultiArray). Default: the only such topic.",
)
@click.option("--start", type=float, default=0.0, help="Skip this much bag time first [s].")
@click.option("--end", type=float, help="Stop at this bag time [s]. Default: the last message.")
@click.option("--extend", type=float, default=0.0, help="Run on this long after the end [s].")
@_timing_options
def replay(
    bag: Path,
    topic: str | None,
    start: float,
    end: float | None,
    extend: float,
    vehicle: Path | None,
    output: Path | None,
    step: float | None,
    output_period: float | None,
    tolerance: float | None,
    plot: bool,
    view: bool,
) -> None:
    """Replay a joystick or command log from a rosbag (ROS 1 .bag, ROS 2 sqlite3 or mcap).

    Bag time starts at the topic's first message; commands are held between messages and
    sampled once per control period, then flown like a profile. No ROS install needed.
    """
    from urblc.runtime.bag import BagSource

    compiled, timing = _vehicle_and_timing(vehicle, step, output_period, tolerance)
    source = BagSource(
        compiled,
        bag,
        topic,
        control_period=timing.control_period,
        start=start,
        end=end,
        extend=extend,
    )
    target = output if output is not None else Path(f"{bag.stem or 'replay'}.csv")
    _fly(compiled, source, source.duration, timing, target, f"{bag.name} {source.topic}",
         None, plot, view)  # fmt: skip


@main.command()
@click.argument("csv_file", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--vehicle",
    "vehicle",
    type=click.Path(path_type=Path),
    help=VEHICLE_HELP + " With a CSV, give the vehicle that flew it.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="HTML to write. Default: <csv>.html, or <vehicle>-design.html without a CSV.",
)
def view(csv_file: Path | None, vehicle: Path | None, output: Path | None) -> None:
    """Write a self-contained 3-D view (one HTML file, opens offline).

    Without CSV_FILE: the design view (parts in their colours, centres of gravity and
    buoyancy, each thruster's axis and number). With a run's CSV: its playback (pose over
    time, trail, thrust arrows, play/pause, scrubber, speed, readout).
    """
    from urblc.resolve import load_any_vehicle
    from urblc.view.html import design_view, playback_view, write_html

    compiled = load_any_vehicle(vehicle)
    if csv_file is not None:
        page = playback_view(compiled, csv_file)
        target = output if output is not None else csv_file.with_suffix(".html")
    else:
        page = design_view(compiled)
        target = output if output is not None else Path(f"{compiled.name}-design.html")
    write_html(target, page)
    click.echo(f"wrote {target}")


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
    from urblc.record.plot import plot_csv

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


@main.command("thruster-curve")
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

    from urblc.compile.thrusters import bollard_curve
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


if __name__ == "__main__":
    main()
