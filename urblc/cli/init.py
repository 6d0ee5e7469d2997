"""``urblc init``: write a template vehicle to start from."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("folder", type=click.Path(path_type=Path))
@click.option("--name", help="Vehicle name. Default: the folder's name.")
def init(folder: Path, name: str | None) -> None:
    """Write a template vehicle into FOLDER (new or empty) to start from.

    A URDF with a box hull and eight thrusters, its overlay and one profile; it builds
    without warnings and flies:

    \b
      urblc init my_rov
      urblc build my_rov/vehicle.yaml
      urblc run --vehicle my_rov/vehicle.yaml --profile forward -o forward.csv
    """
    from urblc.template import write_template

    for path in write_template(folder, name):
        click.echo(f"wrote {path}")
    click.echo(f"next: urblc build {folder / 'vehicle.yaml'}")
