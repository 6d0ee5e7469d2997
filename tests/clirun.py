"""Running the command line in-process, as the CLI tests do."""

from __future__ import annotations

import inspect
from pathlib import Path

from click.testing import CliRunner, Result

from urblc.cli import main


def make_runner() -> CliRunner:
    """A runner that keeps stderr apart (click < 8.2 needs ``mix_stderr=False``)."""
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)
    return CliRunner()


def invoke(*args: str | Path) -> Result:
    """``urblc ARGS`` in this process: its exit code, stdout and stderr apart."""
    return make_runner().invoke(main, [str(a) for a in args])
