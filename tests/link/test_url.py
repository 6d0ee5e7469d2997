"""Control URLs: parse_control_url and open_control_url."""

from __future__ import annotations

import re

import numpy as np
import pytest
from linkfakes import NAMES, free_port

from urblc.errors import UrblcError
from urblc.link.client import TcpClientSource
from urblc.link.modelica import ModelicaBridgeSource
from urblc.link.url import open_control_url, parse_control_url


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("tcp://127.0.0.1:9000", ("tcp", "127.0.0.1", 9000)),
        ("tcp://localhost:1", ("tcp", "localhost", 1)),
        ("TCP://robot.local:65535/", ("tcp", "robot.local", 65535)),
        ("  modelica://127.0.0.1:9091 ", ("modelica", "127.0.0.1", 9091)),
        ("tcp://[::1]:9000", ("tcp", "::1", 9000)),
        ("modelica://my_rov-2:9091", ("modelica", "my_rov-2", 9091)),
    ],
)
def test_valid_urls(text, expected):
    assert parse_control_url(text) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "the control URL is empty; expected tcp://HOST:PORT or modelica://HOST:PORT"),
        ("localhost:9000", "has no scheme (did you mean tcp://localhost:9000?)"),
        ("tcp:/localhost:9000", "has no scheme; expected tcp://HOST:PORT"),
        (
            "udp://localhost:9000",
            "unknown scheme 'udp'; valid schemes are: tcp (urblc protocol, urblc connects to "
            "the controller), modelica (the original modelica_bridge format",
        ),
        ("ros://x:1", "unknown scheme 'ros'"),
        ("tcp://localhost", "missing port; expected tcp://HOST:PORT"),
        ("tcp://localhost:", "missing port"),
        ("tcp://:9000", "missing host"),
        ("tcp://localhost:http", "port 'http' is not a number"),
        ("tcp://localhost:-1", "port '-1' is not a number"),
        ("tcp://localhost:0", "port 0 is out of range (1 to 65535)"),
        ("modelica://localhost:65536", "port 65536 is out of range"),
        ("tcp://localhost:9000/path", "unexpected path, query or user name"),
        ("tcp://me@localhost:9000", "unexpected path, query or user name"),
        ("tcp://localhost:9000?x=1", "unexpected path, query or user name"),
        ("tcp://::1:9000", "IPv6 addresses go in brackets, e.g. tcp://[::1]:9000"),
        ("tcp://[::1:9000", "unclosed '['"),
        ("tcp://[::1]", "missing port"),
        ("tcp://[::1]9000", "expected ':PORT' after ']'"),
        ("tcp://[zz]:9000", "invalid IPv6 address 'zz'"),
        ("tcp://bad host:9000", "invalid host name 'bad host'"),
    ],
)
def test_invalid_urls_say_what_is_wrong(text, message):
    with pytest.raises(UrblcError, match=re.escape(message)):
        parse_control_url(text)


def test_open_control_url_picks_the_source():
    port = free_port()
    zero = lambda cmd: np.zeros(6)  # noqa: E731
    with open_control_url(f"tcp://127.0.0.1:{port}", NAMES, 0.02, "v", zero, hold=0.3) as tcp:
        assert isinstance(tcp, TcpClientSource)
        assert (tcp.host, tcp.port, tcp.hold) == ("127.0.0.1", port, 0.3)
    with open_control_url(f"modelica://127.0.0.1:{port}", NAMES, 0.02, "v", zero) as node:
        assert isinstance(node, ModelicaBridgeSource) and node.n == 6 and node.hold == 0.5
    with pytest.raises(UrblcError, match="unknown scheme"):
        open_control_url("http://x:1", NAMES, 0.02, "v", zero)
