"""docs/architecture.md's worked example holds: one module and one registration add a force
model to the schema, the compiler, the artifact, the summary and the run."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import push
import pytest
from builders import box_inertia, joint_xml, link_xml, write_vehicle

from urblc.compile.artifact import load, save
from urblc.compile.summary import format_summary, summary
from urblc.compile.vehicle import compile_path
from urblc.errors import SpecError
from urblc.models import register, registered, unregister
from urblc.runtime.commands import ConstantSource
from urblc.runtime.simulate import Timing, simulate

ROOT = Path(__file__).resolve().parents[2]
MASS, SIDE, DRAG, FORCE = 2.0, 0.1, 4.0, 3.0  # [kg], [m], ν A [N·s/m], [N]


@pytest.fixture
def with_push():
    register(push.MODEL)
    try:
        yield
    finally:
        unregister("push")


def overlay(tmp_path: Path, extra: dict) -> Path:
    """A neutrally buoyant cube with linear drag DRAG, no thrusters."""
    urdf = (
        '<robot name="c"><link name="base_link"/>'
        + link_xml("body", MASS, box_inertia(MASS, SIDE, SIDE, SIDE))
        + joint_xml("j", "base_link", "body")
        + "</robot>"
    )
    hydro = {
        "volume": MASS / 1000.0,
        "drag_area": SIDE * SIDE,
        "drag_coefficient": DRAG / (SIDE * SIDE),
        "rotational_drag": 0.1,
    }
    return write_vehicle(tmp_path, urdf, {"links": {"body": hydro}, **extra}, "cube")


def test_a_registered_model_flies_to_its_terminal_velocity(with_push, tmp_path):
    """m u̇ = F − D u: u(t) = F/D (1 − e^{−t D/m}), the push against the field's drag."""
    vehicle = compile_path(overlay(tmp_path, {"push": {"force": [FORCE, 0, 0]}}))
    assert [m.name for m in vehicle.models] == ["field", "push"]
    traj = simulate(vehicle, ConstantSource(np.zeros(0)), 3.0, Timing(0.01, 0.01, 0.1, 1e-8))
    tau = MASS / DRAG
    expected = FORCE / DRAG * (1 - np.exp(-traj.time / tau))
    np.testing.assert_allclose(traj.y[:, 0], expected, rtol=1e-5, atol=1e-7)
    assert abs(traj.y[:, 1:6]).max() < 1e-9  # pushed straight: no sway, no turn


def test_it_takes_part_in_the_artifact_and_the_summary(with_push, tmp_path):
    vehicle = compile_path(overlay(tmp_path, {"push": {"torque": [0, 0, 0.5]}}))
    save(vehicle, tmp_path / "cube.urblc")
    back = load(tmp_path / "cube.urblc")
    np.testing.assert_array_equal(back.params("push").wrench, [0, 0, 0, 0, 0, 0.5])
    assert "  push                force [0.0, 0.0, 0.0] N, torque [0.0, 0.0, 0.5] N·m" in (
        format_summary(back).splitlines()
    )
    assert summary(back)["force_models"] == ["field", "push"]
    assert summary(back)["push"] == [0, 0, 0, 0, 0, 0.5]


def test_its_keys_are_checked_by_file_and_line(with_push, tmp_path):
    path = overlay(tmp_path, {"push": {"force": [1, 2]}})
    with pytest.raises(SpecError, match=re.escape("push.force: expected 3 numbers [x, y, z]")):
        compile_path(path)


def test_unregistered_its_key_is_unknown(tmp_path):
    assert "push" not in [m.name for m in registered()]
    path = overlay(tmp_path, {"push": {"force": [1, 0, 0]}})
    with pytest.raises(SpecError, match=r"push: unknown key; valid keys here are: .*fossen"):
        compile_path(path)


def test_the_document_shows_this_module():
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", doc, re.S)
    source = (Path(__file__).parent / "push.py").read_text(encoding="utf-8")
    assert source in blocks, "docs/architecture.md must show tests/models/push.py as it is"
