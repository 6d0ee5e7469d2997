"""``modelica://HOST:PORT``: the original library's ``modelica_bridge`` ROS node.

The node is the server; the model (here urblc) the client. Once per control period the
source connects, sends its feedback ``N,v1,...,vN`` ending in a NUL in **one** ``send()``
(the node does a single ``read()`` and does not terminate it), reads the node's reply
(``%f,`` tokens: always 8, the latest ``control_values`` it received, zeros before the
first) until the node closes, and closes. The first n reply values are the per-thruster
commands u, clipped to [-1, 1].

The exchanges run in a background thread, at most one in flight: ``observe`` leaves the
latest feedback for it and returns, and a feedback not sent yet is replaced by a newer
one. The node's values lag by one exchange (it answers with what it had before it saw
this feedback); so does any controller behind it.

Feedback (13 values, urblc's frames: world ENU, body FLU): t [s], x y z [m] (world),
roll pitch yaw [rad], u v w [m/s] and p q r [rad/s] (body). A refused connection means
"controller not there yet": thrust stays zero until a first reply. A failed exchange
(refused, timed out, bad reply) after a good one holds the last commands for ``hold``
seconds, then zero.
"""

from __future__ import annotations

import logging
import math
import socket
import threading
import time
from collections.abc import Sequence

import numpy as np

from urblc.errors import ProtocolError, UrblcError
from urblc.link.protocol import MODELICA_MAX, modelica_feedback, parse_modelica_reply
from urblc.link.sources import HOLD, LiveSource, log, unresolved
from urblc.rotations import quat_to_rpy

CONNECT_TIMEOUT = 0.5  # [s] a connect to the node that takes longer fails the exchange
READ_TIMEOUT = 0.5  # [s] the node's whole reply must arrive this soon after the feedback


class ModelicaBridgeSource(LiveSource):
    """Per-thruster commands from a ``modelica_bridge`` node at ``host:port``."""

    def __init__(
        self,
        host: str,
        port: int,
        thrusters: Sequence[str] | int,
        hold: float = HOLD,
        connect_timeout: float = CONNECT_TIMEOUT,
        read_timeout: float = READ_TIMEOUT,
    ) -> None:
        n = thrusters if isinstance(thrusters, int) else len(thrusters)
        for name, value in (("connect", connect_timeout), ("read", read_timeout)):
            if not (value > 0 and math.isfinite(value)):
                raise UrblcError(f"the {name} time-out must be a positive number: {value}")
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise UrblcError(f"the node's port must be 1 to 65535, got {port!r}")
        super().__init__(n, hold, f"modelica://{host}:{port}")
        self.host = host
        self.port = port
        self.connect_timeout = float(connect_timeout)
        self.read_timeout = float(read_timeout)
        self._feedback: bytes | None = None
        self._due = threading.Event()
        self._streak: set[str] = set()  # failure reasons logged since the last good reply
        self._clip_logged = False
        self._start()

    # --- the run loop's side ------------------------------------------------------------
    def observe(self, t: float, q: np.ndarray, y: np.ndarray, thrust: np.ndarray) -> None:
        """Leave this state for the next exchange (replacing one not yet sent)."""
        rpy = quat_to_rpy(np.asarray(q[3:7], dtype=float)[None, :])[0]
        values = [float(t), *map(float, q[:3]), *map(float, rpy), *map(float, y[:6])]
        data = modelica_feedback(values)
        with self._lock:
            self._feedback = data
        self._due.set()

    def wait_linked(
        self,
        timeout: float,
        position: Sequence[float] | None = None,
        rpy: Sequence[float] | None = None,
    ) -> None:
        """Exchange with the node until one reply comes; ``UrblcError`` if none in ``timeout`` s.

        The node answers only feedback, so this sends the run's initial state: t = 0, at
        rest at ``position`` [m] / ``rpy`` [rad] (default: the origin, level), again after
        each failed exchange (10 tries a second at most) until a reply is accepted.
        """
        if not (timeout >= 0 and math.isfinite(timeout)):
            raise UrblcError(f"the wait must be 0 or a positive number of seconds: {timeout}")
        pose = [*(position if position is not None else (0.0,) * 3)]
        pose += [*(rpy if rpy is not None else (0.0,) * 3)]
        probe = modelica_feedback([0.0, *map(float, pose), *(0.0,) * 6])
        deadline = time.monotonic() + timeout
        while not self._connected.is_set():
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._not_linked(timeout)
            with self._lock:
                if self._feedback is None:
                    self._feedback = probe
            self._due.set()
            self._connected.wait(min(left, 0.1))
        with self._lock:  # a probe queued after the one that got through: not needed now
            if self._feedback is probe:
                self._feedback = None

    def _wake(self) -> None:
        self._due.set()

    # --- the link thread ----------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            self._due.wait(0.5)
            if self._stop.is_set():
                return
            with self._lock:
                data, self._feedback = self._feedback, None
                self._due.clear()
            if data is not None:
                self._exchange(data)

    def _exchange(self, data: bytes) -> None:
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout)
        except ConnectionRefusedError:
            self._failed(
                "connection refused (controller not there yet)", logging.INFO, "connection refused"
            )
            return
        except TimeoutError:
            self._failed(f"connect timed out after {self.connect_timeout:g} s", logging.WARNING)
            return
        except socket.gaierror as err:
            self._failed(f"cannot resolve host '{self.host}' ({err})", short=unresolved(err))
            return
        except (OSError, UnicodeError) as err:
            self._failed(f"connect failed ({getattr(err, 'strerror', None) or err})")
            return
        with sock:
            try:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                sent = sock.send(data)  # ONE send: the node reads once
            except OSError as err:
                self._failed(f"send failed ({err.strerror or err})")
                return
            if sent != len(data):
                self._failed(f"feedback sent in part ({sent} of {len(data)} bytes)")
                return
            self.sent += 1
            reply, complete = self._read(sock)
        if reply is None:
            return
        try:
            if not complete:  # timed out / reset: keep only the comma-terminated values
                reply = reply[: reply.rfind(b",") + 1]
            values = parse_modelica_reply(reply)
            if len(values) < self.n:
                raise ProtocolError(
                    f"modelica reply has {len(values)} values; the vehicle has {self.n} thrusters"
                )
        except ProtocolError as err:
            self.rejected += 1
            self._connected.clear()
            self._link_lost()
            self._why_not = f"rejected reply: {err}"
            log.warning("%s: rejected reply: %s", self.label, err)
            return
        u = np.array(values[: self.n])
        if np.any(np.abs(u) > 1.0) and not self._clip_logged:
            self._clip_logged = True
            log.warning("%s: reply values outside [-1, 1] clipped (logged once)", self.label)
        self._set_command(np.clip(u, -1.0, 1.0), None)
        if not self._connected.is_set():
            log.info("%s: controller linked", self.label)
        self._streak.clear()
        self._connected.set()

    def _read(self, sock: socket.socket) -> tuple[bytes | None, bool]:
        """The reply until the node closes: (bytes, complete), or (None, _) after a failure."""
        chunks: list[bytes] = []
        size = 0
        deadline = time.monotonic() + self.read_timeout
        while True:
            left = deadline - time.monotonic()
            try:
                if left <= 0:
                    raise TimeoutError
                sock.settimeout(left)
                chunk = sock.recv(MODELICA_MAX + 1 - size)
            except (TimeoutError, ConnectionResetError) as err:
                if size:
                    return b"".join(chunks), False
                if isinstance(err, TimeoutError):
                    self._failed(f"no reply within {self.read_timeout:g} s")
                else:
                    self._failed("connection reset before a reply")
                return None, False
            except OSError as err:
                self._failed(f"receive failed ({err.strerror or err})")
                return None, False
            if not chunk:
                if not size:
                    self._failed("the node closed the connection without a reply")
                    return None, False
                return b"".join(chunks), True
            chunks.append(chunk)
            size += len(chunk)
            if size > MODELICA_MAX:
                self.rejected += 1
                self._failed(f"reply longer than {MODELICA_MAX} bytes")
                return None, False

    def _failed(self, reason: str, level: int = logging.WARNING, short: str | None = None) -> None:
        """An exchange failed: zero before any reply, else hold the last commands."""
        self._why_not = short or reason
        self._connected.clear()
        self._link_lost()
        if reason not in self._streak:
            self._streak.add(reason)
            log.log(level, "%s: %s; retrying every control period", self.label, reason)
