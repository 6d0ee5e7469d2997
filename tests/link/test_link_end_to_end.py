"""The bundled BlueROV2 flown by a fake controller over TCP, paced to the wall clock."""

from __future__ import annotations

import json
import socket
import threading

import numpy as np
from linkfakes import TIMEOUT, wait_for

from urblc.link.client import TcpClientSource
from urblc.link.protocol import Command
from urblc.link.server import TcpServerSource
from urblc.runtime.simulate import simulate


class SurgeController(threading.Thread):
    """Commands surge 0.6 by 6-DOF demand frames and records the state frames."""

    def __init__(self, sock: socket.socket) -> None:
        super().__init__(daemon=True)
        self.sock = sock
        self.sock.settimeout(TIMEOUT)
        self.hello: dict = {}
        self.states: list[dict] = []
        self.stop = threading.Event()

    def run(self) -> None:
        reader = self.sock.makefile("rb")
        self.hello = json.loads(reader.readline())
        self.sock.sendall(b'{"urblc": 1, "hello": "controller", "name": "surge"}\n')
        seq = 0
        self.send(seq)
        while not self.stop.is_set():
            try:
                line = reader.readline()
            except (TimeoutError, OSError):
                break
            if not line:
                break
            self.states.append(json.loads(line))
            if len(self.states) % 10 == 0:  # a new command now and then (same demand)
                seq += 1
                self.send(seq)

    def send(self, seq: int) -> None:
        frame = {"cmd": "demand", "demand": [0.6, 0, 0, 0, 0, 0], "seq": seq}
        self.sock.sendall(json.dumps(frame).encode() + b"\n")


def fly(bluerov2, source, duration: float = 2.0):
    assert wait_for(lambda: np.any(source.command(0.0) != 0.0))  # the first command is in
    return simulate(bluerov2, source, duration, realtime=20.0)


def check(bluerov2, traj, ctl, source) -> None:
    assert traj.q[-1, 0] > 0.05  # moved forward [m]
    assert abs(traj.q[-1, 1]) < 0.02 * traj.q[-1, 0] + 1e-3  # and straight
    expected = bluerov2.allocation.demand_to_command(np.array([0.6, 0, 0, 0, 0, 0]))
    assert np.allclose(traj.command[1:], np.clip(expected, -1, 1))
    assert len(traj.time) == 21  # every CSV row is there
    # one state frame per control period; on a loaded machine the link thread may fall
    # behind the (20 x real time) run, and then the oldest queued frames are dropped
    assert wait_for(lambda: source.sent + source.dropped == 100)
    assert wait_for(lambda: len(ctl.states) == source.sent)
    assert len(ctl.states) >= 30
    times = [s["state"] for s in ctl.states]
    assert times == sorted(times) and times[-1] == 2.0
    last = ctl.states[-1]
    assert last["position"][0] == traj.q[-1, 0]
    assert last["linear"][0] > 0.05 and last["seq"] is not None
    assert len(last["thrust"]) == 6 and last["thrust"][0] > 0


def test_bluerov2_flies_forward_on_demand_frames_as_a_client(bluerov2):
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(TIMEOUT)

    def to_command(cmd: Command) -> np.ndarray:
        assert cmd.kind == "demand"
        return bluerov2.allocation.demand_to_command(np.array(cmd.values))

    with TcpClientSource(
        "127.0.0.1",
        listener.getsockname()[1],
        bluerov2.thruster_names,
        bluerov2.run.control_period,
        bluerov2.name,
        to_command,
    ) as source:
        sock, _ = listener.accept()
        ctl = SurgeController(sock)
        ctl.start()
        traj = fly(bluerov2, source)
        check(bluerov2, traj, ctl, source)
        assert ctl.hello["vehicle"] == bluerov2.name
        assert ctl.hello["thrusters"] == bluerov2.thruster_names
    ctl.stop.set()
    ctl.join(TIMEOUT)
    sock.close()
    listener.close()


def test_bluerov2_flies_forward_when_served(bluerov2):
    def to_command(cmd: Command) -> np.ndarray:
        return bluerov2.allocation.demand_to_command(np.array(cmd.values))

    with TcpServerSource(
        0,
        thrusters=bluerov2.thruster_names,
        control_period=bluerov2.run.control_period,
        vehicle_name=bluerov2.name,
        to_command=to_command,
    ) as source:
        sock = socket.create_connection(("127.0.0.1", source.port), timeout=TIMEOUT)
        ctl = SurgeController(sock)
        ctl.start()
        traj = fly(bluerov2, source)
        check(bluerov2, traj, ctl, source)
    ctl.stop.set()
    ctl.join(TIMEOUT)
    sock.close()


def test_bluerov2_flies_forward_from_a_modelica_bridge_node(bluerov2):
    from linkfakes import ModelicaNode

    from urblc.link.modelica import ModelicaBridgeSource

    forward = list(bluerov2.allocation.demand_to_command(np.array([0.6, 0, 0, 0, 0, 0])))
    node = ModelicaNode(controller=lambda feedback: forward)
    try:
        with ModelicaBridgeSource("127.0.0.1", node.port, bluerov2.thruster_names) as source:
            traj = simulate(bluerov2, source, 2.0, realtime=10.0)
            assert wait_for(lambda: len(node.feedback) >= 2)
    finally:
        node.close()
    assert traj.q[-1, 0] > 0.02  # moved forward once the node's values came through
    assert np.allclose(traj.command[0], 0.0)  # zeros before the first reply
    assert np.allclose(traj.command[-1], forward, atol=1e-6)  # "%f": six decimals
    times = [fb[0] for fb in node.feedback]
    assert times == sorted(times) and all(len(fb) == 13 for fb in node.feedback)
