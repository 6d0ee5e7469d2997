"""`urblc run --ros2` refuses what it cannot do in one line, before it flies or writes."""

from __future__ import annotations

import sys

import pytest
from clirun import invoke
from peer import needs_rclpy


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--namespace", "sim"], "--namespace needs --ros2"),
        (["--ros2", "--profile", "forward"], "--ros2 flies from ROS 2 topics: give no --profile"),
        (["--ros2", "--control", "tcp://127.0.0.1:9"], "give no --profile or --control"),
        (["--ros2", "--realtime", "0"], "--realtime must be a positive number (inf: as fast"),
        (["--ros2", "--wait", "-1"], "--wait must be 0 or a positive number of seconds, got -1"),
        (["--ros2", "--duration", "nan"], "duration must be a positive number of seconds"),
    ],
)
def test_bad_options(args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("run", *args)
    assert result.exit_code == 1, result.output
    assert result.stderr.startswith("urblc: error: ") and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_without_rclpy_it_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "rclpy", None)  # as if the wheels were not installed
    result = invoke("run", "--ros2")
    assert result.exit_code == 1
    assert result.stderr.startswith(
        "urblc: error: ROS 2 (rclpy and its messages) is not installed: pip install 'urblc[ros2]' ("
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.ros2
@needs_rclpy
def test_bad_namespace(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "roslog"))
    result = invoke("run", "--ros2", "--namespace", "two words", "--wait", "0")
    assert result.exit_code == 1, result.output
    assert result.stderr.startswith("urblc: error: --namespace 'two words': not a ROS 2 namespace")
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "live.csv").exists()
