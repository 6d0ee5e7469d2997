"""Which vehicle flew a run: the digest and the metadata lines of a run's CSV."""

from __future__ import annotations

import numpy as np
from builders import replace_params

from urblc.compile.artifact import load, save
from urblc.record.meta import header_lines, interrupted_line, read_meta, vehicle_digest


def test_the_digest_survives_the_artifact_and_tells_vehicles_apart(
    bluerov2, bluerov2_urbl, bluerov2_fossen, tmp_path
):
    save(bluerov2, tmp_path / "v.urblc")
    assert vehicle_digest(load(tmp_path / "v.urblc")) == vehicle_digest(bluerov2)
    digests = {vehicle_digest(v) for v in (bluerov2, bluerov2_urbl, bluerov2_fossen)}
    assert len(digests) == 3
    field = bluerov2.params("field")
    nudged = replace_params(bluerov2, "field", field._replace(damping=field.damping * (1 + 1e-12)))
    assert vehicle_digest(nudged) != vehicle_digest(bluerov2)


def test_metadata_lines_read_back_and_stop_at_the_header(bluerov2, tmp_path):
    path = tmp_path / "run.csv"
    rows = "time [s],x [m]\n0,1\n# not: metadata\n"
    path.write_text("\n".join(header_lines(bluerov2)) + "\n" + rows + interrupted_line(2.5) + "\n")
    meta = read_meta(path)
    assert meta["vehicle"] == "bluerov2"
    assert meta["vehicle_sha256"] == vehicle_digest(bluerov2)
    assert set(meta) == {"urblc", "vehicle", "vehicle_sha256", "vehicle_source"}
    assert interrupted_line(2.5) == "# interrupted: 2.500000 s"
    assert np.isfinite(float(interrupted_line(2.5).split()[2]))


def test_a_file_without_metadata_has_none(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("time [s],x [m]\n0,1\n")
    assert read_meta(path) == {}
    (tmp_path / "empty.csv").write_text("")
    assert read_meta(tmp_path / "empty.csv") == {}
