"""TcpServerSource (``urblc serve``): fake controllers connect to it on 127.0.0.1."""

from __future__ import annotations

import socket

import numpy as np
import pytest
from linkfakes import NAMES, TIMEOUT, Peer, to_command, wait_for

from urblc.errors import UrblcError
from urblc.link.server import TcpServerSource
from urblc.link.sources import MAX_PENDING

A = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]
B = [0.6, 0.5, 0.4, 0.3, 0.2, 0.1]


def applied(source, u, t: float = 0.0) -> bool:
    return bool(np.allclose(source.command(t), u))


def messages(link_log) -> list[str]:
    return [r.getMessage() for r in link_log.records if r.name == "urblc.link"]


def join(source, name: str = "fake") -> Peer:
    peer = Peer.connect(source.port)
    assert peer.hello(name=name)["hello"] == "simulator"
    return peer


def observe(source, t: float) -> None:
    source.observe(t, np.r_[0.0, 0, 0, 0, 0, 0, 1, np.zeros(6)], np.zeros(24), np.zeros(6))


def test_binds_loopback_on_a_free_port_and_flies(server, link_log):
    source = server()
    assert source.host == "127.0.0.1"
    assert source.address == ("127.0.0.1", source.port) and source.port > 0
    assert source._listener.getsockname()[0] == "127.0.0.1"
    assert not source.connected and applied(source, np.zeros(6))
    peer = Peer.connect(source.port)
    hello = peer.frame()  # the simulator speaks first
    assert hello["hello"] == "simulator" and hello["thrusters"] == NAMES
    peer.send({"urblc": 1, "hello": "controller", "name": "pilot"})
    assert source.wait_connected(TIMEOUT)
    peer.send({"cmd": "thrusters", "u": A, "seq": 5})
    assert wait_for(lambda: applied(source, A))
    observe(source, 0.02)
    frame = peer.frame()
    assert frame["state"] == 0.02 and frame["seq"] == 5
    text = "\n".join(messages(link_log))
    assert f"serve 127.0.0.1:{source.port}: listening for a controller" in text
    assert "controller 'pilot' linked" in text
    peer.close()


def test_a_newer_controller_replaces_the_current_one(server, link_log):
    source = server()
    first = join(source, "first")
    assert source.wait_connected(TIMEOUT)
    first.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A))
    second = join(source, "second")
    assert first.closed_by_peer()
    assert wait_for(lambda: any("replaced by 'second'" in m for m in messages(link_log)))
    assert source.connected
    assert applied(source, A)  # the newcomer has said nothing yet: the command stays
    second.send({"cmd": "thrusters", "u": B})
    assert wait_for(lambda: applied(source, B))
    observe(source, 0.02)
    assert second.frame()["state"] == 0.02
    second.close()


def test_connections_without_a_hello_do_not_disturb_the_controller(server, link_log):
    source = server(hello_timeout=0.3)
    pilot = join(source)
    assert source.wait_connected(TIMEOUT)
    idle = [socket.create_connection(("127.0.0.1", source.port)) for _ in range(MAX_PENDING + 1)]
    pilot.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A))
    # the fifth takes the slot of the one waiting longest; the four left time out
    assert wait_for(lambda: any("needs its handshake slot" in m for m in messages(link_log)))
    assert wait_for(
        lambda: (
            sum("no hello from the controller within 0.3 s" in m for m in messages(link_log))
            == MAX_PENDING
        )
    )
    assert wait_for(lambda: source.handshakes_dropped == MAX_PENDING + 1)
    assert all(Peer(sock).closed_by_peer() for sock in idle)
    for sock in idle:
        sock.close()
    assert source.connected and source.rejected == 0
    pilot.send({"cmd": "thrusters", "u": B})
    assert wait_for(lambda: applied(source, B))
    pilot.close()


def test_disconnect_holds_then_zero_and_the_next_controller_flies(server):
    source = server(hold=0.5)
    peer = join(source)
    peer.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A, 10.0))
    peer.close()
    assert wait_for(lambda: not source.connected)
    assert applied(source, A, 10.02) and applied(source, A, 10.5)
    assert applied(source, np.zeros(6), 10.54)
    again = join(source)
    again.send({"cmd": "demand", "demand": [-0.5, 0, 0, 0, 0, 0]})
    assert wait_for(lambda: applied(source, [-0.5] * 6, 11.0))
    again.close()


def test_version_mismatch_is_refused(server, link_log):
    source = server()
    peer = Peer.connect(source.port)
    peer.hello(version=3)
    assert peer.closed_by_peer()
    assert not source.connected
    assert wait_for(
        lambda: any("controller speaks urblc protocol version 3" in m for m in messages(link_log))
    )
    peer.close()


def test_port_in_use_is_a_clear_error(server):
    source = server()
    with pytest.raises(UrblcError, match=rf"cannot listen on 127.0.0.1:{source.port}: "):
        TcpServerSource(
            source.port,
            thrusters=NAMES,
            control_period=0.02,
            vehicle_name="v",
            to_command=to_command,
        )


@pytest.mark.parametrize("port", [-1, 70000, True, "9000"])
def test_bad_port(port):
    with pytest.raises(UrblcError, match="port to listen on must be 0 to 65535"):
        TcpServerSource(
            port, thrusters=NAMES, control_period=0.02, vehicle_name="v", to_command=to_command
        )


def test_close_frees_the_port(server):
    source = server()
    peer = join(source)
    assert source.wait_connected(TIMEOUT)
    source.close()
    assert peer.closed_by_peer()
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", source.port), timeout=TIMEOUT)
    peer.close()
