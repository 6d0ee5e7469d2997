"""``tcp://HOST:PORT``: urblc connects to a controller that serves urblc protocol frames."""

from __future__ import annotations

import errno
import logging
import math
import os
import socket
import time
from collections.abc import Sequence

from urblc.errors import UrblcError
from urblc.link.sources import (
    _SELECT_MAX,
    BACKOFF_MAX,
    BACKOFF_MIN,
    CONNECT_TIMEOUT,
    HELLO_TIMEOUT,
    HOLD,
    ToCommand,
    log,
    unresolved,
)
from urblc.link.stream import _CONNECTING, StreamSource, _Conn, _tune

_IN_PROGRESS = (0, errno.EINPROGRESS, errno.EWOULDBLOCK, errno.EALREADY)


class TcpClientSource(StreamSource):
    """Flies the simulation from a controller listening at ``host:port``.

    Connects in the background and keeps doing so: a refused connection is normal at
    start ("controller not there yet"), a connect is abandoned after ``connect_timeout``
    seconds, and attempts are spaced by a back-off of 0.1 s doubling to 1 s (0.1 s again
    after a controller that was linked goes away). Each failure reason is logged once
    until a controller is linked. On connecting, urblc sends its hello; the controller's
    hello must arrive within ``hello_timeout`` seconds and speak this protocol version,
    or the connection is dropped (and retried).
    """

    def __init__(
        self,
        host: str,
        port: int,
        thrusters: Sequence[str],
        control_period: float,
        vehicle_name: str,
        to_command: ToCommand,
        hold: float = HOLD,
        connect_timeout: float = CONNECT_TIMEOUT,
        hello_timeout: float = HELLO_TIMEOUT,
    ) -> None:
        if not (connect_timeout > 0 and math.isfinite(connect_timeout)):
            raise UrblcError(f"the connect time-out must be a positive number: {connect_timeout}")
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise UrblcError(f"the controller's port must be 1 to 65535, got {port!r}")
        super().__init__(
            thrusters,
            control_period,
            vehicle_name,
            to_command,
            hold,
            hello_timeout,
            f"tcp://{host}:{port}",
        )
        self.host = host
        self.port = port
        self._connect_timeout = float(connect_timeout)
        self._next = 0.0  # monotonic time of the next connect attempt
        self._backoff = BACKOFF_MIN
        self._streak: set[str] = set()  # failure reasons logged since the last link
        self._start()

    @property
    def connect_timeout(self) -> float:
        """[s] a connect that takes longer is abandoned and retried."""
        return self._connect_timeout

    def _housekeeping(self, now: float) -> float:
        if self._active is None and not self._pending:
            if now >= self._next:
                self._connect(now)
            if not self._pending:
                return min(_SELECT_MAX, max(0.0, self._next - now))
        return _SELECT_MAX

    def _connect(self, now: float) -> None:
        try:
            infos = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_STREAM)
        except (socket.gaierror, UnicodeError) as err:
            self._failed(
                f"cannot resolve host '{self.host}' ({err}); retrying",
                logging.WARNING,
                unresolved(err),
            )
            return
        family, kind, proto, _, addr = infos[0]
        try:
            sock = socket.socket(family, kind, proto)
        except OSError as err:  # out of file descriptors, say
            self._failed(f"cannot open a socket ({err.strerror or err}); retrying", logging.WARNING)
            return
        _tune(sock)
        code = sock.connect_ex(addr)
        if code not in _IN_PROGRESS:
            sock.close()
            self._failed(*self._why(code))
            return
        peer = f"{self.host}:{self.port}"
        conn = self._adopt(sock, peer, _CONNECTING, now + self.connect_timeout)
        if code == 0:
            self._connected_now(conn)

    @staticmethod
    def _why(err: int) -> tuple[str, int, str]:
        if err == errno.ECONNREFUSED:
            return (
                "connection refused (controller not there yet); retrying",
                logging.INFO,
                "connection refused",
            )
        why = f"connect failed ({os.strerror(err)})"
        return f"{why}; retrying", logging.WARNING, why

    def _connect_failed(self, conn: _Conn, err: int) -> None:
        self._close(conn)
        self._failed(*self._why(err))

    def _failed(self, reason: str, level: int, short: str | None = None) -> None:
        """An attempt failed: log ``reason`` once per streak; keep ``short`` for ``wait_linked``."""
        self._why_not = short or reason.removesuffix("; retrying")
        if reason not in self._streak:
            self._streak.add(reason)
            log.log(level, "%s: %s", self.label, reason)
        self._next = time.monotonic() + self._backoff
        self._backoff = min(2 * self._backoff, BACKOFF_MAX)

    def _ready(self, conn: _Conn) -> None:
        self._streak.clear()
        self._backoff = BACKOFF_MIN
        super()._ready(conn)

    def _dropped(self, conn: _Conn, was_ready: bool, reason: str, level: int) -> None:
        if was_ready:
            self._backoff = BACKOFF_MIN
            self._next = time.monotonic() + BACKOFF_MIN
        else:
            self._failed(f"{reason}; connection dropped, retrying", level, reason)
