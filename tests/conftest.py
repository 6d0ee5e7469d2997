"""Shared fixtures: the bundled BlueROV2, compiled once per session."""

from __future__ import annotations

import os

import pytest

# Runs fly the numpy reference path unless a test asks for the compiled engine: each new set
# of force models costs the compiled engine ~10 s of compiling once (then cached), and most
# tests fly short runs of many small vehicles. tests/runtime/test_compiled.py and
# test_batch.py fly both engines and hold them equal; a run in CI may set URBLC_ENGINE=auto.
os.environ.setdefault("URBLC_ENGINE", "numpy")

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
