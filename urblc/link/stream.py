"""The urblc protocol over TCP streams: what the client and the server sources share.

The urblc-protocol sources (``TcpClientSource``, ``TcpServerSource``) share
``StreamSource``: one ``select`` loop over non-blocking sockets, woken through a socket
pair when a state frame is queued or the source is closed. ``_Conn`` is one controller
connection (connecting, awaiting its hello, or ready); ``_tune`` sets a socket up for it.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import select
import socket
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from urblc.errors import ProtocolError, UrblcError
from urblc.link.protocol import FrameReader, encode, hello_simulator, parse_command, state_frame
from urblc.link.sources import (
    _SELECT_MAX,
    CONNECT_TIMEOUT,
    OUTBOX_LIMIT,
    SEND_BUFFER,
    LiveSource,
    ToCommand,
    check_hello,
    convert_command,
    log,
)

_CONNECTING, _HELLO, _READY = "connecting", "hello", "ready"


@dataclass(eq=False)
class _Conn:
    """One controller connection of a stream source."""

    sock: socket.socket
    peer: str
    state: str
    deadline: float  # connect / hello deadline (monotonic)
    reader: FrameReader = field(default_factory=FrameReader)
    out: bytearray = field(default_factory=bytearray)  # our hello, not yet sent
    fed: int = 0  # bytes received so far (stream offsets)
    name: str = ""
    open: bool = True


def _tune(sock: socket.socket) -> None:
    sock.setblocking(False)
    try:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SEND_BUFFER)
    except OSError:  # not fatal: defaults work, only slower / staler
        pass


class StreamSource(LiveSource):
    """The urblc protocol over one TCP stream: hellos, command frames in, state frames out."""

    def __init__(
        self,
        thrusters: Sequence[str],
        control_period: float,
        vehicle_name: str,
        to_command: ToCommand,
        hold: float,
        hello_timeout: float,
        label: str,
    ) -> None:
        names = [str(name) for name in thrusters]
        super().__init__(len(names), hold, label)
        if not (hello_timeout > 0 and math.isfinite(hello_timeout)):
            raise UrblcError(f"the hello time-out must be a positive number: {hello_timeout}")
        self.thruster_names = names
        self.hello_timeout = float(hello_timeout)
        self._to_command = to_command
        self._hello = encode(hello_simulator(vehicle_name, names, float(control_period)))
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._outbox: collections.deque[bytes] = collections.deque()
        self._outbytes = 0
        self._inflight: memoryview | None = None
        self._drop_logged = False
        self._encode_logged = False
        self._active: _Conn | None = None
        self._pending: list[_Conn] = []
        self.handshakes_dropped = 0  # connections dropped before their hello was accepted

    # --- the run loop's side ------------------------------------------------------------
    def observe(self, t: float, q: np.ndarray, y: np.ndarray, thrust: np.ndarray) -> None:
        """Queue a state frame for the controller (dropped when none is linked)."""
        if not self._connected.is_set():
            return
        try:
            data = encode(
                state_frame(
                    float(t),
                    [float(v) for v in q[:3]],
                    [float(v) for v in q[3:7]],
                    [float(v) for v in y[0:3]],
                    [float(v) for v in y[3:6]],
                    [float(v) for v in thrust],
                    self._applied_seq,
                )
            )
        except (ProtocolError, ValueError) as err:
            if not self._encode_logged:
                self._encode_logged = True
                log.warning("%s: state frame not sent: %s (logged once)", self.label, err)
            return
        first_drop = False
        with self._lock:
            self._outbox.append(data)
            self._outbytes += len(data)
            while self._outbytes > OUTBOX_LIMIT and len(self._outbox) > 1:
                self._outbytes -= len(self._outbox.popleft())
                self.dropped += 1
                if not self._drop_logged:
                    first_drop = self._drop_logged = True
        if first_drop:
            log.warning(
                "%s: the controller is not reading state frames; dropping the oldest "
                "(logged once per connection)",
                self.label,
            )
        self._wake()

    def _wake(self) -> None:
        with contextlib.suppress(OSError):  # full (a wake-up is pending anyway) or closed
            self._wake_w.send(b"\0")

    # --- the link thread ----------------------------------------------------------------
    def _listeners(self) -> list[socket.socket]:
        """Listening sockets to watch (the server's)."""
        return []

    def _housekeeping(self, now: float) -> float:
        """Start connects etc.; return the longest wait [s] before the next call."""
        return _SELECT_MAX

    def _accept(self, sock: socket.socket) -> None:
        """A listening socket is readable."""

    def _dropped(self, conn: _Conn, was_ready: bool, reason: str, level: int) -> None:
        """A connection ended (the client overrides this: log once, schedule the reconnect)."""
        if not was_ready:
            log.log(level, "%s: connection from %s dropped: %s", self.label, conn.peer, reason)

    def _conns(self) -> list[_Conn]:
        return [*self._pending, *([self._active] if self._active is not None else [])]

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            wait = self._housekeeping(now)
            for conn in self._conns():
                if conn.state != _READY and now >= conn.deadline:
                    if conn.state == _CONNECTING:
                        why = f"connect timed out after {self.connect_timeout:g} s"
                    else:
                        why = f"no hello from the controller within {self.hello_timeout:g} s"
                    self._drop(conn, why, logging.WARNING)
            conns = self._conns()
            for conn in conns:
                if conn.state != _READY:
                    wait = min(wait, conn.deadline - now)
            readable = [self._wake_r, *self._listeners()]
            readable += [c.sock for c in conns if c.state != _CONNECTING]
            writable = [c.sock for c in conns if c.state == _CONNECTING or c.out]
            active = self._active
            if active is not None and (self._inflight is not None or self._outbox):
                writable.append(active.sock)
            r, w, _ = select.select(readable, writable, [], max(0.0, wait))
            if self._wake_r in r:
                try:
                    while self._wake_r.recv(4096):
                        pass
                except OSError:
                    pass
            for sock in self._listeners():
                if sock in r:
                    self._accept(sock)
            for conn in conns:
                if conn.open and conn.sock in w:
                    self._writable(conn)
                if conn.open and conn.sock in r:
                    self._readable(conn)

    @property
    def connect_timeout(self) -> float:
        """[s] the client's connect time-out (unused by the server)."""
        return CONNECT_TIMEOUT

    def _cleanup(self) -> None:
        for conn in self._conns():
            conn.sock.close()
        self._pending, self._active = [], None
        for sock in (*self._listeners(), self._wake_r, self._wake_w):
            sock.close()

    def _adopt(self, sock: socket.socket, peer: str, state: str, deadline: float) -> _Conn:
        conn = _Conn(sock, peer, state, deadline)
        if state == _HELLO:
            conn.out += self._hello
        self._pending.append(conn)
        return conn

    def _connected_now(self, conn: _Conn) -> None:
        """A non-blocking connect finished: send our hello, await theirs."""
        conn.state = _HELLO
        conn.deadline = time.monotonic() + self.hello_timeout
        conn.out += self._hello

    def _connect_failed(self, conn: _Conn, err: int) -> None:
        """The client overrides this; a server never connects."""
        self._drop(conn, f"connect failed: {err}", logging.WARNING)

    def _writable(self, conn: _Conn) -> None:
        if conn.state == _CONNECTING:
            err = conn.sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
            if err:
                self._connect_failed(conn, err)
                return
            self._connected_now(conn)
        try:
            if conn.out:
                sent = conn.sock.send(conn.out)
                del conn.out[:sent]
            if conn is self._active and not conn.out:
                self._send_states(conn)
        except BlockingIOError:
            pass
        except OSError as err:
            self._drop(conn, f"send failed ({err.strerror or err})", logging.INFO)

    def _send_states(self, conn: _Conn) -> None:
        while True:
            if self._inflight is None:
                with self._lock:
                    if not self._outbox:
                        return
                    frame = self._outbox.popleft()
                    self._outbytes -= len(frame)
                self._inflight = memoryview(frame)
            sent = conn.sock.send(self._inflight)
            if sent < len(self._inflight):
                self._inflight = self._inflight[sent:]
                return
            self._inflight = None
            self.sent += 1

    def _readable(self, conn: _Conn) -> None:
        try:
            data = conn.sock.recv(65536)
        except BlockingIOError:
            return
        except OSError as err:
            self._drop(conn, f"receive failed ({err.strerror or err})", logging.INFO)
            return
        if not data:
            self._drop(conn, "disconnected", logging.INFO)
            return
        start = 0
        while start < len(data) and conn.open:
            end = data.find(b"\n", start)
            piece = data[start : end + 1] if end >= 0 else data[start:]
            frame_start = conn.fed - conn.reader.pending
            conn.fed += len(piece)
            start += len(piece)
            for item in conn.reader.feed(piece):
                if isinstance(item, ProtocolError):
                    self._reject(conn, item)
                else:
                    self._frame(conn, item, frame_start)
                if not conn.open:
                    return

    def _reject(self, conn: _Conn, err: ProtocolError) -> None:
        self.rejected += 1
        if conn.state != _READY:
            self._drop(conn, f"bad hello: {err}", logging.WARNING)
        else:
            log.warning("%s: rejected frame: %s", self.label, err)

    def _frame(self, conn: _Conn, frame: dict[str, Any], offset: int) -> None:
        try:
            self._use(conn, frame, offset)
        except Exception as err:  # a bug in checking one frame must not take the link down
            self.rejected += 1
            log.exception(
                "%s: rejected frame: byte %d: not checked (a bug: %s)",
                self.label,
                offset,
                type(err).__name__,
            )
            if conn.open and conn.state != _READY:
                self._drop(conn, f"bad hello: byte {offset}: not checked", logging.WARNING)

    def _use(self, conn: _Conn, frame: dict[str, Any], offset: int) -> None:
        if conn.state != _READY:
            try:
                conn.name = check_hello(frame)
            except ProtocolError as err:
                self.rejected += 1
                self._drop(conn, f"byte {offset}: {err}", logging.WARNING)
                return
            self._promote(conn)
            return
        try:
            cmd = parse_command(frame, self.n)
            u = convert_command(self._to_command, cmd, self.n)
        except ProtocolError as err:
            self._reject(conn, ProtocolError(str(err), offset))
            return
        self._set_command(u, cmd.seq)

    def _promote(self, conn: _Conn) -> None:
        """A controller's hello checked out: it is now the one flying."""
        self._pending.remove(conn)
        if self._active is not None:
            old = self._active
            self._close(old)
            log.info(
                "%s: controller '%s' (%s) replaced by '%s' (%s)",
                self.label,
                old.name,
                old.peer,
                conn.name,
                conn.peer,
            )
        conn.state = _READY
        self._active = conn
        with self._lock:
            self._outbox.clear()
            self._outbytes = 0
        self._inflight = None
        self._drop_logged = False
        self._connected.set()
        self._ready(conn)

    def _ready(self, conn: _Conn) -> None:
        log.info("%s: controller '%s' linked (%s)", self.label, conn.name, conn.peer)

    def _close(self, conn: _Conn) -> None:
        conn.open = False
        conn.sock.close()
        if conn in self._pending:
            self._pending.remove(conn)

    def _drop(self, conn: _Conn, reason: str, level: int) -> None:
        """End a connection: log why; a linked controller's command is then held, then zero."""
        was_ready = conn is self._active
        if conn.state == _HELLO and conn.open:
            self.handshakes_dropped += 1
        if was_ready:
            self._active = None
            self._connected.clear()
            self._inflight = None
            if conn.reader.pending:
                self.rejected += 1
                log.warning(
                    "%s: rejected frame: byte %d: truncated frame (%d bytes, no newline) at "
                    "disconnect",
                    self.label,
                    conn.fed - conn.reader.pending,
                    conn.reader.pending,
                )
            log.log(
                level,
                "%s: controller '%s' (%s) %s; holding its last command for %g s",
                self.label,
                conn.name,
                conn.peer,
                reason,
                self.hold,
            )
            self._link_lost()
        self._dropped(conn, was_ready, reason, level)
        self._close(conn)  # last: whoever sees the close also sees the log and the state
