"""Fake controllers and a fake modelica_bridge node on 127.0.0.1, with plain sockets."""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
from collections.abc import Callable

import numpy as np

from urblc.errors import ProtocolError
from urblc.link.protocol import Command

NAMES = [f"t{i}" for i in range(1, 7)]
TIMEOUT = 2.0  # [s] the longest any single wait in these tests may take


def wait_for(predicate: Callable[[], object], timeout: float = TIMEOUT) -> bool:
    """Poll ``predicate`` every few milliseconds; whether it became true in time."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return bool(predicate())


def to_command(cmd: Command) -> np.ndarray:
    """Test mapping: thrusters as given; a demand's surge on every thruster; no joy."""
    if cmd.kind == "thrusters":
        return np.array(cmd.values)
    if cmd.kind == "demand":
        return np.full(6, cmd.values[0])
    raise ProtocolError("joy frames are not mapped in this test")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Peer:
    """One end of a controller connection, seen from the controller."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.sock.settimeout(TIMEOUT)
        self.buffer = b""

    @classmethod
    def connect(cls, port: int) -> Peer:
        return cls(socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT))

    def line(self) -> bytes:
        """The next raw line (without its newline)."""
        while b"\n" not in self.buffer:
            data = self.sock.recv(65536)
            if not data:
                raise EOFError("simulator closed the connection")
            self.buffer += data
        line, self.buffer = self.buffer.split(b"\n", 1)
        return line

    def frame(self) -> dict:
        return json.loads(self.line())

    def hello(self, version: int = 1, name: str = "fake") -> dict:
        """Read the simulator's hello, answer with ours; the simulator's hello."""
        theirs = self.frame()
        self.send({"urblc": version, "hello": "controller", "name": name})
        return theirs

    def send(self, frame: dict | bytes) -> int:
        """Send a frame (a dict is encoded with its newline); the bytes sent."""
        data = frame if isinstance(frame, bytes) else json.dumps(frame).encode() + b"\n"
        self.sock.sendall(data)
        return len(data)

    def closed_by_peer(self, timeout: float = TIMEOUT) -> bool:
        """Whether the simulator closes this connection within ``timeout`` (data is skipped)."""
        self.sock.settimeout(timeout)
        try:
            while self.sock.recv(65536):
                pass
        except TimeoutError:
            return False
        except OSError:
            return True
        return True

    def close(self) -> None:
        self.sock.close()


class Controller:
    """A controller that serves (the simulator connects to it) on 127.0.0.1."""

    def __init__(self, port: int = 0, rcvbuf: int | None = None) -> None:
        self.listener = socket.socket()
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if rcvbuf is not None:  # inherited by accepted sockets
            self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.listener.bind(("127.0.0.1", port))
        self.listener.listen(4)
        self.listener.settimeout(TIMEOUT)
        self.port = self.listener.getsockname()[1]

    def accept(self, timeout: float = TIMEOUT) -> Peer:
        self.listener.settimeout(timeout)
        sock, _ = self.listener.accept()
        return Peer(sock)

    def close(self) -> None:
        self.listener.close()


class ModelicaNode:
    """Behaves like the real modbridge_node: server; per connection ONE read of at most
    1023 bytes (not NUL-terminated), reply exactly 8 ``%f,`` values (its latest
    control_values; zeros before the first), close. ``controller`` (feedback values ->
    new control values) stands for the ROS controller: its answer reaches the model at
    the next exchange (the node's lag by one)."""

    def __init__(
        self,
        controller: Callable[[list[float]], list[float]] | None = None,
        reply: Callable[[int], bytes] | None = None,
        silent: bool = False,
    ) -> None:
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.listener.settimeout(0.05)
        self.port = self.listener.getsockname()[1]
        self.controller = controller
        self.reply = reply  # exchange index -> raw reply (overrides the values)
        self.silent = silent  # accept, read, never answer (until closed)
        self.control = [0.0] * 8
        self.received: list[bytes] = []
        self.feedback: list[list[float]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        held: list[socket.socket] = []
        while not self._stop.is_set():
            try:
                conn, _ = self.listener.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            conn.settimeout(TIMEOUT)
            try:
                raw = conn.recv(1023)  # one read, as the node does
            except OSError:
                conn.close()
                continue
            index = len(self.received)
            self.received.append(raw)
            text = raw.split(b"\0", 1)[0].decode()
            tokens = text.split(",")
            values = [float(v) for v in tokens[1:]]
            self.feedback.append(values)
            if self.silent:
                held.append(conn)
                continue
            if self.reply is not None:
                data = self.reply(index)
            else:
                data = "".join(f"{v:f}," for v in self.control).encode()
            with contextlib.suppress(OSError):
                conn.sendall(data)
            conn.close()
            if self.controller is not None:
                new = list(self.controller(values)) + [0.0] * 8
                self.control = new[:8]
        for conn in held:
            conn.close()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(TIMEOUT)
        self.listener.close()
