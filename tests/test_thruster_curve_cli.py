"""`urblc thruster-curve`: the steady bollard curve as CSV, and its errors."""

from __future__ import annotations

import io

import numpy as np
import pytest
from click.testing import CliRunner

from urblc.cli import main


def run(*args: str):
    return CliRunner().invoke(main, ["thruster-curve", *args])


def test_curve_has_units_in_the_header_and_is_monotone(tmp_path):
    result = run("--voltage", "12", "--thruster", "2")
    assert result.exit_code == 0, result.output
    head, *rows = result.stdout.strip().splitlines()
    assert head == "pwm_us,thrust_N,rpm,current_A,motor_current_A"
    table = np.loadtxt(io.StringIO("\n".join(rows)), delimiter=",")
    assert table.shape == (201, 5)
    np.testing.assert_allclose(table[:, 0], np.arange(1100, 1901, 4))
    assert np.all(np.diff(table[:, 1]) >= 0)  # thrust increases with PWM
    mid = np.flatnonzero(table[:, 0] == 1500)[0]
    assert table[mid, 1:].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert np.all(table[:, 3] >= 0)  # the battery only delivers
    out = tmp_path / "curve.csv"
    again = run("--voltage", "12", "--thruster", "t2", "-o", str(out))
    assert again.exit_code == 0
    assert out.read_text() == result.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--thruster", "t9"], "--thruster: no thruster 't9' on bluerov2; give a name"),
        (["--thruster", "7"], "--thruster: no thruster '7' on bluerov2"),
        (["--pwm", "1100-1900"], "--pwm: expected START:STOP:STEP in µs"),
        (["--pwm", "1900:1100:4"], "--pwm: need STEP > 0 and STOP >= START"),
        (["--pwm", "1100:1900:0"], "--pwm: need STEP > 0 and STOP >= START"),
    ],
)
def test_bad_input_is_one_line(args, message):
    result = run("--voltage", "16", *args)
    assert result.exit_code == 1
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert result.stderr.startswith("urblc: error: " + message)


@pytest.mark.parametrize("volts", ["0", "-3", "nan"])
def test_non_positive_voltage(volts):
    result = run("--voltage", volts)
    assert result.exit_code == 1
    assert result.stderr.startswith("urblc: error: --voltage must be a positive number of volts")
