"""``urblc serve``: the simulator listens and a controller connects to it."""

from __future__ import annotations

import logging
import socket
import time
from collections.abc import Sequence

from urblc.errors import UrblcError
from urblc.link.sources import HELLO_TIMEOUT, HOLD, MAX_PENDING, ToCommand, log
from urblc.link.stream import _HELLO, StreamSource, _tune


class TcpServerSource(StreamSource):
    """Listens on ``host:port`` (loopback by default; port 0 picks a free one, see ``port``).

    One controller flies at a time. A newcomer that completes its hello *replaces* the
    current controller, whose connection is closed (logged): a restarted controller must
    not be locked out by its own stale, half-open predecessor, and on loopback whoever
    connects is the user's. Connections that have not sent a valid hello yet never affect
    the current controller. Each has ``hello_timeout`` seconds from its accept to complete
    its hello (bytes trickling in do not extend it), and at most ``MAX_PENDING`` may be
    mid-handshake: a newcomer beyond that takes the slot of the one waiting longest, so
    slow or idle clients cannot lock a real controller (which sends its hello at once)
    out. Every connection dropped before its hello counts in ``handshakes_dropped``.
    """

    def __init__(
        self,
        port: int = 0,
        host: str = "127.0.0.1",
        *,
        thrusters: Sequence[str],
        control_period: float,
        vehicle_name: str,
        to_command: ToCommand,
        hold: float = HOLD,
        hello_timeout: float = HELLO_TIMEOUT,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise UrblcError(f"the port to listen on must be 0 to 65535, got {port!r}")
        try:
            family = socket.getaddrinfo(
                host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
            )[0][0]
            listener = socket.create_server((host, port), family=family, backlog=MAX_PENDING)
        except (OSError, UnicodeError) as err:
            why = getattr(err, "strerror", None) or str(err)
            raise UrblcError(f"cannot listen on {host}:{port}: {why}") from None
        listener.setblocking(False)
        self.host = host
        self.port: int = listener.getsockname()[1]
        try:
            super().__init__(
                thrusters,
                control_period,
                vehicle_name,
                to_command,
                hold,
                hello_timeout,
                f"serve {host}:{self.port}",
            )
        except BaseException:
            listener.close()
            raise
        self._listener = listener
        log.info("%s: listening for a controller", self.label)
        self._start()

    def _not_linked(self, timeout: float) -> UrblcError:
        return UrblcError(f"no controller linked to {self.label} within {timeout:g} s")

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) actually bound."""
        return self.host, self.port

    def _listeners(self) -> list[socket.socket]:
        return [self._listener]

    def _accept(self, sock: socket.socket) -> None:
        try:
            conn, addr = sock.accept()
        except (BlockingIOError, InterruptedError):
            return
        except OSError as err:
            log.warning("%s: accept failed: %s", self.label, err)
            return
        peer = f"{addr[0]}:{addr[1]}"
        if len(self._pending) >= MAX_PENDING:  # the longest-waiting handshake makes room
            oldest = min(self._pending, key=lambda c: c.deadline)
            waited = time.monotonic() - (oldest.deadline - self.hello_timeout)
            self._drop(
                oldest,
                f"no hello after {waited:.1f} s, and {peer} needs its handshake slot "
                f"(at most {MAX_PENDING} at once)",
                logging.WARNING,
            )
        _tune(conn)
        self._adopt(conn, peer, _HELLO, time.monotonic() + self.hello_timeout)
        log.info("%s: connection from %s; awaiting its hello", self.label, peer)
