"""A run from a build artifact does not pay for the URDF tools (yourdfpy, trimesh)."""

from __future__ import annotations

import subprocess
import sys

from urblc.compile.artifact import save


def test_run_from_artifact_imports_no_urdf_tools(bluerov2, tmp_path):
    artifact = tmp_path / "b.urblc"
    save(bluerov2, artifact)
    cmd = [sys.executable, "-X", "importtime", "-m", "urblc.cli", "run", "--vehicle",
           str(artifact), "--profile", "forward", "--duration", "1", "-o",
           str(tmp_path / "f.csv")]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
    imported = {line.split("|")[-1].strip() for line in proc.stderr.splitlines() if "|" in line}
    assert "pinocchio" in imported
    for heavy in ("yourdfpy", "trimesh", "scipy", "matplotlib", "rosbags"):
        assert heavy not in imported, f"{heavy} imported by a run from an artifact"


def test_loading_and_flying_an_artifact_needs_no_schema(bluerov2_fossen, tmp_path):
    """The force models keep their keys' pydantic models behind a function: an artifact
    loads and flies (every model of the bundled Fossen variant) without pydantic or YAML."""
    artifact = tmp_path / "f.urblc"
    save(bluerov2_fossen, artifact)
    code = (
        "import sys, numpy as np\n"
        "from urblc.compile.artifact import load\n"
        "from urblc.runtime.commands import ConstantSource\n"
        "from urblc.runtime.simulate import simulate\n"
        f"v = load({str(artifact)!r})\n"
        "assert [m.name for m in v.models] == ['field', 'surface', 'seabed', 'fossen']\n"
        "simulate(v, ConstantSource(np.full(6, 0.2)), 1.0)\n"
        "print(sorted(m for m in ('pydantic', 'yaml') if m in sys.modules))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert proc.stdout.strip() == "[]", proc.stdout
