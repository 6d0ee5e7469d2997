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
