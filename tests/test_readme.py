"""Every command of the README's first code block runs as written in an empty folder.

The block is the first thing a new user copies after `pip install .`: it must not name
files that exist only in a checkout, nor files the user has not made yet, except those
an earlier line of the same block writes (`urblc init my_rov`, `forward.csv`, ...). The
commands that need a live controller are in a second block and are not run here.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner

from urblc.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def first_block() -> list[list[str]]:
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## What you can do") :]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block is not None
    commands = []
    for line in block.group(1).splitlines():
        words = shlex.split(line, comments=True)
        if words and words[1:2] != ["<command>"]:
            assert words[0] == "urblc", line
            commands.append(words[1:])
    return commands


def test_the_block_names_no_checkout_paths():
    for words in first_block():
        for word in words:
            assert not word.startswith(("vehicles/", "urdf/", "tests/", "./")), words


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_every_command_runs_in_an_empty_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    for words in first_block():
        result = runner.invoke(main, words)
        assert result.exit_code == 0, (words, result.output)
    written = {p.name for p in tmp_path.iterdir()}
    for name in ("forward.csv", "forward.png", "forward.html", "bluerov2.html", "report.html"):
        assert name in written
    assert (tmp_path / "my_rov" / "vehicle.yaml").is_file() and "my_rov.urblc" in written
