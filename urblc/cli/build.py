"""``urblc build`` (validate, compile, write the artifact) and ``urblc profiles``."""

from __future__ import annotations

import json
from pathlib import Path

import click

from urblc.cli.options import VEHICLE_HELP
from urblc.errors import UrblcError


@click.command()
@click.argument("vehicle", required=False, type=click.Path(dir_okay=True, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Build artifact to write (e.g. my_rov.urblc). Default: none; only check and print "
    "the summary.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
# kept so that older scripts still run; building writes nothing unless -o is given
@click.option("--no-artifact", is_flag=True, hidden=True)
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
    thrust allocation matrix with its rank and condition number, and warnings. With
    -o FILE, writes a build artifact that `urblc run --vehicle FILE` loads without
    re-reading the URDF; without it, nothing is written.
    """
    from urblc.compile.summary import format_summary, summary
    from urblc.compile.vehicle import compile_path
    from urblc.resolve import vehicle_file

    compiled = compile_path(vehicle_file(vehicle))
    if lumped:
        from urblc.compile.lumped import lump

        compiled = lump(compiled)
    target = None
    if output is not None and not no_artifact:
        from urblc.compile.artifact import save

        target = output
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
            click.echo(f"wrote {target} ({target.resolve()})")
        else:
            click.echo("no artifact written (-o FILE.urblc saves one)")


@click.command()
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
