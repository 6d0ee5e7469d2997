"""The ROS bridge without ROS: its frames, its link side (ros_relay.Relay) against fake
simulators, and the bridge run as a script by a python without urblc."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from urblc.errors import ProtocolError
from urblc.link import protocol, ros_bridge, ros_messages, ros_relay

STATE = {
    "state": 0.02,
    "position": [1.0, 2.0, -3.0],
    "orientation": [0.0, 0.0, 0.0, 1.002],
    "linear": [0.5, 0.0, 0.0],
    "angular": [0.0, 0.0, 0.1],
    "thrust": [0.0] * 6,
    "seq": 3,
}
HELLO = {
    "urblc": 1,
    "hello": "simulator",
    "vehicle": "bluerov2",
    "thrusters": ["t1", "t2", "t3", "t4", "t5", "t6"],
    "control_period": 0.02,
}


def wait_for(predicate, timeout=5.0, what="condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Recorder:
    """A Log and an on_state that remember what they got."""

    def __init__(self):
        self.lines: list[tuple[str, str]] = []
        self.states: list[ros_messages.State] = []
        self.log = ros_relay.Log(
            lambda m: self.lines.append(("info", m)),
            lambda m: self.lines.append(("warn", m)),
            lambda m: self.lines.append(("error", m)),
        )

    def said(self, level, text):
        return any(lv == level and text in m for lv, m in self.lines)


class FakeSim:
    """A simulator's end of the link: reads frames, writes raw bytes."""

    def __init__(self, sock: socket.socket):
        self.sock = sock
        self.sock.settimeout(0.05)
        self.reader = protocol.FrameReader()
        self.frames: list[dict] = []
        self.eof = False

    @classmethod
    def connect(cls, port):
        return cls(socket.create_connection(("127.0.0.1", port), timeout=2.0))

    def send(self, *frames):
        for f in frames:
            self.sock.sendall(f if isinstance(f, bytes) else json.dumps(f).encode() + b"\n")

    def pump(self, seconds=0.0):
        end = time.monotonic() + seconds
        while True:
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                data = None
            except OSError:
                data = b""
            if data == b"":
                self.eof = True
            if data:
                self.frames += [f for f in self.reader.feed(data) if isinstance(f, dict)]
            if time.monotonic() >= end or self.eof:
                return self.frames

    def until(self, predicate, timeout=3.0, what="frame"):
        wait_for(lambda: predicate(self.pump()), timeout, what)

    def commands(self):
        return [f for f in self.frames if "cmd" in f]

    def close(self):
        self.sock.close()


@pytest.fixture
def server():
    rec = Recorder()
    relay = ros_relay.Relay("server", "127.0.0.1", 0, rec.states.append, rec.log, resend_rate=20.0)
    relay.start()
    try:
        yield relay, rec
    finally:
        relay.stop()


# --- frames from ROS messages ---------------------------------------------------------------


def test_demand_is_clipped_per_axis():
    frame = ros_messages.demand_frame((2.0, -0.5, -7.0), (0.0, 0.25, -1.5))
    assert frame == {"cmd": "demand", "demand": [1.0, -0.5, -1.0, 0.0, 0.25, -1.0]}
    protocol.parse_command(frame, 6)  # what the simulator accepts


def test_joy_and_thrusters_are_clipped_and_valid():
    joy = ros_messages.joy_frame([0.0, 1.0000001, -3.0], [0, 1])
    assert joy == {"cmd": "joy", "axes": [0.0, 1.0, -1.0], "buttons": [0, 1]}
    protocol.parse_command(joy, 6)
    thr = ros_messages.thrusters_frame([0.3, -2.0, 0.0, 0.0, 0.0, 1.5])
    assert thr["u"] == [0.3, -1.0, 0.0, 0.0, 0.0, 1.0]
    protocol.parse_command(thr, 6)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: ros_messages.demand_frame((math.nan, 0, 0), (0, 0, 0)), "demand must be finite"),
        (lambda: ros_messages.thrusters_frame([0.1, math.inf]), "thruster commands must be finite"),
        (lambda: ros_messages.thrusters_frame([]), "thruster_commands is empty"),
        (lambda: ros_messages.joy_frame([0.0] * 65, []), "at most 64 axes"),
    ],
)
def test_unusable_messages_are_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_state_parses_and_normalises_the_quaternion():
    state = ros_messages.parse_state(STATE)
    assert state.position == (1.0, 2.0, -3.0)
    assert state.orientation == (0.0, 0.0, 0.0, 1.0)
    assert state.linear == (0.5, 0.0, 0.0) and state.angular == (0.0, 0.0, 0.1)
    assert state.seq == 3 and state.t == 0.02


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"state": "x"}, "'state' must be a time"),
        ({"position": [1.0, 2.0]}, "'position' must be a list of 3 numbers"),
        ({"linear": [1.0, True, 0.0]}, "'linear' holds True"),
        ({"orientation": [0.0, 0.0, 0.0, 0.0]}, "orientation of norm 0"),
        ({"orientation": [0.0, 2.0, 0.0, 0.0]}, "orientation of norm 2, not a unit"),
        ({"angular": None}, "'angular' must be a list"),
    ],
)
def test_bad_states_say_what_is_wrong(change, message):
    with pytest.raises(ProtocolError, match=message):
        ros_messages.parse_state({**STATE, **change})


# --- the link -------------------------------------------------------------------------------


def test_server_greets_forwards_and_resends_the_latest(server):
    relay, rec = server
    relay.command(ros_messages.demand_frame((0.5, 0, 0), (0, 0, 0)))  # before any simulator
    sim = FakeSim.connect(relay.port)
    try:
        sim.until(lambda fs: len(fs) >= 1, what="the bridge's hello")
        assert sim.frames[0] == {"urblc": 1, "hello": "controller", "name": "ros_bridge"}
        sim.pump(0.2)
        assert len(sim.frames) == 1  # no command before the simulator's hello
        sim.send(HELLO)
        sim.until(lambda fs: len(fs) >= 2, what="the held command")
        assert sim.frames[1] == {"cmd": "demand", "demand": [0.5, 0, 0, 0, 0, 0], "seq": 1}
        relay.command(ros_messages.joy_frame([0.0, 0.0, 0.0, 0.0, 1.0], []))
        sim.until(lambda fs: any(f.get("cmd") == "joy" for f in fs), what="the joy frame")
        start = len(sim.commands())
        sim.pump(0.5)  # nothing new from ROS: the latest comes again at ~20 Hz
        again = sim.commands()[start:]
        assert 5 <= len(again) <= 15
        assert all(
            f == {"cmd": "joy", "axes": [0, 0, 0, 0, 1.0], "buttons": [], "seq": 2} for f in again
        )
        wait_for(lambda: rec.said("info", "simulating 'bluerov2': 6 thrusters"))
    finally:
        sim.close()


def test_bad_frames_are_logged_and_ignored(server):
    relay, rec = server
    sim = FakeSim.connect(relay.port)
    try:
        sim.send(HELLO, b"not json\n", {"state": 1.0, "position": [0, 0]}, [1, 2], STATE)
        sim.send(b"x" * 5000 + b"\n", {"what": 1}, {**STATE, "state": 0.04})
        wait_for(lambda: len(rec.states) == 2, what="the two good states")
        assert [s.t for s in rec.states] == [0.02, 0.04]
        assert rec.said("warn", "frame is not JSON")
        assert relay.connected  # the stream stays usable
    finally:
        sim.close()


def test_server_waits_for_the_next_simulator_and_replaces_a_stale_one(server):
    relay, rec = server
    relay.command(ros_messages.demand_frame((0, 0, 0.3), (0, 0, 0)))
    first = FakeSim.connect(relay.port)
    first.send(HELLO)
    first.until(lambda fs: len(fs) >= 2)
    first.close()
    wait_for(lambda: rec.said("warn", "closed the connection; waiting for the next"))
    wait_for(lambda: not relay.connected, what="the bridge to notice")
    second = FakeSim.connect(relay.port)
    third = None
    try:
        second.send(HELLO)
        second.until(lambda fs: any(f.get("cmd") == "demand" for f in fs))
        third = FakeSim.connect(relay.port)
        third.send(HELLO)
        third.until(lambda fs: any(f.get("cmd") == "demand" for f in fs))
        wait_for(lambda: rec.said("warn", "dropping 127.0.0.1"))
        second.until(lambda fs: second.eof, what="the older simulator to be dropped")
        assert relay.connected and third.pump(0.2) != []
    finally:
        second.close()
        if third is not None:
            third.close()


def test_wrong_thruster_count_is_not_sent(server):
    relay, rec = server
    sim = FakeSim.connect(relay.port)
    try:
        sim.send(HELLO)
        wait_for(lambda: rec.said("info", "simulating"))
        relay.command(ros_messages.thrusters_frame([0.1, 0.2]))
        sim.pump(0.3)
        assert not any(f.get("cmd") == "thrusters" for f in sim.frames)
        assert rec.said("warn", "thruster_commands has 2 values, the vehicle 6 thrusters")
    finally:
        sim.close()


def test_a_controller_connecting_to_the_bridge_is_disconnected(server):
    relay, rec = server
    sim = FakeSim.connect(relay.port)
    try:
        sim.send({"urblc": 1, "hello": "controller", "name": "oops"})
        wait_for(lambda: rec.said("error", "is not a simulator (hello 'controller')"))
        sim.until(lambda fs: sim.eof, what="the connection to close")
    finally:
        sim.close()


def test_other_protocol_version_is_disconnected(server):
    relay, rec = server
    sim = FakeSim.connect(relay.port)
    try:
        sim.send({**HELLO, "urblc": 2})
        wait_for(lambda: rec.said("error", "speaks protocol 2"))
        wait_for(lambda: not relay.connected)
    finally:
        sim.close()


def test_client_retries_until_urblc_serve_is_there_and_after_it_left():
    with socket.socket() as probe:  # a port nobody listens on (yet)
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    rec = Recorder()
    relay = ros_relay.Relay("client", "127.0.0.1", port, rec.states.append, rec.log)
    relay.start()
    listener = socket.socket()
    try:
        wait_for(lambda: rec.said("warn", "retrying every 1 s"), what="a retry note")
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", port))
        listener.listen(1)
        listener.settimeout(5.0)
        for _ in range(2):  # connects, then reconnects after the server side closed
            sock, _addr = listener.accept()
            sim = FakeSim(sock)
            sim.until(lambda fs: fs and fs[0].get("hello") == "controller")
            sim.send(HELLO, STATE)
            wait_for(lambda: len(rec.states) >= 1)
            rec.states.clear()
            sim.close()
        assert rec.said("warn", "closed the connection; reconnecting")
    finally:
        relay.stop()
        listener.close()


def test_a_command_too_long_for_the_wire_is_refused(server):
    relay, _rec = server
    with pytest.raises(ValueError, match="exceeds the 4096-byte limit"):
        relay.command(ros_messages.thrusters_frame([0.123456789] * 400))
    relay.command(ros_messages.thrusters_frame([0.5] * 6))  # the relay carries on


def test_server_listens_on_ipv6_loopback_too():
    if not socket.has_ipv6:
        pytest.skip("no IPv6")
    relay = ros_relay.Relay("server", "::1", 0, print, ros_relay.Log(print, print, print))
    try:
        relay.start()
    except OSError as err:
        pytest.skip(f"no IPv6 loopback here: {err}")
    try:
        with socket.create_connection(("::1", relay.port), timeout=2.0) as sock:
            sim = FakeSim(sock)
            sim.until(lambda fs: fs and fs[0].get("hello") == "controller")
    finally:
        relay.stop()


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="mode must be 'server' or 'client'"):
        ros_relay.Relay("listen", "127.0.0.1", 9092, print)
    with pytest.raises(ValueError, match=r"port must be within 1\.\.65535"):
        ros_relay.Relay("client", "127.0.0.1", 0, print)


def test_port_in_use_fails_at_start():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        relay = ros_relay.Relay("server", "127.0.0.1", taken.getsockname()[1], print)
        with pytest.raises(OSError):
            relay.start()


def run_script(*args: str, stdin: str = "") -> subprocess.CompletedProcess[str]:
    """The bridge run as a script, as the system python runs it: no site-packages (-S), so
    neither urblc nor numpy nor rospy; no PYTHON* variables (-E). Not -I: since 3.11 it
    implies -P, which keeps the script's own folder off the path."""
    return subprocess.run(
        [sys.executable, "-E", "-s", "-S", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=30,
        cwd="/",
    )


def test_script_runs_without_urblc_ros_or_numpy():
    """The node must run under a python that has rospy but not urblc's dependencies."""
    out = run_script(ros_bridge.__file__, "--help")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: /usr/bin/python3 ros_bridge.py")
    out = run_script(ros_bridge.__file__)  # past the wire format, then: no rospy here
    assert out.returncode == 1
    assert out.stdout == "" and out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith("urblc ros bridge: No module named 'rospy'; run it with")


def test_script_imports_the_wire_format_beside_it():
    """Run as a script, ``import protocol`` is urblc.link.protocol's file, plainly."""
    probe = (
        "import sys; m = sys.modules['protocol']; e = m.ProtocolError('bad', 7)\n"
        "same = sys.modules['ros_relay'].protocol is m is sys.modules['ros_messages'].protocol\n"
        "print(m.__file__, same, 'urblc' in sys.modules, str(e), e.offset, sep='|')\n"
    )
    out = run_script("-i", ros_bridge.__file__, "--help", stdin=probe)  # -i: probe after main
    lines = out.stdout.splitlines()
    assert lines[-1].split("|") == [
        str(Path(protocol.__file__).resolve()),
        "True",
        "False",
        str(ProtocolError("bad", 7)),
        "7",
    ], out.stderr


def test_nothing_in_urblc_edits_sys_path():
    root = Path(ros_bridge.__file__).resolve().parents[1]
    hits = [
        f"{path.relative_to(root.parent)}:{n}"
        for path in sorted(root.rglob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if "sys.path" in line
    ]
    assert not hits, hits


def test_threads_end_on_stop():
    relay = ros_relay.Relay("server", "127.0.0.1", 0, print, ros_relay.Log(print, print, print))
    relay.start()
    relay.stop()
    assert relay._threads and not any(t.is_alive() for t in relay._threads)


def test_sim_time_is_the_state_time_to_the_nanosecond():
    def as_pair(secs, nsecs):
        return (secs, nsecs)

    assert ros_bridge.sim_time(as_pair, 0.0) == (0, 0)
    assert ros_bridge.sim_time(as_pair, 1.5) == (1, 500_000_000)
    assert ros_bridge.sim_time(as_pair, 12345.000000001) == (12345, 1)
    assert ros_bridge.sim_time(as_pair, -1e-12) == (0, 0)
