"""The ROS bridge's TCP side, ROS-free: one simulator at a time, the latest command re-sent.

A sibling of ``ros_bridge.py``, imported the same two ways (see there).
"""

from __future__ import annotations

import contextlib
import math
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

if __package__:  # imported as urblc.link.ros_relay (tests, the venv)
    from urblc.link import protocol
    from urblc.link.ros_messages import State, parse_state
else:  # beside ros_bridge.py run as a script by a python without urblc
    import protocol  # type: ignore[no-redef]
    from ros_messages import State, parse_state  # type: ignore[no-redef]

NAME = "ros_bridge"
RESEND_RATE = 20.0  # [Hz]
RETRY = 1.0  # [s] between connection attempts (client mode)
IO_TIMEOUT = 0.5  # [s] socket time-out, so threads notice shutdown
WARN_EVERY = 5.0  # [s] at most one warning of a kind this often


class Log:
    """Where the relay reports (the node passes rospy's functions)."""

    def __init__(
        self,
        info: Callable[[str], Any] = print,
        warn: Callable[[str], Any] = print,
        error: Callable[[str], Any] = print,
    ) -> None:
        self.info, self.warn, self.error = info, warn, error


class _Connection:
    """One simulator: a socket with a frame reader and a send lock."""

    def __init__(self, sock: socket.socket, peer: str) -> None:
        sock.settimeout(IO_TIMEOUT)
        self.sock = sock
        self.peer = peer
        self.reader = protocol.FrameReader()
        self.thrusters: int | None = None  # from the simulator's hello
        self.greeted = False  # its hello arrived: commands may flow
        self.lock = threading.Lock()
        self.open = True

    def send(self, frame: dict[str, Any]) -> bool:
        data = protocol.encode(frame)
        with self.lock:
            if not self.open:
                return False
            try:
                self.sock.sendall(data)
            except OSError:  # a time-out mid-frame breaks the stream too
                self._close()
                return False
        return True

    def close(self) -> None:
        with self.lock:
            self._close()

    def _close(self) -> None:
        if self.open:
            self.open = False
            with contextlib.suppress(OSError):
                self.sock.shutdown(socket.SHUT_RDWR)
            self.sock.close()


class Relay:
    """The bridge's TCP side: one simulator at a time, the latest command kept and re-sent.

    ``mode`` "server": listen on host:port, a newer connection replaces an older one, a
    closed one is followed by waiting for the next. "client": connect to ``urblc serve``
    at host:port and retry every ``RETRY`` s while it is not there. ``on_state`` gets each
    valid state frame; malformed frames are reported (at most every ``WARN_EVERY`` s per
    kind) and ignored.
    """

    def __init__(
        self,
        mode: str,
        host: str,
        port: int,
        on_state: Callable[[State], None],
        log: Log | None = None,
        resend_rate: float = RESEND_RATE,
    ) -> None:
        if mode not in ("server", "client"):
            raise ValueError(f"mode must be 'server' or 'client', got {mode!r}")
        if not (0 <= port <= 65535) or (mode == "client" and port == 0):
            raise ValueError(f"port must be within 1..65535, got {port}")
        if not (resend_rate > 0 and math.isfinite(resend_rate)):
            raise ValueError(f"resend_rate must be a positive number of Hz, got {resend_rate}")
        self.mode, self.host, self.port = mode, host, port
        self.on_state = on_state
        self.log = log or Log()
        self.resend_period = 1.0 / resend_rate
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._conn: _Connection | None = None
        self._latest: dict[str, Any] | None = None
        self._seq = 0
        self._listener: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._warned: dict[str, float] = {}

    # public ---------------------------------------------------------------------------

    def start(self) -> None:
        """Listen (server: raises ``OSError`` if the port is taken) and start the threads."""
        if self.mode == "server":
            family = socket.getaddrinfo(
                self.host, self.port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
            )[0][0]
            sock = socket.create_server((self.host, self.port), family=family, backlog=4)
            sock.settimeout(IO_TIMEOUT)
            self._listener = sock
            self.port = sock.getsockname()[1]
            self._spawn(self._serve)
        else:
            self._spawn(self._dial)
        self._spawn(self._resend)

    def stop(self) -> None:
        """Close everything; the threads end within ``IO_TIMEOUT``."""
        self._stop.set()
        conn = self._conn
        if conn is not None:
            conn.close()
        if self._listener is not None:
            self._listener.close()
        for thread in self._threads:
            if thread is not threading.current_thread():
                thread.join(timeout=2 * IO_TIMEOUT + 1.0)

    def command(self, frame: dict[str, Any]) -> None:
        """Make ``frame`` the latest command (numbered) and send it now if connected.

        Raises ``ValueError`` for a frame the wire cannot carry (over ``MAX_FRAME``).
        """
        with self._lock:
            latest = {**frame, "seq": self._seq + 1}
            try:
                protocol.encode(latest)
            except protocol.ProtocolError as err:
                raise ValueError(str(err)) from None
            self._seq += 1
            self._latest = latest
            conn = self._conn
        if conn is not None:
            self._send(conn, latest)

    @property
    def connected(self) -> bool:
        """Whether a simulator is connected now."""
        conn = self._conn
        return conn is not None and conn.open

    # threads ----------------------------------------------------------------------------

    def _spawn(self, target: Callable[[], None]) -> None:
        thread = threading.Thread(target=target, name=f"urblc-{target.__name__}", daemon=True)
        self._threads.append(thread)
        thread.start()

    def _serve(self) -> None:
        assert self._listener is not None
        while not self._stop.is_set():
            try:
                sock, addr = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                if not self._stop.is_set():
                    self.log.error("the listening socket failed; no more simulators")
                return
            conn = self._attach(sock, f"{addr[0]}:{addr[1]}")
            threading.Thread(
                target=self._read, args=(conn,), name="urblc-read", daemon=True
            ).start()

    def _dial(self) -> None:
        while not self._stop.is_set():
            try:
                sock = socket.create_connection((self.host, self.port), timeout=2.0)
            except OSError as err:
                self._warn(
                    "dial",
                    f"no urblc serve at {self.host}:{self.port} ({err.strerror or err}); "
                    f"retrying every {RETRY:g} s",
                )
                self._stop.wait(RETRY)
                continue
            self._read(self._attach(sock, f"{self.host}:{self.port}"))
            self._stop.wait(RETRY)

    def _attach(self, sock: socket.socket, peer: str) -> _Connection:
        conn = _Connection(sock, peer)
        with self._lock:
            old, self._conn = self._conn, conn
        if old is not None and old.open:
            self.log.warn(f"simulator {peer} connected; dropping {old.peer}")
            old.close()
        self.log.info(f"simulator connected: {peer}")
        conn.send(protocol.hello_controller(NAME))
        return conn

    def _read(self, conn: _Connection) -> None:
        why = "closed the connection"
        while not self._stop.is_set() and conn.open:
            try:
                data = conn.sock.recv(65536)
            except TimeoutError:
                continue
            except OSError as err:
                why = f"connection failed ({err.strerror or err})"
                break
            if not data:
                break
            for item in conn.reader.feed(data):
                if isinstance(item, protocol.ProtocolError):
                    self._warn("frame", f"bad frame from {conn.peer} ignored: {item}")
                else:
                    self._handle(conn, item)
        if conn.reader.pending:
            self._warn("frame", f"{conn.peer} left a truncated frame ({conn.reader.pending} B)")
        conn.close()
        with self._lock:
            if self._conn is conn:
                self._conn = None
        if not self._stop.is_set():
            wait = "waiting for the next" if self.mode == "server" else "reconnecting"
            self.log.warn(f"simulator {conn.peer} {why}; {wait}")

    def _handle(self, conn: _Connection, frame: dict[str, Any]) -> None:
        if "state" in frame:
            try:
                state = parse_state(frame)
            except protocol.ProtocolError as err:
                self._warn("state", f"bad state frame from {conn.peer} ignored: {err}")
                return
            try:
                self.on_state(state)
            except Exception as err:  # e.g. publishing while ROS shuts down
                self._warn("publish", f"state not published: {type(err).__name__}: {err}")
        elif frame.get("hello") == "simulator":
            if frame.get("urblc") != protocol.VERSION:
                self.log.error(
                    f"{conn.peer} speaks protocol {frame.get('urblc')!r}, "
                    f"this bridge {protocol.VERSION}; disconnecting"
                )
                conn.close()
                return
            names = frame.get("thrusters")
            conn.thrusters = len(names) if isinstance(names, list) else None
            conn.greeted = True
            self.log.info(
                f"simulating {frame.get('vehicle')!r}: {conn.thrusters} thrusters, "
                f"control period {frame.get('control_period')} s"
            )
            with self._lock:
                latest = self._latest
            if latest is not None:  # what ROS said before this simulator came
                self._send(conn, latest)
        elif "hello" in frame:
            self.log.error(
                f"{conn.peer} is not a simulator (hello {str(frame['hello'])[:40]!r}); "
                "disconnecting"
            )
            conn.close()
        elif "error" in frame:
            self._warn("error", f"simulator {conn.peer}: {str(frame['error'])[:200]}")
        else:
            keys = ", ".join(sorted(frame)[:6])
            self._warn("unknown", f"unknown frame from {conn.peer} ignored (keys: {keys})")

    def _resend(self) -> None:
        while not self._stop.wait(self.resend_period):
            with self._lock:
                conn, latest = self._conn, self._latest
            if conn is not None and latest is not None:
                self._send(conn, latest)

    def _send(self, conn: _Connection, frame: dict[str, Any]) -> None:
        if not conn.greeted:  # commands flow only after both hellos
            return
        n = conn.thrusters
        if frame["cmd"] == "thrusters" and n is not None and len(frame["u"]) != n:
            self._warn(
                "count",
                f"thruster_commands has {len(frame['u'])} values, the vehicle {n} "
                "thrusters; not sent",
            )
            return
        conn.send(frame)

    def _warn(self, kind: str, message: str) -> None:
        now = time.monotonic()
        if now - self._warned.get(kind, -math.inf) >= WARN_EVERY:
            self._warned[kind] = now
            self.log.warn(message)
