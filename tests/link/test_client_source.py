"""TcpClientSource against fake controllers on 127.0.0.1 (real sockets, bounded waits)."""

from __future__ import annotations

import json
import socket
import time

import numpy as np
import pytest
from linkfakes import TIMEOUT, Controller, Peer, free_port, wait_for

from urblc.errors import UrblcError
from urblc.link.client import TcpClientSource
from urblc.link.protocol import MAX_FRAME

A = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]
B = [0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
ZERO = [0.0] * 6


def applied(source, u, t: float = 0.0) -> bool:
    return bool(np.allclose(source.command(t), u))


def linked(controller, source) -> tuple[Peer, int]:
    """Accept the source, exchange hellos; the peer and the bytes it has sent so far."""
    peer = controller.accept()
    sent = 0
    peer.frame()
    sent += peer.send({"urblc": 1, "hello": "controller", "name": "fake"})
    assert source.wait_connected(TIMEOUT)
    return peer, sent


def messages(link_log) -> list[str]:
    return [r.getMessage() for r in link_log.records if r.name == "urblc.link"]


def state(source, t=0.04):
    q = np.array([1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5])
    y = np.arange(24, dtype=float) / 10
    thrust = np.arange(6, dtype=float)
    source.observe(t, q, y, thrust)


def test_hellos_commands_and_state_frames(controller, client):
    source = client(controller.port)
    peer = controller.accept()
    hello = peer.frame()
    assert hello == {
        "urblc": 1,
        "hello": "simulator",
        "vehicle": "testrov",
        "thrusters": ["t1", "t2", "t3", "t4", "t5", "t6"],
        "control_period": 0.02,
    }
    assert applied(source, ZERO)  # nothing before the controller's hello and command
    peer.send({"urblc": 1, "hello": "controller", "name": "fake"})
    assert source.wait_connected(TIMEOUT)
    state(source)
    assert peer.frame() == {
        "state": 0.04,
        "position": [1.0, 2.0, 3.0],
        "orientation": [0.0, 0.0, 0.0, 1.0],
        "linear": [0.0, 0.1, 0.2],
        "angular": [0.3, 0.4, 0.5],
        "thrust": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
        "seq": None,
    }
    peer.send({"cmd": "thrusters", "u": A, "seq": 41})
    assert wait_for(lambda: applied(source, A))
    state(source, 0.06)
    assert peer.frame()["seq"] == 41  # the last command applied
    peer.send({"cmd": "demand", "demand": [0.25, 0, 0, 0, 0, 0], "seq": 42})
    assert wait_for(lambda: applied(source, [0.25] * 6))
    state(source, 0.08)
    assert peer.frame()["seq"] == 42
    assert source.received == 2 and source.rejected == 0
    peer.close()


BAD = [
    pytest.param(b'{"cmd": "thrusters", "u": [0.1,\n', "frame is not JSON", id="malformed-json"),
    pytest.param(b"[1, 2, 3]\n", "frame is not a JSON object", id="non-object"),
    pytest.param(b'"thrusters"\n', "frame is not a JSON object", id="string"),
    pytest.param(b"\xff\xfe{}\n", "frame is not UTF-8", id="not-utf8"),
    pytest.param(
        b'{"cmd": "fly", "u": [0, 0, 0, 0, 0, 0]}\n',
        "unknown command 'fly'; commands are: thrusters, demand, joy",
        id="unknown-command",
    ),
    pytest.param(b'{"u": [0, 0, 0, 0, 0, 0]}\n', "unknown command None", id="no-command"),
    pytest.param(
        b'{"cmd": "thrusters", "u": [0.1, 0.2]}\n',
        "'u' must have 6 values, got 2",
        id="wrong-length",
    ),
    pytest.param(
        b'{"cmd": "demand", "demand": [0, 0, 0, 0, 0, 0, 0]}\n',
        "'demand' must have 6 values",
        id="demand-wrong-length",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [0, 0, 0, 0, 0, 1.5]}\n',
        r"'u' values must be within [-1, 1], got 1.5",
        id="out-of-range",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [NaN, 0, 0, 0, 0, 0]}\n',
        "frame has a bad number: NaN is not allowed (no NaN or infinity)",
        id="nan",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [' + b"[" * 2000 + b"]" * 2000 + b"]}\n",
        "frame nests arrays or objects deeper than 16",
        id="deep-nesting",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [' + b"9" * 400 + b", 0, 0, 0, 0, 0]}\n",
        "frame has a bad number: number of 400 characters (at most 40)",
        id="400-digit-int",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [0, 0, 0, 0, 0, 0], "seq": 99999999999999999999}\n',
        "'seq' must fit in 64 bits",
        id="seq-beyond-64-bits",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [true, 0, 0, 0, 0, 0]}\n',
        "'u' must hold finite numbers",
        id="boolean",
    ),
    pytest.param(
        b'{"cmd": "thrusters", "u": [0, 0, 0, 0, 0, 0], "seq": "7"}\n',
        "'seq' must be an integer",
        id="bad-seq",
    ),
    pytest.param(
        b'{"cmd": "joy", "axes": [0.5], "buttons": []}\n',
        "joy command not usable: joy frames are not mapped in this test",
        id="mapping-refuses",
    ),
]


@pytest.mark.parametrize(("raw", "message"), BAD)
def test_bad_frame_is_rejected_with_its_offset_and_the_link_goes_on(
    controller, client, link_log, raw, message
):
    source = client(controller.port)
    peer, offset = linked(controller, source)
    offset += peer.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A))
    peer.send(raw)
    peer.send({"cmd": "thrusters", "u": B})
    assert wait_for(lambda: applied(source, B))
    rejected = [m for m in messages(link_log) if "rejected frame" in m]
    assert len(rejected) == 1, rejected
    assert f"byte {offset}: " in rejected[0]
    assert message in rejected[0]
    assert source.rejected == 1 and source.received == 2
    assert source.connected


def test_oversized_frame_is_skipped_and_the_next_one_applies(controller, client, link_log):
    source = client(controller.port)
    peer, offset = linked(controller, source)
    huge = b'{"cmd": "thrusters", "u": [' + b"0.0, " * 2000 + b"0.0]}\n"
    assert len(huge) > MAX_FRAME
    peer.send(huge[:3000])  # in pieces, as a stream may deliver it
    time.sleep(0.02)
    peer.send(huge[3000:])
    peer.send({"cmd": "thrusters", "u": B})
    assert wait_for(lambda: applied(source, B))
    rejected = [m for m in messages(link_log) if "rejected frame" in m]
    assert len(rejected) == 1
    assert f"byte {offset}: frame longer than {MAX_FRAME} bytes" in rejected[0]


def test_truncated_frame_then_disconnect_holds_then_zeroes(controller, client, link_log):
    source = client(controller.port, hold=0.5)
    peer, offset = linked(controller, source)
    offset += peer.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A, 1.0))
    part = peer.send(b'{"cmd": "thrusters", "u": [0.9, 0.9')
    time.sleep(0.02)
    peer.close()
    assert wait_for(lambda: not source.connected)
    assert applied(source, A, 2.0)  # the hold starts here (simulated time)
    assert applied(source, A, 2.4)
    assert applied(source, ZERO, 2.5)
    assert applied(source, ZERO, 3.0)
    text = "\n".join(messages(link_log))
    assert f"byte {offset}: truncated frame ({part} bytes, no newline) at disconnect" in text
    assert "holding its last command for 0.5 s" in text
    assert "thrust set to zero" in text


def test_disconnect_mid_run_holds_for_hold_seconds_then_zero(controller, client):
    source = client(controller.port, hold=0.2)
    peer, _ = linked(controller, source)
    peer.send({"cmd": "thrusters", "u": A, "seq": 3})
    assert wait_for(lambda: applied(source, A, 5.0))
    peer.close()
    assert wait_for(lambda: not source.connected)
    times = np.arange(5.02, 5.5, 0.02)
    commands = np.array([source.command(t) for t in times])
    held = times < 5.02 + 0.2 - 1e-9
    assert np.allclose(commands[held], A)
    assert np.allclose(commands[~held], 0.0)


def test_reconnects_after_a_drop_and_flies_again(controller, client):
    source = client(controller.port, hold=0.0)
    peer, _ = linked(controller, source)
    peer.send({"cmd": "thrusters", "u": A, "seq": 1})
    assert wait_for(lambda: applied(source, A))
    peer.close()
    assert wait_for(lambda: not source.connected)
    assert applied(source, ZERO)  # hold 0: zero at once
    second, _ = linked(controller, source)  # the source came back by itself
    state(source)
    assert second.frame()["seq"] is None  # nothing of the new controller's applied yet
    second.send({"cmd": "thrusters", "u": B, "seq": 7})
    assert wait_for(lambda: applied(source, B))
    state(source)
    assert second.frame()["seq"] == 7
    second.close()


def test_slow_controller_latest_command_is_held(controller, client):
    source = client(controller.port, hold=0.1)
    peer, _ = linked(controller, source)
    peer.send({"cmd": "thrusters", "u": A})
    assert wait_for(lambda: applied(source, A))
    for k in range(30):  # 30 periods of 0.02 s, far beyond hold: connected, so held
        time.sleep(0.005)
        assert applied(source, A, 0.02 * k)
        state(source, 0.02 * k)
    peer.send({"cmd": "thrusters", "u": B})
    assert wait_for(lambda: applied(source, B, 0.6))
    assert peer.frame()["state"] == 0.0  # every state frame arrived, in order
    assert [peer.frame()["state"] for _ in range(29)] == [round(0.02 * k, 9) for k in range(1, 30)]


def test_controller_that_never_reads_does_not_stall_the_simulation(client, link_log):
    ctl = Controller(rcvbuf=4096)
    try:
        source = client(ctl.port)
        peer, _ = linked(ctl, source)
        peer.send({"cmd": "thrusters", "u": A})
        assert wait_for(lambda: applied(source, A))
        start = time.monotonic()
        slowest = 0.0
        for k in range(20000):
            t0 = time.monotonic()
            source.command(0.02 * k)
            state(source, 0.02 * k)
            slowest = max(slowest, time.monotonic() - t0)
            if source.dropped > 100:
                break
        assert source.dropped > 100
        assert time.monotonic() - start < 5.0
        assert slowest < 0.5  # a blocking send would hang here for good
        warnings = [m for m in messages(link_log) if "not reading state frames" in m]
        assert len(warnings) == 1
        peer.send({"cmd": "thrusters", "u": B})  # commands still get through
        assert wait_for(lambda: applied(source, B))
        peer.close()
    finally:
        ctl.close()


def test_version_mismatch_drops_the_connection_and_is_logged_once(controller, client, link_log):
    source = client(controller.port)
    for _ in range(2):  # the source retries (after a back-off); the reason is logged once
        peer = controller.accept()
        peer.hello(version=2)
        assert peer.closed_by_peer()
        peer.close()
    assert not source.connected
    mismatch = [m for m in messages(link_log) if "version" in m]
    assert len(mismatch) == 1
    assert (
        "controller speaks urblc protocol version 2; this simulator speaks version 1"
        in (mismatch[0])
    )
    assert "connection dropped, retrying" in mismatch[0]
    peer = controller.accept()
    peer.hello(version=1)
    assert source.wait_connected(TIMEOUT)
    peer.close()


@pytest.mark.parametrize(
    ("first", "reason"),
    [
        pytest.param(
            {"cmd": "thrusters", "u": A}, "expected the controller's hello first", id="command"
        ),
        pytest.param(
            {"urblc": 1, "hello": "simulator"}, "expected a controller hello", id="wrong-role"
        ),
        pytest.param({"hello": "controller"}, "protocol version None", id="no-version"),
        pytest.param(b"hello\n", "bad hello: byte 0: frame is not JSON", id="not-json"),
    ],
)
def test_a_first_frame_that_is_not_a_valid_hello_drops_the_connection(
    controller, client, link_log, first, reason
):
    source = client(controller.port)
    peer = controller.accept()
    peer.frame()
    peer.send(first)
    assert peer.closed_by_peer()
    assert not source.connected
    assert applied(source, ZERO)
    assert any(reason in m for m in messages(link_log)), messages(link_log)
    peer.close()


def test_no_hello_within_the_time_out_drops_the_connection(controller, client, link_log):
    source = client(controller.port, hello_timeout=0.2)
    peer = controller.accept()
    peer.frame()
    start = time.monotonic()
    assert peer.closed_by_peer()
    assert 0.15 < time.monotonic() - start < 1.0
    assert any("no hello from the controller within 0.2 s" in m for m in messages(link_log))
    assert not source.connected
    peer.close()


def test_refused_at_start_is_normal_and_the_source_connects_later(client, link_log):
    port = free_port()
    source = client(port)
    time.sleep(0.3)  # a few refused attempts
    assert applied(source, ZERO) and not source.connected
    refused = [m for m in messages(link_log) if "connection refused" in m]
    assert len(refused) == 1
    assert "controller not there yet" in refused[0]
    assert all(r.levelname == "INFO" for r in link_log.records)
    ctl = Controller(port)
    try:
        peer, _ = linked(ctl, source)
        peer.send({"cmd": "thrusters", "u": A})
        assert wait_for(lambda: applied(source, A))
        peer.close()
    finally:
        ctl.close()


def test_connect_time_out(client, link_log):
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(0)  # never accepts: once its queue is full, SYNs go unanswered
    filler = socket.create_connection(listener.getsockname(), timeout=TIMEOUT)
    try:
        source = client(listener.getsockname()[1], connect_timeout=0.1)
        assert wait_for(
            lambda: any("connect timed out after 0.1 s" in m for m in messages(link_log))
        )
        assert not source.connected
    finally:
        filler.close()
        listener.close()


def test_close_stops_the_thread_and_closes_the_connection(controller):
    with TcpClientSource(
        "127.0.0.1", controller.port, ["a", "b"], 0.02, "v", lambda c: np.zeros(2)
    ) as source:
        peer, _ = linked(controller, source)
    assert source._thread is not None and not source._thread.is_alive()
    assert peer.closed_by_peer()
    source.close()  # idempotent
    assert not source.connected
    assert np.allclose(source.command(0.0), 0.0)
    state_after_close = np.zeros(13), np.zeros(10), np.zeros(2)
    source.observe(1.0, *state_after_close)  # harmless
    peer.close()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"hold": -1.0}, "hold time must be 0 or a positive number"),
        ({"hold": float("nan")}, "hold time"),
        ({"connect_timeout": 0.0}, "connect time-out must be a positive number"),
        ({"hello_timeout": -1.0}, "hello time-out must be a positive number"),
        ({"port": 0}, "port must be 1 to 65535"),
        ({"thrusters": []}, "at least one thruster"),
    ],
)
def test_bad_options(options, message):
    args = {
        "host": "127.0.0.1",
        "port": 9,
        "thrusters": ["a"],
        "control_period": 0.02,
        "vehicle_name": "v",
        "to_command": lambda c: np.zeros(1),
        **options,
    }
    with pytest.raises(UrblcError, match=message):
        TcpClientSource(**args).close()


def test_mapping_to_the_wrong_number_of_thrusters_is_rejected(controller, link_log):
    with TcpClientSource(
        "127.0.0.1", controller.port, ["a", "b"], 0.02, "v", lambda c: np.zeros(3)
    ) as source:
        peer, _ = linked(controller, source)
        peer.send({"cmd": "thrusters", "u": [0.5, 0.5]})
        peer.send(json.dumps({"cmd": "thrusters", "u": [0.5, 0.5]}).encode() + b"\n")
        assert wait_for(lambda: source.rejected == 2)
        assert any(
            "thrusters command maps to 3 thruster values; the vehicle has 2" in m
            for m in messages(link_log)
        )
        peer.close()
