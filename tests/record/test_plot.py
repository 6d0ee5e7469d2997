"""Plots: the PNG's size and that every panel is there with its units (not pixels)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from urblc.errors import UrblcError
from urblc.record.csv import write_csv
from urblc.record.plot import PANELS, figure, plot_csv, read_csv
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import simulate


@pytest.fixture(scope="module")
def run_csv(bluerov2, tmp_path_factory):
    u = bluerov2.allocation.demand_to_command(np.array([0.5, 0, 0, 0, 0, 0.1]))
    traj = simulate(bluerov2, ConstantSource(u), 3.0)
    path = tmp_path_factory.mktemp("plot") / "run.csv"
    write_csv(bluerov2, traj, path)
    return path


def test_every_panel_with_its_curves_and_units(run_csv):
    names, table = read_csv(run_csv)
    fig = figure(names, table)
    axes = fig.get_axes()
    assert [ax.get_title() for ax in axes] == [p[0] for p in PANELS]
    labels = {ax.get_title(): [line.get_label() for line in ax.lines] for ax in axes}
    assert labels["Position (world, ENU)"] == ["x", "y", "z"]
    assert labels["Attitude"] == ["roll", "pitch", "yaw"]
    assert labels["Thrust"] == [f"t{i}" for i in range(1, 7)]
    assert [ax.get_ylabel() for ax in axes] == ["[m]", "[deg]", "[m/s]", "[deg/s]", "[1]", "[N]"]
    assert all(ax.get_xlabel() == "time [s]" for ax in axes[-2:])


def test_png_has_the_figure_size(run_csv, tmp_path):
    out = plot_csv(run_csv, tmp_path / "run.png")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (1200, 1000)  # 12 x 10 inches at 100 dpi


def test_svg_on_request_and_bad_inputs(run_csv, tmp_path):
    assert plot_csv(run_csv, tmp_path / "run.svg").read_text().lstrip().startswith("<?xml")
    with pytest.raises(UrblcError, match=r"plots are written as \.png or \.svg, not '\.jpg'"):
        plot_csv(run_csv, tmp_path / "run.jpg")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(UrblcError, match="not a urblc trajectory CSV"):
        plot_csv(bad, tmp_path / "bad.png")
    with pytest.raises(UrblcError, match="CSV file not found"):
        plot_csv(tmp_path / "none.csv", tmp_path / "none.png")
    assert not (tmp_path / "bad.png").exists()
