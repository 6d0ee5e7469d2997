"""ModelicaBridgeSource against a fake node that behaves like the real modbridge_node."""

from __future__ import annotations

import math
import socket
import time

import numpy as np
import pytest
from linkfakes import NAMES, ModelicaNode, free_port, wait_for

from urblc.errors import UrblcError
from urblc.link.modelica import ModelicaBridgeSource
from urblc.link.protocol import modelica_feedback


def messages(link_log) -> list[str]:
    return [r.getMessage() for r in link_log.records if r.name == "urblc.link"]


def pose(t: float, yaw: float = 0.0):
    """A state at time t: position (t, 2t, -t), yawed, body twist 0.1..0.6."""
    q = np.zeros(13)
    q[:3] = [t, 2 * t, -t]
    q[3:7] = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
    y = np.zeros(24)
    y[:6] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    return q, y, np.zeros(6)


@pytest.fixture
def node():
    made: list[ModelicaNode] = []

    def make(**options) -> ModelicaNode:
        fake = ModelicaNode(**options)
        made.append(fake)
        return fake

    yield make
    for fake in made:
        fake.close()


@pytest.fixture
def bridge():
    made: list[ModelicaBridgeSource] = []

    def make(port: int, **options) -> ModelicaBridgeSource:
        source = ModelicaBridgeSource("127.0.0.1", port, NAMES, **options)
        made.append(source)
        return source

    yield make
    for source in made:
        source.close()


def exchange(source, node, t: float, **pose_options) -> np.ndarray:
    """One control period: observe, wait for the exchange to complete, sample."""
    done = source.received + source.rejected
    count = len(node.received)
    source.observe(t, *pose(t, **pose_options))
    assert wait_for(lambda: len(node.received) > count)
    assert wait_for(lambda: source.received + source.rejected > done)
    return source.command(t)


def test_feedback_is_one_nul_terminated_send_with_13_values(node, bridge):
    fake = node()
    source = bridge(fake.port)
    exchange(source, fake, 0.5, yaw=0.3)
    raw = fake.received[0]
    assert raw.endswith(b"\0") and raw.count(b"\0") == 1  # the single read got all of it
    assert raw.startswith(b"13,")
    values = [0.5, 0.5, 1.0, -0.5, 0.0, 0.0, 0.3, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert raw == modelica_feedback(values)
    assert fake.feedback[0] == pytest.approx(values, abs=1e-6)


def test_zeros_before_control_values_then_commands_lagging_by_one(node, bridge):
    # the "ROS controller" answers each feedback with u = t / 10 on every thruster;
    # its answer reaches the model at the next exchange
    fake = node(controller=lambda fb: [fb[0] / 10] * 6 + [0.77, 0.88])
    source = bridge(fake.port)
    commands = [exchange(source, fake, t) for t in (0.1, 0.2, 0.3, 0.4)]
    assert np.allclose(commands[0], 0.0)  # the node answers zeros before control_values
    assert source.connected
    for k in range(1, 4):
        assert np.allclose(commands[k], 0.01 * k)  # from the feedback one exchange earlier
    assert len(commands[-1]) == 6  # the first n of the node's 8 values


def test_values_are_clipped_to_one(node, bridge, link_log):
    fake = node(reply=lambda i: b"1.500000,-2.000000,0.5,0,0,0,0,0,")
    source = bridge(fake.port)
    u = exchange(source, fake, 0.0)
    assert np.allclose(u, [1.0, -1.0, 0.5, 0, 0, 0])
    assert any("outside [-1, 1] clipped" in m for m in messages(link_log))


def test_refused_connection_means_zero_thrust(bridge, link_log):
    port = free_port()
    source = bridge(port)
    for k in range(5):
        source.observe(0.02 * k, *pose(0.02 * k))
        time.sleep(0.02)
        assert np.allclose(source.command(0.02 * k), 0.0)
    assert wait_for(lambda: any("connection refused" in m for m in messages(link_log)))
    refused = [m for m in messages(link_log) if "connection refused" in m]
    assert len(refused) == 1 and "controller not there yet" in refused[0]
    assert not source.connected


def test_node_going_away_holds_then_zero(node, bridge):
    fake = node(reply=lambda i: b"0.300000,0.300000,0.300000,0.300000,0.300000,0.300000,0,0,")
    source = bridge(fake.port, hold=0.2)
    assert np.allclose(exchange(source, fake, 1.0), 0.3)
    fake.close()
    source.observe(1.02, *pose(1.02))
    assert wait_for(lambda: not source.connected)
    assert np.allclose(source.command(1.04), 0.3)
    assert np.allclose(source.command(1.2), 0.3)
    assert np.allclose(source.command(1.26), 0.0)


@pytest.mark.parametrize(
    ("reply", "message"),
    [
        (b"0.1,0.2,0.3,", "modelica reply has 3 values; the vehicle has 6 thrusters"),
        (b"0.1,zap,0.3,0,0,0,0,0,", "modelica reply has a non-number"),
        (b"nan,0,0,0,0,0,0,0,", "non-finite"),
        (b",,,", "empty modelica reply"),
        (b"1," * 600, "reply longer than 1024 bytes"),
    ],
)
def test_bad_reply_is_rejected_and_logged(node, bridge, link_log, reply, message):
    good = b"0.2,0.2,0.2,0.2,0.2,0.2,0,0,"
    fake = node(reply=lambda i: good if i == 0 else reply)
    source = bridge(fake.port)
    assert np.allclose(exchange(source, fake, 0.0), 0.2)
    exchange(source, fake, 0.02)
    assert source.rejected == 1
    assert np.allclose(source.command(0.04), 0.2)  # held ...
    assert np.allclose(source.command(0.6), 0.0)  # ... for hold = 0.5 s
    assert any(message in m for m in messages(link_log)), messages(link_log)


def test_node_that_never_answers_times_out(node, bridge, link_log):
    fake = node(silent=True)
    source = bridge(fake.port, read_timeout=0.1)
    start = time.monotonic()
    source.observe(0.0, *pose(0.0))
    assert wait_for(lambda: any("no reply within 0.1 s" in m for m in messages(link_log)))
    assert time.monotonic() - start < 1.0
    assert np.allclose(source.command(0.0), 0.0)


def test_reply_cut_by_a_time_out_keeps_whole_values(bridge):
    listener = socket.create_server(("127.0.0.1", 0))
    source = bridge(listener.getsockname()[1], read_timeout=0.2)
    source.observe(0.0, *pose(0.0))
    conn, _ = listener.accept()
    conn.recv(1023)
    conn.sendall(b"0.1,0.2,0.3,0.4,0.5,0.6,0.7")  # the last value not terminated
    assert wait_for(lambda: source.received == 1)
    assert np.allclose(source.command(0.0), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    conn.close()
    listener.close()


def test_one_exchange_in_flight_the_latest_feedback_wins(bridge):
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(2.0)
    source = bridge(listener.getsockname()[1])
    source.observe(0.0, *pose(0.0))
    first, _ = listener.accept()
    assert first.recv(1023).startswith(b"13,0.000000,")
    for k in range(1, 6):  # while the first exchange waits, newer feedback replaces older
        source.observe(0.02 * k, *pose(0.02 * k))
    first.sendall(b"0,0,0,0,0,0,0,0,")
    first.close()
    second, _ = listener.accept()
    assert second.recv(1023).startswith(b"13,0.100000,")  # the latest, t = 0.1
    second.close()
    listener.close()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"connect_timeout": 0}, "connect time-out"),
        ({"read_timeout": float("inf")}, "read time-out"),
        ({"hold": -0.1}, "hold time"),
    ],
)
def test_bad_options(options, message):
    with pytest.raises(UrblcError, match=message):
        ModelicaBridgeSource("127.0.0.1", 9091, 6, **options).close()
