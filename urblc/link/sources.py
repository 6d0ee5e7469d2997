"""Live command sources: a controller flies the simulation over TCP (GitHub issue #3).

Every source does its networking in one background (daemon) thread; the simulation thread
only takes a lock for microseconds in ``command`` and ``observe``, so it never waits for
the network:

- ``command(t)`` returns the latest valid command (per-thruster u), already converted;
- ``observe(t, q, y, thrust)`` queues a state frame and returns; a controller that does not
  read them loses the oldest queued frames (logged once per connection), never the run.

This module holds what every source shares (``LiveSource``, the link's constants, the
command and hello checks); the urblc-protocol sources' stream machinery is in
``urblc.link.stream``.

When the link drops, the last command is held for ``hold`` seconds of *simulated* time
(counted from the first ``command(t)`` after the drop was noticed), then thrust is zero
until a controller sends a command again. Everything is logged on the ``urblc.link``
logger, one line per event; docs/protocol.md lists what.
"""

from __future__ import annotations

import logging
import math
import socket
import threading
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

from urblc.errors import ProtocolError, UrblcError
from urblc.link.protocol import VERSION, Command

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
MAX_NAME = 64  # characters of a controller's name kept (for the log)
_SELECT_MAX = 0.5  # [s] longest select() wait (deadlines are checked at least this often)
_NO_NAME = {  # getaddrinfo: the name does not exist (rather than: DNS down)
    code
    for code in (getattr(socket, "EAI_NONAME", None), getattr(socket, "EAI_NODATA", None))
    if code is not None
}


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
        self._why_not = "no answer yet"  # the last reason no controller is linked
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

    def wait_linked(
        self,
        timeout: float,
        position: Sequence[float] | None = None,
        rpy: Sequence[float] | None = None,
    ) -> None:
        """Block up to ``timeout`` seconds for a controller; ``UrblcError`` saying why if none.

        ``position`` [m] and ``rpy`` [rad] are the pose the run starts from, at rest: a
        ``modelica://`` source sends them as its first feedback (the node only answers
        feedback); the urblc-protocol sources ignore them.
        """
        if not (timeout >= 0 and math.isfinite(timeout)):
            raise UrblcError(f"the wait must be 0 or a positive number of seconds: {timeout}")
        if not self._connected.wait(timeout):
            raise self._not_linked(timeout)

    def _not_linked(self, timeout: float) -> UrblcError:
        return UrblcError(
            f"cannot reach the controller at {self.label} within {timeout:g} s ({self._why_not})"
        )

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
            self._why_not = "the link thread failed"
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
    if not isinstance(name, str) or not name:
        return "unnamed"
    if not name.isprintable():  # no control characters or lone surrogates into the log
        name = ascii(name)[1:-1]
    return name if len(name) <= MAX_NAME else name[: MAX_NAME - 3] + "..."


def unresolved(err: Exception) -> str:
    """What ``wait_linked`` says of a host name that did not resolve."""
    if isinstance(err, socket.gaierror) and err.errno in _NO_NAME:
        return "name not resolved"
    return f"name not resolved: {getattr(err, 'strerror', None) or err}"
