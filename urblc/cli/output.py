"""What a vehicle or a run's CSV looks like: ``urblc view`` (3-D HTML) and ``urblc plot``."""

from __future__ import annotations

from pathlib import Path

import click

from urblc.cli.options import VEHICLE_HELP


def _warn(message: str) -> None:
    click.echo(f"urblc: warning: {message}", err=True)


@click.command()
@click.argument("csv_file", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--vehicle",
    "vehicle",
    type=click.Path(path_type=Path),
    help=VEHICLE_HELP
    + " With a CSV: default, the vehicle its metadata names (refused if that file has changed"
    " since the run); a vehicle given must be the one that flew it.",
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
    time, trail, thrust arrows, play/pause, scrubber, speed, readout) of the vehicle that
    flew it. A CSV larger than 2 GB is refused; a last line cut off mid-row is left out
    with a warning.
    """
    from urblc.resolve import load_any_vehicle
    from urblc.view.html import design_view, playback_view, write_html

    if csv_file is not None:
        from urblc.record.run_csv import read_run
        from urblc.view.trajectory import vehicle_for_run

        run = read_run(csv_file)
        compiled = vehicle_for_run(run, vehicle)
        page = playback_view(compiled, run, warn=_warn)
        target = output if output is not None else csv_file.with_suffix(".html")
    else:
        compiled = load_any_vehicle(vehicle)
        page = design_view(compiled)
        target = output if output is not None else Path(f"{compiled.name}-design.html")
    write_html(target, page)
    click.echo(f"wrote {target}")


@click.command()
@click.argument("csv_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Image to write, .png or .svg. Default: the CSV's name with .png.",
)
def plot(csv_file: Path, output: Path | None) -> None:
    """Plot a run's CSV: position, attitude, body velocities, thruster commands and thrusts.

    The title names the vehicle that flew it and, for a run stopped early, when it stopped.
    A CSV larger than 2 GB is refused; a last line cut off mid-row is left out with a warning.
    """
    from urblc.record.plot import plot_csv

    target = output if output is not None else csv_file.with_suffix(".png")
    click.echo(f"wrote {plot_csv(csv_file, target, warn=_warn)}")
