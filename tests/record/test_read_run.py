"""The one reader of a run's CSV (``urblc plot`` and ``urblc view``): every refusal by its
message (``file:line: what was expected``), the metadata lines, and a cut-off last line."""

from __future__ import annotations

import io
import os

import numpy as np
import pytest

from urblc.errors import SpecError, UrblcError
from urblc.record import run_csv as run_csv_module
from urblc.record.csv import columns
from urblc.record.meta import header_lines, interrupted_line
from urblc.record.run_csv import HEADER, MAX_CSV_BYTES, CsvError, read_run
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import simulate

EXPECTED_HEADER = (
    "expected urblc's header row 'time [s],x [m],y [m],z [m],qx [1],qy [1],qz [1],qw [1],…'"
)


def csv_text(vehicle, traj) -> str:
    """What ``urblc.record.csv.write_csv`` writes (its header and rows, no metadata)."""
    head, table = columns(vehicle, traj)
    table = np.where(table == 0.0, 0.0, table)
    buf = io.StringIO()
    np.savetxt(buf, table, fmt="%.9g", delimiter=",", header=",".join(head), comments="")
    return buf.getvalue()


@pytest.fixture(scope="module")
def run_text(bluerov2):
    """A 1 s run's CSV text (11 rows) without metadata, and the same with it."""
    u = bluerov2.allocation.demand_to_command(np.array([0.4, 0, 0, 0, 0, 0.1]))
    text = csv_text(bluerov2, simulate(bluerov2, ConstantSource(u), 1.0))
    return text, "\n".join(header_lines(bluerov2)) + "\n" + text


def refused(path, message: str) -> None:
    with pytest.raises(UrblcError) as err:
        read_run(path)
    assert str(err.value) == f"{path}{message}"


def test_a_run_with_metadata_and_an_interruption(bluerov2, run_text, tmp_path):
    plain, with_meta = run_text
    path = tmp_path / "run.csv"
    path.write_text(with_meta + interrupted_line(0.95) + "\n")
    run = read_run(path)
    assert run.meta["vehicle"] == "bluerov2" and run.vehicle == "bluerov2"
    assert run.meta_lines == {"urblc": 1, "vehicle": 2, "vehicle_sha256": 3, "vehicle_source": 4}
    assert run.interrupted == pytest.approx(0.95) and run.warnings == ()
    assert run.head == plain.splitlines()[0].split(",")
    assert run.names[:3] == ["time", "x", "y"]
    assert run.table.shape == (11, len(run.head))
    assert run.lines.tolist() == list(range(6, 17))  # 4 metadata lines, the header, 11 rows
    plain_path = tmp_path / "plain.csv"
    plain_path.write_text(plain)
    old = read_run(plain_path)  # a CSV from before the metadata reads the same
    assert old.meta == {} and old.interrupted is None and old.vehicle is None
    assert np.array_equal(old.table, run.table)
    assert old.lines.tolist() == list(range(2, 13))


def test_windows_line_ends_a_byte_order_mark_and_blank_lines_are_read(run_text, tmp_path):
    plain, _ = run_text
    path = tmp_path / "dos.csv"
    path.write_bytes(b"\xef\xbb\xbf" + plain.replace("\n", "\r\n\r\n").encode())
    run = read_run(path)
    assert run.table.shape[0] == 11 and run.head[0] == "time [s]"


def test_missing_empty_and_binary_files(tmp_path):
    with pytest.raises(UrblcError, match=r"absent\.csv: CSV file not found"):
        read_run(tmp_path / "absent.csv")
    with pytest.raises(UrblcError, match=r"cannot read CSV \(Is a directory\)"):
        read_run(tmp_path)
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    refused(empty, f":1: {EXPECTED_HEADER}, found an empty file")
    comments = tmp_path / "comments.csv"
    comments.write_text("# vehicle: x\n# vehicle_sha256: y\n\n")
    refused(comments, f":4: {EXPECTED_HEADER}, found the end of the file")
    png = tmp_path / "image.csv"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    refused(png, ":1: expected UTF-8 text, found the byte 0x89 (a binary file?)")
    nul = tmp_path / "nul.csv"
    nul.write_bytes(HEADER[:-2].encode() + b"\n0,0,0,0,0,0,0,1\n\x00\x01\x02\n")
    refused(nul, ":3: expected text, found a NUL byte (a binary file?)")


def test_a_header_that_is_not_urblcs(tmp_path):
    cases = {
        "a,b\n1,2\n": f":1: {EXPECTED_HEADER}, found 'a,b'",
        "time [s],x [m],y [m]\n0,0,0\n": f":1: {EXPECTED_HEADER}: no column 'z [m]'",
        "time [s],x\n0,1\n": ":1: column 2 of the header: expected 'name [unit]', found 'x'",
        "time [s],x [m],y [m],z [m],qx [1],qy [1],qz [1],qw [1],x [m]\n": (
            ":1: expected each column once, found 'x [m]' twice"
        ),
    }
    for k, (text, message) in enumerate(cases.items()):
        path = tmp_path / f"head{k}.csv"
        path.write_text(text)
        refused(path, message)
    long = tmp_path / "long.csv"
    long.write_text("t" * 80 + "\n")
    refused(long, f":1: {EXPECTED_HEADER}, found '{'t' * 57}...'")


def test_no_rows_after_the_header(run_text, tmp_path):
    plain, with_meta = run_text
    header_only = tmp_path / "header.csv"
    header_only.write_text(plain.splitlines()[0] + "\n")
    refused(
        header_only,
        ":2: expected rows of numbers after the header (line 1), found the end of the file",
    )
    meta_header = tmp_path / "meta_header.csv"
    meta_header.write_text("\n".join(with_meta.splitlines()[:5]) + "\n")
    refused(
        meta_header,
        ":6: expected rows of numbers after the header (line 5), found the end of the file",
    )
    cut = tmp_path / "cut_first.csv"
    cut.write_text(plain.splitlines()[0] + "\n0,0.1,")
    refused(
        cut, ":2: expected rows of numbers after the header (line 1), found only a cut-off line"
    )


def test_rows_of_the_wrong_length_or_not_numbers(run_text, tmp_path):
    _, with_meta = run_text
    lines = with_meta.splitlines()
    n = len(lines[4].split(","))
    short = tmp_path / "short.csv"
    short.write_text("\n".join([*lines[:8], lines[8].rsplit(",", 1)[0], *lines[9:]]) + "\n")
    refused(short, f":9: expected {n} values (one per header column), found {n - 1}")
    extra = tmp_path / "extra.csv"
    extra.write_text("\n".join([*lines[:6], lines[6] + ",1", *lines[7:]]) + "\n")
    refused(extra, f":7: expected {n} values (one per header column), found {n + 1}")
    word = tmp_path / "word.csv"
    row = lines[10].split(",")
    row[1] = "abc"
    word.write_text("\n".join([*lines[:10], ",".join(row), *lines[11:]]) + "\n")
    refused(word, ":11: x [m]: expected a number, found 'abc'")
    underscore = tmp_path / "underscore.csv"
    row = lines[6].split(",")
    row[2] = "1_0"
    underscore.write_text("\n".join([*lines[:6], ",".join(row), *lines[7:]]) + "\n")
    refused(underscore, ":7: y [m]: expected a number, found '1_0'")


def test_a_bad_row_far_down_is_named_by_its_line(run_text, tmp_path, monkeypatch):
    """Rows are converted in chunks: the line number counts the file's lines, comments too."""
    monkeypatch.setattr(run_csv_module, "_CHUNK", 3)
    _, with_meta = run_text
    lines = with_meta.splitlines()
    lines.insert(8, "# a comment between rows")
    row = lines[13].split(",")
    row[5] = "?"
    lines[13] = ",".join(row)
    path = tmp_path / "far.csv"
    path.write_text("\n".join(lines) + "\n")
    refused(path, ":14: qy [1]: expected a number, found '?'")


def test_values_that_are_not_finite_times_that_go_back_and_quaternions(run_text, tmp_path):
    plain, _ = run_text
    head = plain.splitlines()[0]
    n = len(head.split(","))
    nan = tmp_path / "nan.csv"
    nan.write_text(head + "\n" + "\n".join([",".join(["nan"] * n)] * 3) + "\n")
    refused(nan, ":2: time [s]: expected a finite number, found nan")
    lines = plain.splitlines()
    row = lines[4].split(",")
    row[-1] = "inf"
    inf = tmp_path / "inf.csv"
    inf.write_text("\n".join([*lines[:4], ",".join(row), *lines[5:]]) + "\n")
    refused(inf, f":5: {head.split(',')[-1]}: expected a finite number, found inf")
    back = tmp_path / "back.csv"
    back.write_text("\n".join([*lines[:4], lines[2], *lines[5:]]) + "\n")
    refused(back, ":5: time [s]: expected a time after the row before's 0.2 s, found 0.1")
    row = lines[3].split(",")
    row[4:8] = ["0", "0", "0", "0.5"]  # qx, qy, qz, qw
    quat = tmp_path / "quat.csv"
    quat.write_text("\n".join([*lines[:3], ",".join(row), *lines[4:]]) + "\n")
    refused(quat, ":4: qx, qy, qz, qw: expected a unit quaternion, found one of length 0.5")


def test_a_last_line_cut_off_mid_write_is_left_out_with_a_warning(run_text, tmp_path):
    plain, with_meta = run_text
    path = tmp_path / "cut.csv"
    path.write_text(with_meta[: with_meta.rindex("\n") - 30])  # mid-row, no line end
    run = read_run(path)
    assert run.table.shape[0] == 10
    values = len(with_meta[with_meta.rindex("\n", 0, -1) + 1 : -31].split(","))
    assert run.warnings == (
        f"{path}:16: the last line is cut off ({values} of {len(run.head)} values, no line end);"
        " left it out: the run ends at 0.9 s",
    )
    # a whole last row with no line end is a row
    whole = tmp_path / "whole.csv"
    whole.write_text(plain.rstrip("\n"))
    assert read_run(whole).table.shape[0] == 11 and read_run(whole).warnings == ()
    # a short last row that has its line end was not cut off: refused
    ended = tmp_path / "ended.csv"
    ended.write_text(with_meta[: with_meta.rindex("\n") - 30] + "\n")
    refused(ended, f":16: expected {len(run.head)} values (one per header column), found {values}")
    # a cut-off interruption line is left out too; a malformed one that ends is refused
    stop = tmp_path / "stop.csv"
    stop.write_text(plain + "# interrupted: 0.9")
    assert read_run(stop).interrupted == pytest.approx(0.9)  # the number is whole
    stop.write_text(plain + "# interrupted: 0.")
    assert read_run(stop).interrupted == 0.0
    stop.write_text(plain + "# interrupted: ")
    run = read_run(stop)
    assert run.interrupted is None
    assert run.warnings == (f"{stop}:13: the last line is cut off ('# interrupted: '): left out",)
    stop.write_text(plain + "# interrupted: soon\n")
    refused(stop, ":13: interrupted: expected '<time> s', found 'soon'")


def test_a_huge_file_is_refused_unread_and_a_huge_line_too(tmp_path):
    huge = tmp_path / "huge.csv"
    with huge.open("wb") as out:  # sparse: no disk used
        out.write(HEADER.encode())
        out.truncate(MAX_CSV_BYTES + 1)
    assert os.path.getsize(huge) == MAX_CSV_BYTES + 1
    refused(
        huge,
        ": expected a run's CSV of at most 2 GB (2000000000 bytes), found 2000000001 bytes"
        " (fly it again with a longer --output-period, or cut it)",
    )
    wide = tmp_path / "wide.csv"
    wide.write_text(HEADER[:-2] + "\n" + "1," * 600_000 + "\n")
    refused(wide, ":2: expected lines of at most 1 MiB, found a longer one (not a run's CSV)")


def test_errors_carry_the_file_and_line():
    err = CsvError("run.csv", "x [m]", "expected a number, found 'a'", 7)
    assert isinstance(err, SpecError) and err.line == 7 and err.key == "x [m]"
    assert str(err) == "run.csv:7: x [m]: expected a number, found 'a'"
