"""Shared fixtures: the bundled BlueROV2, compiled once per session."""

from __future__ import annotations

import pytest

from urblc.bundled import vehicle_path
from urblc.compile.vehicle import CompiledVehicle, compile_path


@pytest.fixture(scope="session")
def bluerov2() -> CompiledVehicle:
    return compile_path(vehicle_path())


@pytest.fixture(scope="session")
def bluerov2_fossen() -> CompiledVehicle:
    return compile_path(vehicle_path("bluerov2/fossen"))


@pytest.fixture(scope="session")
def bluerov2_urbl() -> CompiledVehicle:
    """The paper's model (the variant bluerov2/urbl: its parts, field drag, 5 ballast weights)."""
    return compile_path(vehicle_path("bluerov2/urbl"))
