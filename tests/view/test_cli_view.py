"""``urblc view`` and ``urblc plot`` on a run's CSV from the command line: a bad CSV is one
line ``urblc: error: file:line: ...`` and exit 1 with nothing written; the vehicle shown is
the one the CSV's metadata names."""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import Result
from clirun import invoke

from urblc.bundled import vehicle_path
from urblc.compile.vehicle import compile_path
from urblc.record.csv import columns
from urblc.record.meta import header_lines, interrupted_line, vehicle_digest
from urblc.record.run_csv import MAX_CSV_BYTES
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import simulate
from urblc.view.html import page_data

HEADER_ROW = "'time [s],x [m],y [m],z [m],qx [1],qy [1],qz [1],qw [1],…'"
FLEW_IT = "give the vehicle that flew it with --vehicle"


def one_line_error(result: Result) -> str:
    """Exit 1, nothing on stdout, one ``urblc: error:`` line on stderr: that line's text."""
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(
        result.exception
    )
    assert result.exit_code == 1, (result.exit_code, result.output)
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("urblc: error: "), result.stderr
    return lines[0][len("urblc: error: ") :]


def run_text(vehicle, duration: float = 1.0) -> str:
    """The CSV text ``urblc.record.csv.write_csv`` writes for a short run (no metadata)."""
    u = vehicle.allocation.demand_to_command(np.array([0.4, 0.1, 0, 0, 0, 0.2]))
    head, table = columns(vehicle, simulate(vehicle, ConstantSource(u), duration))
    table = np.where(table == 0.0, 0.0, table)
    buf = io.StringIO()
    np.savetxt(buf, table, fmt="%.9g", delimiter=",", header=",".join(head), comments="")
    return buf.getvalue()


def with_meta(vehicle, text: str) -> str:
    return "\n".join(header_lines(vehicle)) + "\n" + text


@pytest.fixture(scope="module")
def plain(bluerov2) -> str:
    return run_text(bluerov2)


@pytest.fixture(scope="module")
def urbl_run(bluerov2_urbl) -> str:
    """A run of bluerov2/urbl with its metadata, interrupted at 0.95 s."""
    return with_meta(bluerov2_urbl, run_text(bluerov2_urbl)) + interrupted_line(0.95) + "\n"


def bad_files(folder: Path, plain: str) -> dict[str, tuple[Path, str]]:
    """Each kind of bad CSV: its file and the message after ``urblc: error: ``."""
    head = plain.splitlines()[0]
    rows = plain.splitlines()[1:]
    n = len(head.split(","))
    short = rows[3].rsplit(",", 1)[0]
    cases = {
        "empty": ("", f":1: expected urblc's header row {HEADER_ROW}, found an empty file"),
        "header only": (
            head + "\n",
            ":2: expected rows of numbers after the header (line 1), found the end of the file",
        ),
        "cut off in the header": (
            head[:50],
            ":1: column 8 of the header: expected 'name [unit]', found 'qw'",
        ),
        "all NaN": (
            head + "\n" + "\n".join([",".join(["nan"] * n)] * 4) + "\n",
            ":2: time [s]: expected a finite number, found nan",
        ),
        "not urblc's": (
            "a,b,c\n1,2,3\n",
            f":1: expected urblc's header row {HEADER_ROW}, found 'a,b,c'",
        ),
        "wrong length": (
            "\n".join([head, *rows[:3], short, *rows[4:]]) + "\n",
            f":5: expected {n} values (one per header column), found {n - 1}",
        ),
    }
    files = {}
    for name, (text, message) in cases.items():
        path = folder / (name.replace(" ", "_").replace("'", "") + ".csv")
        path.write_text(text)
        files[name] = (path, f"{path}{message}")
    binary = folder / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    files["binary"] = (binary, f"{binary}:1: expected text, found a NUL byte (a binary file?)")
    huge = folder / "huge.csv"
    with huge.open("wb") as out:
        out.write(plain[:4096].encode())
        out.truncate(MAX_CSV_BYTES + 5)  # sparse
    files["huge"] = (
        huge,
        f"{huge}: expected a run's CSV of at most 2 GB (2000000000 bytes), found 2000000005 "
        "bytes (fly it again with a longer --output-period, or cut it)",
    )
    return files


KINDS = ["empty", "header only", "cut off in the header", "all NaN", "not urblc's"]
KINDS += ["wrong length", "binary", "huge"]


@pytest.mark.parametrize("command", ["view", "plot"])
@pytest.mark.parametrize("kind", KINDS)
def test_a_bad_csv_is_one_line_and_nothing_is_written(command, kind, plain, tmp_path):
    path, message = bad_files(tmp_path, plain)[kind]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert one_line_error(invoke(command, path)) == message
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("command", ["view", "plot"])
def test_a_last_line_cut_off_mid_write_is_left_out_with_a_warning(command, plain, tmp_path):
    path = tmp_path / "cut.csv"
    path.write_text(plain[:-25])
    result = invoke(command, path)
    assert result.exit_code == 0, result.output
    suffix = ".html" if command == "view" else ".png"
    assert result.stdout == f"wrote {path.with_suffix(suffix)}\n"
    values = len(plain[plain.rindex("\n", 0, -1) + 1 : -25].split(","))
    n = len(plain.splitlines()[0].split(","))
    warning = (
        f"{path}:12: the last line is cut off ({values} of {n} values, no line end); left it "
        "out: the run ends at 0.9 s"
    )
    assert result.stderr == f"urblc: warning: {warning}\n"
    if command == "view":
        data = page_data(path.with_suffix(".html").read_text())
        assert data["notes"] == [warning] and len(data["trajectory"]["time"]) == 10


# ------------------------------------------------------------------ the vehicle of a run


def test_the_view_shows_the_vehicle_that_flew_the_run(bluerov2_urbl, urbl_run, tmp_path):
    path = tmp_path / "urbl.csv"
    path.write_text(urbl_run)
    result = invoke("view", path)
    assert result.exit_code == 0 and result.stderr == "", result.output
    data = page_data(path.with_suffix(".html").read_text())
    assert data["vehicle"]["name"] == "bluerov2-urbl"  # not the default bluerov2
    assert data["vehicle"]["mass"] == pytest.approx(bluerov2_urbl.mass)
    assert data["trajectory"]["interrupted"] == pytest.approx(0.95)
    assert "(interrupted at 0.95 s)</title>" in path.with_suffix(".html").read_text()
    # given, the same vehicle is accepted
    out = tmp_path / "given.html"
    assert invoke("view", path, "--vehicle", "bluerov2/urbl", "-o", out).exit_code == 0
    assert page_data(out.read_text())["vehicle"]["name"] == "bluerov2-urbl"


def test_another_vehicle_given_is_refused(bluerov2, bluerov2_urbl, urbl_run, tmp_path):
    path = tmp_path / "urbl.csv"
    path.write_text(urbl_run)
    flown, given = vehicle_digest(bluerov2_urbl), vehicle_digest(bluerov2)
    assert one_line_error(invoke("view", path, "--vehicle", "bluerov2")) == (
        f"{path}:3: vehicle_sha256: this run was flown by vehicle bluerov2-urbl "
        f"({flown[:12]}…), not by vehicle bluerov2 ({given[:12]}…); view it with the "
        "vehicle that flew it"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["urbl.csv"]


def test_a_vehicle_file_gone_or_changed_is_refused(tmp_path, urbl_run):
    """The run's vehicle_source no longer there, or compiling to another vehicle."""
    folder = tmp_path / "rov"
    folder.mkdir()
    bundled = vehicle_path("bluerov2/urbl")
    urdf = (bundled.parent / "../../urdf/bluerov2.urdf").resolve()
    overlay = folder / "urbl.yaml"
    overlay.write_text(re.sub(r"(?m)^urdf: .*$", f"urdf: {urdf}", bundled.read_text()))
    vehicle = compile_path(overlay)
    csv = tmp_path / "run.csv"
    csv.write_text(with_meta(vehicle, run_text(vehicle, 0.5)))
    assert invoke("view", csv).exit_code == 0  # as flown: fine
    digest = vehicle_digest(vehicle)
    overlay.write_text(overlay.read_text().replace("density: 1000.0", "density: 1025.0", 1))
    changed = vehicle_digest(compile_path(overlay))
    assert one_line_error(invoke("view", csv, "-o", tmp_path / "x.html")) == (
        f"{csv}:3: vehicle_sha256: {overlay.resolve()} compiles to bluerov2-urbl "
        f"({changed[:12]}…), not to the vehicle that flew this run (bluerov2-urbl, "
        f"{digest[:12]}…): it has changed since, or the run flew a build artifact of it "
        f"(urblc build); {FLEW_IT}"
    )
    overlay.unlink()
    assert one_line_error(invoke("view", csv, "-o", tmp_path / "x.html")) == (
        f"{csv}:4: vehicle_source: the file of vehicle bluerov2-urbl, {overlay.resolve()}, no "
        f"longer exists; {FLEW_IT}"
    )
    assert not (tmp_path / "x.html").exists()
    # the CSV's own vehicle, given: fine; the plot needs no vehicle file
    out = tmp_path / "given.html"
    assert invoke("view", csv, "--vehicle", "bluerov2/urbl", "-o", out).exit_code == 0
    assert invoke("plot", csv).exit_code == 0


def test_metadata_that_does_not_say_where_or_what(bluerov2, plain, tmp_path):
    lines = header_lines(bluerov2)
    nowhere = tmp_path / "nowhere.csv"
    nowhere.write_text("\n".join([*lines[:3], "# vehicle_source: "]) + "\n" + plain)
    assert one_line_error(invoke("view", nowhere)) == (
        f"{nowhere}:4: vehicle_source: expected the file of vehicle bluerov2, found none; "
        + FLEW_IT
    )
    garbled = tmp_path / "garbled.csv"
    garbled.write_text("\n".join([*lines[:2], "# vehicle_sha256: 12ab", lines[3]]) + "\n" + plain)
    assert one_line_error(invoke("view", garbled)) == (
        f"{garbled}:3: vehicle_sha256: expected 64 hex digits, found '12ab'"
    )


def test_a_csv_without_metadata_views_as_before(bluerov2, plain, tmp_path):
    """Older CSVs: the default vehicle, or the one given (checked by its thrusters)."""
    path = tmp_path / "old.csv"
    path.write_text(plain)
    assert invoke("view", path).exit_code == 0
    data = page_data(path.with_suffix(".html").read_text())
    assert data["vehicle"]["name"] == "bluerov2" and data["trajectory"]["interrupted"] is None
    out = tmp_path / "fossen.html"
    assert invoke("view", path, "--vehicle", "bluerov2/fossen", "-o", out).exit_code == 0
    assert page_data(out.read_text())["vehicle"]["name"] == "bluerov2-fossen"
    assert invoke("plot", path).exit_code == 0 and path.with_suffix(".png").exists()


def test_a_run_flown_from_an_artifact_views_with_that_artifact(tmp_path):
    """The CSV names the build artifact that flew it (a lumped one here, which no overlay
    compiles to), so `urblc view run.csv` needs no --vehicle."""
    artifact, csv, page = tmp_path / "l.urblc", tmp_path / "l.csv", tmp_path / "l.html"
    assert invoke("build", "bluerov2", "--lumped", "-o", artifact).exit_code == 0
    flown = invoke(
        "run", "--vehicle", artifact, "--profile", "forward", "--duration", "2", "-o", csv
    )
    assert flown.exit_code == 0, flown.output
    assert f"# vehicle_source: {artifact.resolve()}" in csv.read_text().splitlines()[:4]
    result = invoke("view", csv, "-o", page)
    assert result.exit_code == 0, result.output
    assert page_data(page.read_text(encoding="utf-8"))["vehicle"]["name"] == "bluerov2"
