"""A controller that cannot be reached at the start is an error, not a drifting run.

``wait_linked`` (the API) and ``urblc run --control URL --wait SECONDS`` (the CLI): name
not resolved, refused, unreachable or no hello for longer than the wait -> one line and
exit 1, nothing written. Once linked, a later drop keeps hold-then-zero.
"""

from __future__ import annotations

import csv
import inspect
import logging
import math
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from linkfakes import NAMES, TIMEOUT, Controller, ModelicaNode, free_port, wait_for

from urblc.cli import main
from urblc.errors import UrblcError
from urblc.link.client import TcpClientSource
from urblc.link.modelica import ModelicaBridgeSource

REAL_GETADDRINFO = socket.getaddrinfo


@pytest.fixture
def unresolvable(monkeypatch):
    """Host names ``nohost`` (does not exist) and ``dnsdown`` (resolver failing) fail."""

    def fake(host, *args, **kwargs):
        if host == "nohost":
            raise socket.gaierror(socket.EAI_NONAME, "Name or service not known")
        if host == "dnsdown":
            raise socket.gaierror(socket.EAI_AGAIN, "Temporary failure in name resolution")
        return REAL_GETADDRINFO(host, *args, **kwargs)

    monkeypatch.setattr(socket, "getaddrinfo", fake)


def refusal(source, timeout: float) -> str:
    """The message of what ``wait_linked(timeout)`` raises; the source is closed after."""
    with source, pytest.raises(UrblcError) as caught:
        source.wait_linked(timeout)
    return str(caught.value)


def messages(link_log) -> list[str]:
    return [r.getMessage() for r in link_log.records if r.name == "urblc.link"]


# --- the API: wait_linked ------------------------------------------------------------------


def test_refused_for_longer_than_the_wait(client):
    port = free_port()
    source = client(port)
    with pytest.raises(UrblcError) as caught:
        source.wait_linked(0.3)
    assert str(caught.value) == (
        f"cannot reach the controller at tcp://127.0.0.1:{port} within 0.3 s (connection refused)"
    )


@pytest.mark.parametrize(
    ("host", "why"),
    [
        ("nohost", "name not resolved"),
        ("dnsdown", "name not resolved: Temporary failure in name resolution"),
    ],
)
def test_a_name_that_does_not_resolve(unresolvable, host, why):
    source = TcpClientSource(host, 1, NAMES, 0.02, "v", lambda c: np.zeros(6))
    assert refusal(source, 0.3) == (
        f"cannot reach the controller at tcp://{host}:1 within 0.3 s ({why})"
    )


def test_a_controller_that_never_says_hello(client):
    listener = socket.create_server(("127.0.0.1", 0))  # the kernel accepts; nobody speaks
    try:
        port = listener.getsockname()[1]
        source = client(port, hello_timeout=0.2)
        with pytest.raises(UrblcError) as caught:
            source.wait_linked(1.0)
        assert str(caught.value) == (
            f"cannot reach the controller at tcp://127.0.0.1:{port} within 1 s "
            "(no hello from the controller within 0.2 s)"
        )
    finally:
        listener.close()


def test_a_controller_that_comes_up_within_the_wait(client, link_log):
    port = free_port()
    source = client(port)
    assert wait_for(lambda: any("connection refused" in m for m in messages(link_log)))
    ctl = Controller(port)
    done = threading.Event()

    def serve() -> None:
        peer = ctl.accept()
        peer.hello()
        done.wait(TIMEOUT)
        peer.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        source.wait_linked(TIMEOUT)  # returns: linked
        assert source.connected
    finally:
        done.set()
        thread.join(TIMEOUT)
        ctl.close()


def test_the_link_thread_failing_is_the_reason_given(link_log):
    class Broken(TcpClientSource):
        def _housekeeping(self, now: float) -> float:
            raise RuntimeError("boom")

    source = Broken("127.0.0.1", 9, NAMES, 0.02, "v", lambda c: np.zeros(6))
    assert refusal(source, 0.2) == (
        "cannot reach the controller at tcp://127.0.0.1:9 within 0.2 s (the link thread failed)"
    )
    assert any("the link thread failed" in m for m in messages(link_log))


def test_serve_says_no_controller_linked(server):
    source = server()
    with pytest.raises(UrblcError) as caught:
        source.wait_linked(0.1)
    assert (
        str(caught.value) == f"no controller linked to serve 127.0.0.1:{source.port} within 0.1 s"
    )


@pytest.mark.parametrize("wait", [-1.0, math.nan, math.inf])
def test_a_bad_wait_is_refused(client, wait):
    source = client(free_port())
    with pytest.raises(UrblcError, match="the wait must be 0 or a positive number of seconds"):
        source.wait_linked(wait)


def test_modelica_wait_sends_the_initial_state_and_links():
    node = ModelicaNode()
    try:
        with ModelicaBridgeSource("127.0.0.1", node.port, NAMES) as source:
            source.wait_linked(TIMEOUT, position=(1.0, 2.0, -20.0), rpy=(0.0, 0.1, 0.5))
            assert source.connected
            assert node.feedback[0] == [0.0, 1.0, 2.0, -20.0, 0.0, 0.1, 0.5, *[0.0] * 6]
            assert source._feedback is None  # no stale probe left for the run
            assert np.allclose(source.command(0.0), 0.0)  # the node has no commands yet
    finally:
        node.close()


def test_modelica_refused_and_silent_nodes_and_unknown_names(unresolvable):
    port = free_port()
    assert refusal(ModelicaBridgeSource("127.0.0.1", port, NAMES), 0.3) == (
        f"cannot reach the controller at modelica://127.0.0.1:{port} within 0.3 s "
        "(connection refused)"
    )
    node = ModelicaNode(silent=True)
    try:
        source = ModelicaBridgeSource("127.0.0.1", node.port, NAMES, read_timeout=0.1)
        assert refusal(source, 0.5) == (
            f"cannot reach the controller at modelica://127.0.0.1:{node.port} within 0.5 s "
            "(no reply within 0.1 s)"
        )
    finally:
        node.close()
    assert refusal(ModelicaBridgeSource("nohost", 1, NAMES), 0.3) == (
        "cannot reach the controller at modelica://nohost:1 within 0.3 s (name not resolved)"
    )


# --- the CLI: urblc run --control URL --wait SECONDS ------------------------------------------


@pytest.fixture
def cli(monkeypatch, tmp_path):
    """``cli(*args)``: urblc in-process in an empty folder; the link logger restored after."""
    log = logging.getLogger("urblc.link")
    saved = log.handlers[:], log.level, log.propagate
    monkeypatch.chdir(tmp_path)
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        runner = CliRunner(mix_stderr=False)
    else:
        runner = CliRunner()

    def invoke(*args):
        return runner.invoke(main, [str(a) for a in args], catch_exceptions=False)

    yield invoke
    log.handlers[:] = saved[0]
    log.setLevel(saved[1])
    log.propagate = saved[2]


def test_cli_mistyped_host_is_an_error_and_writes_nothing(cli, unresolvable, tmp_path):
    result = cli("run", "--control", "tcp://nohost:1", "--wait", "0.3")
    assert result.exit_code == 1
    assert result.stderr.splitlines()[-1] == (
        "urblc: error: cannot reach the controller at tcp://nohost:1 within 0.3 s "
        "(name not resolved)"
    )
    assert list(tmp_path.iterdir()) == []


def test_cli_refused_modelica_node_is_an_error_and_writes_nothing(cli, tmp_path):
    port = free_port()
    result = cli("run", "--control", f"modelica://127.0.0.1:{port}", "--wait", "0.3")
    assert result.exit_code == 1
    assert result.stderr.splitlines()[-1] == (
        f"urblc: error: cannot reach the controller at modelica://127.0.0.1:{port} within "
        "0.3 s (connection refused)"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("wait", ["-1", "nan", "inf"])
def test_cli_bad_wait(cli, wait):
    result = cli("run", "--control", "tcp://127.0.0.1:9", "--wait", wait)
    assert result.exit_code == 1
    assert result.stderr == (
        f"urblc: error: --wait must be 0 or a positive number of seconds, got {float(wait)}\n"
    )


def test_cli_help_states_the_wait_and_its_default(cli):
    text = " ".join(cli("run", "--help").stdout.split())
    assert "--wait FLOAT With --control: seconds the controller has to be reached" in text
    assert "0 = start at once and keep trying in the background. [default: 5.0]" in text


def commands(path: Path) -> list[tuple[float, float]]:
    """(time, t1 command) per CSV row."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    return [(float(r["time [s]"]), float(r["t1_command [1]"])) for r in rows]


def test_cli_linked_then_dropped_holds_then_zeroes_and_exits_0(cli, tmp_path):
    ctl = Controller()
    states: list[dict] = []

    def serve() -> None:  # a thrusters command, then away after 0.4 s simulated
        peer = ctl.accept(TIMEOUT * 5)
        peer.frame()
        peer.send(b'{"urblc": 1, "hello": "controller", "name": "brief"}\n')
        peer.send({"cmd": "thrusters", "u": [0.3] * 6, "seq": 1})
        while not states or states[-1]["state"] < 0.4:
            states.append(peer.frame())
        peer.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        result = cli(
            "run", "--control", f"tcp://127.0.0.1:{ctl.port}", "--duration", "2",
            "--realtime", "4", "--hold", "0.5", "-o", "live.csv",
        )  # fmt: skip
        thread.join(TIMEOUT)
    finally:
        ctl.close()
    assert result.exit_code == 0, result.stderr
    assert f"waiting up to 5 s for the controller at tcp://127.0.0.1:{ctl.port}" in result.stderr
    assert "controller 'brief' linked" in result.stderr
    assert "holding its last command for 0.5 s" in result.stderr
    assert "no controller command for 0.5 s: thrust set to zero" in result.stderr
    rows = commands(tmp_path / "live.csv")
    flown = [t for t, u in rows if u == pytest.approx(0.3)]
    assert flown and min(flown) <= 0.1  # the controller's command from the first rows
    lost = states[-1]["state"]  # the last state it read: it left after this
    assert max(flown) >= lost + 0.5 - 0.1 - 1e-9  # held for --hold after the loss (a row is 0.1 s)
    assert all(u == 0.0 for t, u in rows if t > max(flown))  # then zero to the end
    assert rows[-1] == (2.0, 0.0)


def test_cli_wait_0_starts_at_once_as_before(cli, tmp_path):
    port = free_port()
    result = cli(
        "run", "--control", f"tcp://127.0.0.1:{port}", "--wait", "0", "--duration", "0.2",
        "--realtime", "10", "-o", "drift.csv",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "waiting up to" not in result.stderr
    assert all(u == 0.0 for _, u in commands(tmp_path / "drift.csv"))


def test_console_script_unresolvable_host_exits_1(tmp_path):
    """A real process and the real resolver (``.invalid`` never resolves, RFC 2606)."""
    proc = subprocess.run(
        [sys.executable, "-m", "urblc.cli", "run", "--control", "tcp://nohost.invalid:1",
         "--wait", "1"],
        capture_output=True, text=True, timeout=120, check=False, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.splitlines()[-1]
    assert last.startswith(
        "urblc: error: cannot reach the controller at tcp://nohost.invalid:1 within 1 s ("
    ), last
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []
