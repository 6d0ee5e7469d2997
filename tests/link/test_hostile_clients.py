"""Hostile and slow peers: bad frames are counted, never fatal; handshakes have a deadline.

A frame nested 2000 deep or an integer of 400 digits used to raise in the link thread,
which then closed its sockets and flew on at zero thrust. Clients that trickled their
hello byte by byte held every handshake slot of ``urblc serve`` and locked real
controllers out.
"""

from __future__ import annotations

import logging
import socket
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from linkfakes import NAMES, TIMEOUT, Controller, Peer, to_command, wait_for

from urblc.errors import ProtocolError
from urblc.link import stream
from urblc.link.protocol import MAX_FRAME, FrameReader, parse_command
from urblc.link.server import TcpServerSource
from urblc.link.sources import HELLO_TIMEOUT, MAX_PENDING, convert_command

A = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6]
B = [0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
HELLO = b'{"urblc": 1, "hello": "controller", "name": "slowpoke"}\n'


def applied(source, u, t: float = 0.0) -> bool:
    return bool(np.allclose(source.command(t), u))


def messages(link_log, level: int = logging.INFO) -> list[str]:
    return [
        r.getMessage() for r in link_log.records if r.name == "urblc.link" and r.levelno >= level
    ]


def observe(source, t: float) -> None:
    source.observe(t, np.r_[0.0, 0, 0, 0, 0, 0, 1, np.zeros(6)], np.zeros(24), np.zeros(6))


# --- a burst of bad frames ------------------------------------------------------------------

U = b'{"cmd": "thrusters", "u": [%s, 0, 0, 0, 0, 0]}\n'
BURST = [
    (b"[" * 2000 + b"]" * 2000 + b"\n", "frame nests arrays or objects deeper than 16"),
    (
        b'{"cmd": "joy", "axes": ' + b"[" * 1500 + b"]" * 1500 + b"}\n",
        "frame nests arrays or objects deeper than 16",
    ),
    (U % (b"9" * 400), "frame has a bad number: number of 400 characters (at most 40)"),
    (U % (b"1" * 4000), "frame has a bad number: number of 4000 characters (at most 40)"),
    (U % b"NaN", "frame has a bad number: NaN is not allowed (no NaN or infinity)"),
    (U % b"Infinity", "frame has a bad number: Infinity is not allowed (no NaN or infinity)"),
    (U % b"-1e999", "frame has a bad number: number -1e999 is out of range"),
    (
        b'{"cmd": "demand", "demand": [0, 0, 0, 0, 0, 0], "seq": 123456789012345678901234567890}\n',
        "'seq' must fit in 64 bits",
    ),
    (b"\x00\x01garbage {{{ \xff\n", "frame is not UTF-8"),
    (b"garbage {{{ ]]]\n", "frame is not JSON"),
    (b'{"cmd": "thrusters", "u": "' + b"x" * (2 * MAX_FRAME) + b'"}\n', "frame longer than"),
    (b"[]\n", "frame is not a JSON object"),
    (b'{"urblc": 1, "hello": "controller", "name": "\\ud800"}\n', "unknown command None"),
    (
        b'{"cmd": "joy", "axes": [0.5], "buttons": [' + b"9" * 39 + b"]}\n",
        "joy command not usable",
    ),
]
GOOD = [
    {"cmd": "thrusters", "u": A, "seq": 1},
    {"cmd": "demand", "demand": [0.25, 0, 0, 0, 0, 0], "seq": 2},
    {"cmd": "thrusters", "u": B, "seq": 3},
]


def hostile_burst(peer: Peer, source, link_log, sent: int) -> None:
    """Send the burst and then the good frames; check what the source made of them."""
    offsets = []
    for raw, _ in BURST:
        offsets.append(sent)
        sent += peer.send(raw)
    for frame in GOOD:
        sent += peer.send(frame)
    assert wait_for(lambda: applied(source, B))
    assert source.rejected == len(BURST) and source.received == len(GOOD)
    rejected = [m for m in messages(link_log) if "rejected frame" in m]
    assert len(rejected) == len(BURST)
    for line, offset, (_, reason) in zip(rejected, offsets, BURST, strict=True):
        assert f"rejected frame: byte {offset}: {reason}" in line
    assert messages(link_log, logging.ERROR) == []  # no "link thread failed"
    assert source._thread is not None and source._thread.is_alive()
    assert source.connected
    observe(source, 0.02)
    frame = peer.frame()
    assert frame["state"] == 0.02 and frame["seq"] == 3  # state frames still flow


def test_a_served_controller_sending_a_burst_of_bad_frames_is_counted_and_still_served(
    server, link_log
):
    source = server()
    peer = Peer.connect(source.port)
    peer.frame()
    sent = peer.send(HELLO)
    assert source.wait_connected(TIMEOUT)
    hostile_burst(peer, source, link_log, sent)
    newcomer = Peer.connect(source.port)  # the server still serves: a new controller flies
    newcomer.hello(name="next")
    assert peer.closed_by_peer()
    newcomer.send({"cmd": "thrusters", "u": A, "seq": 4})
    assert wait_for(lambda: applied(source, A))
    assert source.received == len(GOOD) + 1
    newcomer.close()
    peer.close()


def test_a_controller_sending_a_burst_of_bad_frames_to_a_tcp_client_source(
    controller, client, link_log
):
    source = client(controller.port)
    peer = controller.accept()
    peer.frame()
    sent = peer.send(HELLO)
    assert source.wait_connected(TIMEOUT)
    hostile_burst(peer, source, link_log, sent)
    peer.close()


def expected_counts(data: bytes) -> tuple[int, int]:
    """(accepted, rejected) commands in ``data``, as the link should count them."""
    accepted = rejected = 0
    for item in FrameReader().feed(data):
        if isinstance(item, ProtocolError):
            rejected += 1
            continue
        try:
            convert_command(to_command, parse_command(item, 6), 6)
        except ProtocolError:
            rejected += 1
        else:
            accepted += 1
    return accepted, rejected


LINES = st.sampled_from([raw for raw, _ in BURST]) | st.binary(max_size=MAX_FRAME + 200)


def test_any_byte_stream_then_a_good_frame_the_good_frame_flies():
    """Hypothesis end to end: one served controller, arbitrary bytes, then a good frame."""
    with TcpServerSource(
        0, thrusters=NAMES, control_period=0.02, vehicle_name="v", to_command=to_command
    ) as source:
        peer = Peer.connect(source.port)
        peer.hello()
        assert source.wait_connected(TIMEOUT)
        count = [0]

        @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(st.lists(LINES, max_size=4))
        def check(chunks):
            count[0] += 1
            k = count[0]
            data = b"".join(chunks) + b"\n"
            accepted, rejected = expected_counts(data)
            before = source.received, source.rejected
            u = [k / 1000.0, 0, 0, 0, 0, -k / 1000.0]
            peer.send(data)
            peer.send({"cmd": "thrusters", "u": u, "seq": k})
            assert wait_for(lambda: source.received == before[0] + accepted + 1)
            assert applied(source, u)
            assert source.rejected == before[1] + rejected
            assert source.connected and source._thread.is_alive()

        check()
        peer.close()


def test_a_bug_in_checking_a_frame_rejects_that_frame_and_the_link_goes_on(
    server, link_log, monkeypatch
):
    real = stream.parse_command

    def buggy(frame, n):
        if frame.get("seq") == 13:
            raise TypeError("a bug")
        return real(frame, n)

    monkeypatch.setattr(stream, "parse_command", buggy)
    source = server()
    peer = Peer.connect(source.port)
    peer.frame()
    sent = peer.send(HELLO)
    assert source.wait_connected(TIMEOUT)
    peer.send({"cmd": "thrusters", "u": A, "seq": 13})
    peer.send({"cmd": "thrusters", "u": B, "seq": 14})
    assert wait_for(lambda: applied(source, B))
    errors = messages(link_log, logging.ERROR)
    assert errors == [f"serve 127.0.0.1:{source.port}: rejected frame: byte {sent}: not checked "
                      "(a bug: TypeError)"]  # fmt: skip
    assert source.rejected == 1 and source.received == 1 and source.connected
    peer.close()


# --- handshakes: a deadline, and slow clients cannot lock real controllers out ---------------


def test_the_handshake_deadline_is_2_s_by_default(server, client, controller):
    assert HELLO_TIMEOUT == 2.0
    assert server().hello_timeout == 2.0
    assert client(controller.port).hello_timeout == 2.0


class Trickler(threading.Thread):
    """Connects and sends a hello one byte every ``pace`` seconds, never its newline."""

    def __init__(self, port: int, pace: float = 0.05) -> None:
        super().__init__(daemon=True)
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT)
        self.pace = pace
        self.sent = 0
        self.closed = threading.Event()
        self.stop = threading.Event()
        self.start()

    def run(self) -> None:
        for byte in HELLO[:-1]:
            if self.stop.wait(self.pace):
                return
            try:
                self.sock.send(bytes([byte]))
            except OSError:  # the simulator closed us
                self.closed.set()
                return
            self.sent += 1
        self.closed.set()  # out of bytes (the test's deadline is far shorter than this)

    def close(self) -> None:
        self.stop.set()
        self.join(TIMEOUT)
        self.sock.close()


def test_trickling_clients_cannot_lock_a_real_controller_out(server, link_log):
    source = server(hello_timeout=1.0)
    slow = [Trickler(source.port) for _ in range(MAX_PENDING + 2)]
    try:
        assert wait_for(lambda: source.handshakes_dropped == 2)  # two made room for the rest
        assert wait_for(lambda: all(t.sent >= 2 for t in slow[2:]))  # trickling, attached
        real = Peer.connect(source.port)  # a real controller: hello at once
        real.hello(name="real")
        assert source.wait_connected(TIMEOUT)
        real.send({"cmd": "thrusters", "u": A})
        assert wait_for(lambda: applied(source, A))
        assert len(source._pending) == MAX_PENDING - 1  # linked while 3 trickle on
        # each trickler is dropped at its deadline, its bytes notwithstanding, and counted
        assert wait_for(lambda: source.handshakes_dropped == len(slow))
        assert wait_for(lambda: all(t.sent < len(HELLO) - 1 for t in slow))
        text = messages(link_log, logging.WARNING)
        slots = [m for m in text if "needs its handshake slot (at most 4 at once)" in m]
        late = [m for m in text if "dropped: no hello from the controller within 1 s" in m]
        assert len(slots) == 3 and len(late) == len(slow) - 3  # the real one took a slot too
        assert all("dropped: no hello after 0." in m for m in slots)
        assert source.connected and applied(source, A)
        real.send({"cmd": "thrusters", "u": B})
        assert wait_for(lambda: applied(source, B))
        real.close()
    finally:
        for t in slow:
            t.close()


def test_a_trickling_hello_to_a_tcp_client_source_is_dropped_at_its_deadline(client, link_log):
    ctl = Controller()
    try:
        source = client(ctl.port, hello_timeout=0.3)
        peer = ctl.accept()
        peer.frame()
        start = time.monotonic()
        stop = threading.Event()

        def trickle() -> None:
            for byte in HELLO[:-1]:
                if stop.wait(0.03):
                    return
                try:
                    peer.sock.send(bytes([byte]))
                except OSError:
                    return

        thread = threading.Thread(target=trickle, daemon=True)
        thread.start()
        assert peer.closed_by_peer(TIMEOUT)
        assert time.monotonic() - start < 1.2  # trickling did not extend it (1.9 s if it had)
        stop.set()
        thread.join(TIMEOUT)
        assert source.handshakes_dropped == 1 and not source.connected
        assert any(
            "no hello from the controller within 0.3 s; connection dropped, retrying" in m
            for m in messages(link_log)
        )
        again = ctl.accept()  # the source retries; a prompt hello links
        again.hello()
        assert source.wait_connected(TIMEOUT)
        again.close()
        peer.close()
    finally:
        ctl.close()


@pytest.mark.parametrize("first", [b"\n" * 3, b"[" * 3000 + b"\n"])
def test_a_bad_first_frame_ends_the_handshake_and_counts(server, link_log, first):
    source = server()
    peer = Peer.connect(source.port)
    peer.frame()
    peer.send(first + HELLO)
    if first.strip():  # blank lines are ignored; a deep one is a bad hello
        assert peer.closed_by_peer()
        assert wait_for(lambda: source.handshakes_dropped == 1)
        assert any(
            "dropped: bad hello: byte 0: frame nests arrays or objects deeper than 16" in m
            for m in messages(link_log)
        )
    else:
        assert source.wait_connected(TIMEOUT)
        assert source.handshakes_dropped == 0
    peer.close()
