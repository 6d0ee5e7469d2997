"""Live command sources: a controller flies the simulation over TCP (GitHub issue #3).

Every source does its networking in one background (daemon) thread; the simulation thread
only takes a lock for microseconds in ``command`` and ``observe``, so it never waits for
the network:

- ``command(t)`` returns the latest valid command (per-thruster u), already converted;
- ``observe(t, q, y, thrust)`` queues a state frame and returns; a controller that does not
  read them loses the oldest queued frames (logged once per connection), never the run.

The urblc-protocol sources (``TcpClientSource``, ``TcpServerSource``) share
``StreamSource``: one ``select`` loop over non-blocking sockets, woken through a socket
pair when a state frame is queued or the source is closed.

When the link drops, the last command is held for ``hold`` seconds of *simulated* time
(counted from the first ``command(t)`` after the drop was noticed), then thrust is zero
until a controller sends a command again. Everything is logged on the ``urblc.link``
logger, one line per event; docs/protocol.md lists what.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import select
import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from urblc.errors import ProtocolError, UrblcError
from urblc.link.protocol import (
    VERSION,
    Command,
    FrameReader,
    encode,
    hello_simulator,
    parse_command,
    state_frame,
)

log = logging.getLogger("urblc.link")

_Source = TypeVar("_Source", bound="LiveSource")

ToCommand = Callable[[Command], np.ndarray]
"""Maps a validated protocol command to per-thruster u (the CLI injects it)."""

HOLD = 0.5  # [s] simulated time the last command is held after the link drops
CONNECT_TIMEOUT = 1.0  # [s] a TCP connect that takes longer is abandoned (then retried)
HELLO_TIMEOUT = 2.0  # [s] a controller must send its hello this soon after connecting
BACKOFF_MIN = 0.1  # [s] first wait before reconnecting; doubles on each failure ...
BACKOFF_MAX = 1.0  # [s] ... up to this
OUTBOX_LIMIT = 16 * 1024  # [bytes] state frames queued beyond the kernel's buffer
SEND_BUFFER = 64 * 1024  # [bytes] kernel send buffer asked for (bounds stale state frames)
MAX_PENDING = 4  # server: connections allowed to be mid-handshake at once
_SELECT_MAX = 0.5  # [s] longest select() wait (deadlines are checked at least this often)


class LiveSource:
    """What every live source shares: the latest command, hold-then-zero, threads, close.

    Subclasses start a thread running ``_run`` and call ``_set_command`` (a valid
    command arrived) and ``_link_lost`` (the controller went away) from it.
    """

    def __init__(self, thrusters: int, hold: float, label: str) -> None:
        if thrusters < 1:
            raise UrblcError("a live command source needs at least one thruster")
        if not (hold >= 0 and math.isfinite(hold)):
            raise UrblcError(f"the hold time must be 0 or a positive number of seconds: {hold}")
        self.n = thrusters
        self.hold = float(hold)
        self.label = label
        self._lock = threading.Lock()
        self._zero = np.zeros(thrusters)
        self._u = self._zero
        self._seq: int | None = None
        self._have = False  # a controller's command is being applied
        self._lost = False  # the link dropped; the hold starts at the next command(t)
        self._lost_at: float | None = None  # simulated time the hold started
        self._applied_seq: int | None = None
        self._stop = threading.Event()
        self._connected = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = False
        # counters, for summaries and tests (written by the link thread)
        self.received = 0  # commands accepted
        self.rejected = 0  # frames / replies rejected
        self.sent = 0  # state frames (or feedback messages) sent
        self.dropped = 0  # state frames dropped for a controller that does not read

    # --- the run loop's side ------------------------------------------------------------
    def command(self, t: float) -> np.ndarray:
        """The latest valid command u (n floats in [-1, 1]); zeros without a controller."""
        with self._lock:
            if self._lost:
                self._lost = False
                if self._lost_at is None:
                    self._lost_at = t
            if self._lost_at is not None and t - self._lost_at >= self.hold - 1e-9:
                log.info(
                    "%s: no controller command for %g s: thrust set to zero", self.label, self.hold
                )
                self._u, self._seq, self._have, self._lost_at = self._zero, None, False, None
            self._applied_seq = self._seq
            return self._u.copy()

    @property
    def connected(self) -> bool:
        """Whether a controller is linked right now."""
        return self._connected.is_set()

    def wait_connected(self, timeout: float) -> bool:
        """Block up to ``timeout`` seconds for a controller (for a CLI or a test, not a run)."""
        return self._connected.wait(timeout)

    def close(self) -> None:
        """Stop the link thread and close every socket (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._wake()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def __enter__(self: _Source) -> _Source:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the link thread's side ---------------------------------------------------------
    def _start(self) -> None:
        self._thread = threading.Thread(target=self._main, name="urblc-link", daemon=True)
        self._thread.start()

    def _main(self) -> None:
        try:
            self._run()
        except Exception:  # a bug: say so, and fly on with zero thrust rather than crash
            log.exception("%s: the link thread failed; thrust set to zero", self.label)
            with self._lock:
                self._u, self._seq, self._have, self._lost_at = self._zero, None, False, None
        finally:
            self._connected.clear()
            self._cleanup()

    def _run(self) -> None:
        raise NotImplementedError

    def _cleanup(self) -> None:
        """Close the thread's sockets (runs in the thread, at its end)."""

    def _wake(self) -> None:
        """Interrupt the thread's wait (a state frame is queued, or close)."""

    def _set_command(self, u: np.ndarray, seq: int | None) -> None:
        with self._lock:
            self._u, self._seq, self._have = u, seq, True
            self._lost, self._lost_at = False, None
        self.received += 1

    def _link_lost(self) -> None:
        with self._lock:
            if self._have and self._lost_at is None:
                self._lost = True


def convert_command(to_command: ToCommand, cmd: Command, n: int) -> np.ndarray:
    """``to_command(cmd)`` checked: n finite values, clipped to [-1, 1]; else ProtocolError."""
    try:
        u = np.asarray(to_command(cmd), dtype=float)
    except UrblcError as err:
        raise ProtocolError(f"{cmd.kind} command not usable: {err}") from None
    except Exception as err:  # the injected mapping failed on this frame: reject the frame
        raise ProtocolError(f"{cmd.kind} command not usable: {type(err).__name__}: {err}") from None
    if u.shape != (n,):
        raise ProtocolError(
            f"{cmd.kind} command maps to {u.size} thruster values; the vehicle has {n}"
        )
    if not np.all(np.isfinite(u)):
        raise ProtocolError(f"{cmd.kind} command maps to non-finite thruster values")
    return np.clip(u, -1.0, 1.0)


def check_hello(frame: dict[str, Any]) -> str:
    """The controller's name from its hello frame; ProtocolError if it is not one we speak."""
    if "hello" not in frame:
        raise ProtocolError("expected the controller's hello first")
    if frame.get("hello") != "controller":
        raise ProtocolError(f"expected a controller hello, got hello {frame.get('hello')!r}")
    version = frame.get("urblc")
    if version != VERSION or isinstance(version, bool):
        raise ProtocolError(
            f"controller speaks urblc protocol version {version!r}; this simulator speaks "
            f"version {VERSION}"
        )
    name = frame.get("name", "")
    return name if isinstance(name, str) and name else "unnamed"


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
