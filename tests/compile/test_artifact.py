"""The build artifact: a lossless round trip, and clean ``ArtifactError``s for bad files.

Cases marked ``xfail(strict=True)`` describe what a user *should* see where the current
behaviour is wrong; the reason says what happens today.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from urblc.compile.artifact import VERSION, load, save
from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import ArtifactError
from urblc.models.propeller.params import ThrusterParams

TIGHT = {"rtol": 0, "atol": 1e-15}


def npy_bytes() -> bytes:
    """A plain ``.npy`` file (what ``np.save`` writes): numpy reads it, urblc must not."""
    buffer = io.BytesIO()
    np.save(buffer, np.arange(3.0))
    return buffer.getvalue()


NPY_BYTES = npy_bytes()


@pytest.fixture(scope="module")
def artifact(bluerov2: CompiledVehicle, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("artifact") / "bluerov2.urblc"
    save(bluerov2, path)
    return path


@pytest.fixture(scope="module")
def loaded(artifact: Path) -> CompiledVehicle:
    return load(artifact)


@pytest.fixture(scope="module")
def arrays(artifact: Path) -> dict[str, np.ndarray]:
    with np.load(artifact, allow_pickle=False) as npz:
        return {key: npz[key] for key in npz.files}


def rewrite(path: Path, arrays: dict[str, np.ndarray], **changes) -> Path:
    """Write ``arrays`` as an npz at ``path``; a change of ``None`` drops that array."""
    out = dict(arrays)
    for key, value in changes.items():
        if value is None:
            out.pop(key)
        else:
            out[key] = value
    with path.open("wb") as f:
        np.savez(f, **out)
    return path


def header(arrays: dict[str, np.ndarray]) -> dict:
    return json.loads(str(arrays["header"]))


def with_header(arrays: dict[str, np.ndarray], **fields) -> np.ndarray:
    return np.array(json.dumps({**header(arrays), **fields}, sort_keys=True))


# --- round trip ---------------------------------------------------------------------------------


def test_artifact_is_a_zip_without_pickles(artifact: Path, arrays: dict[str, np.ndarray]) -> None:
    assert artifact.read_bytes()[:4] == b"PK\x03\x04"
    assert all(a.dtype != object for a in arrays.values())
    head = header(arrays)
    assert head["format"] == "urblc-artifact"
    assert head["version"] == VERSION


def test_round_trip_scalars_and_names(bluerov2: CompiledVehicle, loaded: CompiledVehicle) -> None:
    assert loaded.name == bluerov2.name
    assert loaded.description == bluerov2.description
    assert loaded.mass == bluerov2.mass
    assert loaded.fluid_density == bluerov2.fluid_density
    assert loaded.gravity == bluerov2.gravity
    assert (loaded.run.step, loaded.run.control_period, loaded.run.output_period) == (
        bluerov2.run.step,
        bluerov2.run.control_period,
        bluerov2.run.output_period,
    )
    assert loaded.thruster_names == bluerov2.thruster_names
    assert [link.name for link in loaded.links] == [link.name for link in bluerov2.links]
    assert loaded.unmodelled_links == bluerov2.unmodelled_links
    assert loaded.source == bluerov2.source
    assert loaded.profiles_dir == bluerov2.profiles_dir
    assert loaded.urdf_text == bluerov2.urdf_text
    assert loaded.volume == pytest.approx(bluerov2.volume, rel=1e-15)
    assert loaded.net_buoyancy == pytest.approx(bluerov2.net_buoyancy, rel=1e-12)


@pytest.mark.parametrize(
    "attr",
    [
        "cg",
        "thruster_axes",
        "thruster_positions",
        "run.initial_position",
        "run.initial_rpy",
        "cb",
    ],
)
def test_round_trip_arrays(bluerov2: CompiledVehicle, loaded: CompiledVehicle, attr: str) -> None:
    expected, actual = bluerov2, loaded
    for part in attr.split("."):
        expected, actual = getattr(expected, part), getattr(actual, part)
    assert actual.shape == expected.shape
    np.testing.assert_allclose(actual, expected, **TIGHT)


def test_round_trip_thruster_params(bluerov2: CompiledVehicle, loaded: CompiledVehicle) -> None:
    for name in ThrusterParams.FIELDS:
        np.testing.assert_array_equal(
            getattr(loaded.thrusters, name), getattr(bluerov2.thrusters, name), err_msg=name
        )


def test_round_trip_link_fields(bluerov2: CompiledVehicle, loaded: CompiledVehicle) -> None:
    for a, b in zip(loaded.links, bluerov2.links, strict=True):
        assert (a.name, a.mass, a.volume, a.rotational_drag) == (
            b.name,
            b.mass,
            b.volume,
            b.rotational_drag,
        )
        np.testing.assert_array_equal(a.drag, b.drag)
        np.testing.assert_array_equal(a.com, b.com)
        np.testing.assert_array_equal(a.cob, b.cob)


def test_round_trip_allocation(bluerov2: CompiledVehicle, loaded: CompiledVehicle) -> None:
    np.testing.assert_allclose(loaded.allocation.matrix, bluerov2.allocation.matrix, **TIGHT)
    assert loaded.allocation.rank == bluerov2.allocation.rank == 6
    np.testing.assert_allclose(
        loaded.allocation.wrench_max, bluerov2.allocation.wrench_max, rtol=1e-14
    )


def test_round_trip_model(bluerov2: CompiledVehicle, loaded: CompiledVehicle) -> None:
    a, b = loaded.model, bluerov2.model
    assert (a.nq, a.nv, a.njoints, a.nframes) == (b.nq, b.nv, b.njoints, b.nframes)
    assert list(a.names) == list(b.names)
    for ia, ib in zip(a.inertias, b.inertias, strict=True):
        assert ia.mass == pytest.approx(ib.mass, rel=1e-15, abs=1e-300)
        np.testing.assert_allclose(ia.lever, ib.lever, **TIGHT)
        np.testing.assert_allclose(ia.inertia, ib.inertia, rtol=0, atol=1e-18)
    for pa, pb in zip(a.jointPlacements, b.jointPlacements, strict=True):
        np.testing.assert_allclose(pa.homogeneous, pb.homogeneous, **TIGHT)
    np.testing.assert_array_equal(a.gravity.linear, b.gravity.linear)


def test_save_load_save_is_byte_stable(
    loaded: CompiledVehicle, artifact: Path, tmp_path: Path
) -> None:
    again = tmp_path / "again.urblc"
    save(loaded, again)
    with np.load(artifact) as first, np.load(again) as second:
        assert sorted(first.files) == sorted(second.files)
        for key in first.files:
            np.testing.assert_array_equal(first[key], second[key], err_msg=key)


def test_save_leaves_no_temp_file(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    save(bluerov2, tmp_path / "v.urblc")
    assert [p.name for p in tmp_path.iterdir()] == ["v.urblc"]


# --- bad files ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "version",
    [
        pytest.param(4, id="from-before-the-force-model-registry"),
        pytest.param(VERSION + 1, id="newer"),
    ],
)
def test_other_version_says_rebuild(
    arrays: dict[str, np.ndarray], tmp_path: Path, version: int
) -> None:
    path = rewrite(tmp_path / "old.urblc", arrays, header=with_header(arrays, version=version))
    message = (
        f"{path}: artifact format version {version} is from another urblc (this one reads "
        f"version {VERSION}); rebuild it with `urblc build`"
    )
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


def test_missing_version_says_rebuild(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    head = header(arrays)
    del head["version"]
    path = rewrite(tmp_path / "nov.urblc", arrays, header=np.array(json.dumps(head)))
    with pytest.raises(ArtifactError, match=re.escape("rebuild it with `urblc build`")):
        load(path)


def test_other_format_is_not_an_artifact(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    path = rewrite(tmp_path / "x.urblc", arrays, header=with_header(arrays, format="other-tool"))
    with pytest.raises(
        ArtifactError, match="^" + re.escape(f"{path}: not a urblc build artifact") + "$"
    ):
        load(path)


@pytest.mark.parametrize("keep", [0, 10, 4096, 0.5, -100, -22, -1], ids=str)
def test_truncated_artifact(artifact: Path, tmp_path: Path, keep: float) -> None:
    data = artifact.read_bytes()
    n = (
        int(len(data) * keep)
        if isinstance(keep, float)
        else (keep if keep >= 0 else len(data) + keep)
    )
    path = tmp_path / "cut.urblc"
    path.write_bytes(data[:n])
    with pytest.raises(
        ArtifactError, match="^" + re.escape(f"{path}: not a urblc build artifact (")
    ):
        load(path)


def test_corrupted_bytes_inside(artifact: Path, tmp_path: Path) -> None:
    data = bytearray(artifact.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)
    path = tmp_path / "bitrot.urblc"
    path.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match=re.escape(f"{path}: ") + ".*CRC"):
        load(path)


def test_random_bytes(tmp_path: Path) -> None:
    path = tmp_path / "noise.urblc"
    path.write_bytes(np.random.default_rng(1).bytes(300))
    with pytest.raises(ArtifactError, match="^" + re.escape(f"{path}: not a urblc build artifact")):
        load(path)


def test_not_found(tmp_path: Path) -> None:
    path = tmp_path / "nope.urblc"
    with pytest.raises(
        ArtifactError, match="^" + re.escape(f"{path}: build artifact not found") + "$"
    ):
        load(path)


def test_object_array_is_refused_not_unpickled(
    arrays: dict[str, np.ndarray], tmp_path: Path
) -> None:
    path = rewrite(tmp_path / "pickle.urblc", arrays, header=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ArtifactError, match=r"not a urblc build artifact \(.*allow_pickle"):
        load(path)


@pytest.mark.parametrize(
    ("changes", "detail"),
    [
        pytest.param({"model.field.damping": None}, "'model.field.damping'", id="missing-array"),
        pytest.param({"model": np.array("garbage")}, ".*", id="garbage-model"),
        pytest.param({"header": np.array("{not json")}, ".*", id="header-not-json"),
        pytest.param({"link_table": np.zeros((3, 18))}, ".*", id="link-table-wrong-length"),
        pytest.param({"cg": np.array("abc")}, ".*", id="cg-not-numbers"),
    ],
)
def test_corrupted_content(
    arrays: dict[str, np.ndarray], tmp_path: Path, changes: dict, detail: str
) -> None:
    path = rewrite(tmp_path / "bad.urblc", arrays, **changes)
    prefix = re.escape(f"{path}: corrupted urblc build artifact (")
    with pytest.raises(ArtifactError, match="^" + prefix + detail + r"\)$") as err:
        load(path)
    assert "\n" not in str(err.value)


def test_missing_scalar_in_header(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    head = header(arrays)
    del head["scalars"]["mass"]
    path = rewrite(tmp_path / "bad.urblc", arrays, header=np.array(json.dumps(head)))
    with pytest.raises(ArtifactError, match=re.escape("corrupted urblc build artifact ('mass')")):
        load(path)


def test_header_not_an_object(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    path = rewrite(tmp_path / "bad.urblc", arrays, header=np.array(json.dumps([1, 2])))
    with pytest.raises(
        ArtifactError, match="^" + re.escape(f"{path}: not a urblc build artifact") + "$"
    ):
        load(path)


def test_foreign_npz_is_not_an_artifact(tmp_path: Path) -> None:
    path = tmp_path / "foreign.urblc"
    with path.open("wb") as f:
        np.savez(f, a=np.arange(3))
    message = f"{path}: not a urblc build artifact (no urblc header)"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


def test_inconsistent_thruster_arrays(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    path = rewrite(tmp_path / "bad.urblc", arrays, thruster_lag=np.full(2, 0.1))
    detail = "thruster_lag is float64 (2,), expected numbers (6,)"
    message = f"{path}: corrupted urblc build artifact ({detail})"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


@pytest.mark.parametrize(
    "content",
    [
        pytest.param(np.random.default_rng(1).bytes(300), id="random-bytes"),
        pytest.param(b"name: testbot\nurdf: bluerov2.urdf\n", id="yaml-text"),
        pytest.param(b"", id="empty"),
        pytest.param(b"PK\x03\x04", id="zip-magic-only"),
        pytest.param(NPY_BYTES, id="npy-not-npz"),
    ],
)
def test_not_a_zip_message(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "vehicle.urblc"
    path.write_bytes(content)
    message = f"{path}: not a urblc build artifact (not a zip/.npz file)"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


def test_truncated_artifact_message(artifact: Path, tmp_path: Path) -> None:
    data = artifact.read_bytes()
    path = tmp_path / "cut.urblc"
    path.write_bytes(data[: len(data) // 2])
    message = f"{path}: not a urblc build artifact (not a zip/.npz file)"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


def with_scalar(arrays: dict[str, np.ndarray], **fields) -> np.ndarray:
    head = header(arrays)
    head["scalars"] = {**head["scalars"], **fields}
    return np.array(json.dumps(head, sort_keys=True))


@pytest.mark.parametrize(
    ("changes", "detail"),
    [
        pytest.param(
            lambda a: {"model.field.damping": np.zeros(2)},
            "model.field.damping is float64 (2,), expected numbers (6, 6)",
            id="damping-wrong-shape",
        ),
        pytest.param(
            lambda a: {"model.field.buoyancy": np.zeros(2)},
            "model.field.buoyancy is float64 (2,), expected numbers (6, 3)",
            id="buoyancy-wrong-shape",
        ),
        pytest.param(
            lambda a: {"initial_position": np.zeros(2)},
            "initial_position is float64 (2,), expected numbers (3,)",
            id="initial-position-2",
        ),
        pytest.param(
            lambda a: {"initial_rpy": np.zeros(4)},
            "initial_rpy is float64 (4,), expected numbers (3,)",
            id="initial-rpy-4",
        ),
        pytest.param(
            lambda a: {"thruster_lag": np.array(["a"] * 6)},
            "thruster_lag is <U1 (6,), expected numbers (6,)",
            id="thruster-strings",
        ),
        pytest.param(
            lambda a: {"thruster_axes": np.zeros((6, 3), dtype=bool)},
            "thruster_axes is bool (6, 3), expected numbers (6, 3)",
            id="thruster-axes-booleans",
        ),
        pytest.param(
            lambda a: {"cg": np.array([0.0, np.nan, 0.0])},
            "cg has non-finite values",
            id="cg-nan",
        ),
        pytest.param(
            lambda a: {"model.field.damping": np.full((6, 6), np.inf)},
            "model.field.damping has non-finite values",
            id="damping-inf",
        ),
        pytest.param(
            lambda a: {"header": with_scalar(a, step="abc")},
            "header scalar step is 'abc', expected a number",
            id="header-step-string",
        ),
        pytest.param(
            lambda a: {"header": with_scalar(a, mass=True)},
            "header scalar mass is True, expected a number",
            id="header-mass-boolean",
        ),
        pytest.param(
            lambda a: {"header": with_header(a, profiles_dir=5)},
            "header profiles_dir is 5, expected text",
            id="header-profiles-dir-int",
        ),
        pytest.param(
            lambda a: {"header": with_header(a, name=None)},
            "header name is None, expected text",
            id="header-name-null",
        ),
        pytest.param(
            lambda a: {"header": with_header(a, unmodelled_links=[1])},
            "header unmodelled_links must be a list of names",
            id="header-unmodelled-links-numbers",
        ),
        pytest.param(
            lambda a: {"header": with_header(a, thruster_names="t1t2t3")},
            "header thruster_names must be a list of names",
            id="header-thruster-names-a-string",
        ),
    ],
)
def test_inconsistent_arrays_and_header(
    arrays: dict[str, np.ndarray], tmp_path: Path, changes, detail: str
) -> None:
    path = rewrite(tmp_path / "bad.urblc", arrays, **changes(arrays))
    message = f"{path}: corrupted urblc build artifact ({detail})"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(path)


def test_round_trip_every_force_model(bluerov2_fossen: CompiledVehicle, tmp_path: Path) -> None:
    path = tmp_path / "fossen.urblc"
    save(bluerov2_fossen, path)
    back = load(path)
    names = [m.name for m in back.models]
    assert names == [m.name for m in bluerov2_fossen.models]
    assert names == ["field", "surface", "seabed", "fossen"]
    for mine, theirs in zip(back.models, bluerov2_fossen.models, strict=True):
        assert mine.model is theirs.model
        for key, value in theirs.params._asdict().items():
            np.testing.assert_array_equal(getattr(mine.params, key), value)


def test_an_unknown_force_model_says_rebuild(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    path = rewrite(tmp_path / "x.urblc", arrays, header=with_header(arrays, models=["tether"]))
    with pytest.raises(
        ArtifactError,
        match=re.escape(f"{path}: built with a force model 'tether' this urblc does not have"),
    ):
        load(path)


def test_fossen_arrays_missing_is_a_corrupted_artifact(
    bluerov2_fossen: CompiledVehicle, tmp_path: Path
) -> None:
    path = tmp_path / "fossen.urblc"
    save(bluerov2_fossen, path)
    with np.load(path, allow_pickle=False) as npz:
        arrays = {key: npz[key] for key in npz.files if key != "model.fossen.added_mass"}
    broken = tmp_path / "broken.urblc"
    with broken.open("wb") as out:
        np.savez(out, **arrays)
    with pytest.raises(
        ArtifactError, match=r"corrupted urblc build artifact .*model\.fossen\.added_mass"
    ):
        load(broken)
