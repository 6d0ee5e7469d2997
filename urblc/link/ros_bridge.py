"""A ROS 1 node relaying between ROS topics and urblc's control link (docs/ros.md).

It runs under the system python with rospy (Debian's ``ros-core``) and needs none of
urblc's numerical dependencies: besides ROS it imports only the wire format, the plain
module ``protocol`` beside it (``urblc.link.protocol``: python puts a script's own folder
on the path), so it works from an installed urblc or a checkout::

    /usr/bin/python3 "$(python3 -c 'import urblc.link.ros_bridge as b; print(b.__file__)')" \\
        _port:=9092

Topics (relative names, so ``joy:=/other`` remapping and namespaces work):

- ``joy`` (sensor_msgs/Joy) -> a "joy" frame (axes clipped to [-1, 1], buttons);
- ``thruster_commands`` (std_msgs/Float64MultiArray) -> a "thrusters" frame, clipped;
- ``demand`` (geometry_msgs/Twist) -> a "demand" frame [linear.x, linear.y, linear.z,
  angular.x, angular.y, angular.z], each clipped to [-1, 1];
- state frames -> ``odom`` (nav_msgs/Odometry: pose in ``~world_frame``, twist in
  ``~child_frame`` as REP-105 says) and, when tf2_msgs is installed, ``/tf``.

The latest command of any kind is sent at once and re-sent at ``~resend_rate`` Hz, so a
simulator that connects late gets it (right after its hello). Private parameters:
``~mode`` (``server``, the default: the model connects to us, as in the paper; or
``client``: we connect to ``urblc serve``), ``~host`` (127.0.0.1), ``~port`` (9092),
``~world_frame`` (world), ``~child_frame`` (base_link), ``~publish_tf`` (true),
``~resend_rate`` (20 Hz).
"""

from __future__ import annotations

import contextlib
import math
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

if __package__:  # imported as urblc.link.ros_bridge (tests, the venv)
    from urblc.link import protocol
else:  # run as a script by the system python, which has no urblc: its own folder is on the path
    import protocol  # type: ignore[no-redef]

NAME = "ros_bridge"
DEFAULT_PORT = 9092
RESEND_RATE = 20.0  # [Hz]
RETRY = 1.0  # [s] between connection attempts (client mode)
IO_TIMEOUT = 0.5  # [s] socket time-out, so threads notice shutdown
WARN_EVERY = 5.0  # [s] at most one warning of a kind this often


# --- ROS-free helpers: commands and states ----------------------------------------------


def _clip(value: float) -> float:
    return max(-1.0, min(1.0, value))


def _finite(values: Sequence[float], what: str) -> list[float]:
    out = [float(v) for v in values]
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{what} must be finite numbers")
    return out


def joy_frame(axes: Sequence[float], buttons: Sequence[int]) -> dict[str, Any]:
    """A "joy" frame from sensor_msgs/Joy fields; axes clipped to [-1, 1]."""
    if len(axes) > protocol.MAX_JOY or len(buttons) > protocol.MAX_JOY:
        raise ValueError(f"a Joy message may have at most {protocol.MAX_JOY} axes and buttons")
    values = [_clip(a) for a in _finite(axes, "joy axes")]
    return {"cmd": "joy", "axes": values, "buttons": [int(b) for b in buttons]}


def thrusters_frame(u: Sequence[float]) -> dict[str, Any]:
    """A "thrusters" frame; each command clipped to [-1, 1]."""
    if not u:
        raise ValueError("thruster_commands is empty")
    return {"cmd": "thrusters", "u": [_clip(v) for v in _finite(u, "thruster commands")]}


def demand_frame(linear: Sequence[float], angular: Sequence[float]) -> dict[str, Any]:
    """A "demand" frame [surge, sway, heave, roll, pitch, yaw], each clipped to [-1, 1]."""
    values = _finite([*linear, *angular], "demand")
    return {"cmd": "demand", "demand": [_clip(v) for v in values]}


@dataclass(frozen=True)
class State:
    """A simulator state frame: world pose, body-frame (FLU) twist."""

    t: float  # [s] simulated time
    position: tuple[float, ...]  # [m] x, y, z (world ENU)
    orientation: tuple[float, ...]  # qx, qy, qz, qw (unit)
    linear: tuple[float, ...]  # [m/s] u, v, w
    angular: tuple[float, ...]  # [rad/s] p, q, r
    seq: int | None


def _vector(frame: dict[str, Any], key: str, count: int) -> tuple[float, ...]:
    value = frame.get(key)
    if not isinstance(value, list) or len(value) != count:
        raise protocol.ProtocolError(f"state frame: '{key}' must be a list of {count} numbers")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise protocol.ProtocolError(f"state frame: '{key}' holds {item!r}")
        if not math.isfinite(item):
            raise protocol.ProtocolError(f"state frame: '{key}' holds {item!r}")
    return tuple(float(v) for v in value)


def parse_state(frame: dict[str, Any]) -> State:
    """Validate a state frame; ``ProtocolError`` says what is wrong."""
    t = frame.get("state")
    if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
        raise protocol.ProtocolError(f"state frame: 'state' must be a time, got {t!r}")
    quat = _vector(frame, "orientation", 4)
    norm = math.sqrt(sum(c * c for c in quat))
    if abs(norm - 1.0) > 0.01:
        raise protocol.ProtocolError(f"state frame: orientation of norm {norm:g}, not a unit")
    seq = frame.get("seq")
    return State(
        float(t),
        _vector(frame, "position", 3),
        tuple(c / norm for c in quat),
        _vector(frame, "linear", 3),
        _vector(frame, "angular", 3),
        seq if isinstance(seq, int) and not isinstance(seq, bool) else None,
    )


# --- the control link, ROS-free -----------------------------------------------------------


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


# --- the ROS node -------------------------------------------------------------------------


def _odometry(state: State, stamp: Any, world: str, child: str) -> Any:
    from nav_msgs.msg import Odometry

    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = world
    msg.child_frame_id = child
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = state.position
    o = pose.orientation
    o.x, o.y, o.z, o.w = state.orientation
    twist = msg.twist.twist
    twist.linear.x, twist.linear.y, twist.linear.z = state.linear
    twist.angular.x, twist.angular.y, twist.angular.z = state.angular
    return msg


def _tf_publisher() -> Any:
    """A /tf publisher, or None (logged) without tf2_msgs (python3-tf2-msgs)."""
    import rospy

    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        rospy.loginfo("tf2_msgs not installed (apt install python3-tf2-msgs): no /tf")
        return None
    return rospy.Publisher("/tf", TFMessage, queue_size=10)


def _transform(state: State, stamp: Any, world: str, child: str) -> Any:
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    tf = TransformStamped()
    tf.header.stamp = stamp
    tf.header.frame_id = world
    tf.child_frame_id = child
    t = tf.transform.translation
    t.x, t.y, t.z = state.position
    r = tf.transform.rotation
    r.x, r.y, r.z, r.w = state.orientation
    return TFMessage([tf])


USAGE = """usage: /usr/bin/python3 ros_bridge.py [_mode:=server|client] [_host:=127.0.0.1]
       [_port:=9092] [_world_frame:=world] [_child_frame:=base_link]
       [_publish_tf:=true] [_resend_rate:=20] [joy:=/other ...]   (docs/ros.md)"""


def main(argv: list[str] | None = None) -> int:
    """Run the node until ROS shuts down; 0 on a clean exit, 1 on bad parameters."""
    argv = list(sys.argv if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv[1:]):
        print(USAGE)
        return 0
    try:
        import rospy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64MultiArray
    except ImportError as err:
        print(
            f"urblc ros bridge: {err}; run it with the system python (/usr/bin/python3) "
            "after `apt install ros-core python3-sensor-msgs python3-geometry-msgs "
            "python3-nav-msgs python3-std-msgs`",
            file=sys.stderr,
        )
        return 1

    rospy.init_node("urblc_bridge", argv=argv)
    mode = str(rospy.get_param("~mode", "server"))
    host = str(rospy.get_param("~host", "127.0.0.1"))
    world = str(rospy.get_param("~world_frame", "world"))
    child = str(rospy.get_param("~child_frame", "base_link"))
    try:
        port = int(rospy.get_param("~port", DEFAULT_PORT))
        rate = float(rospy.get_param("~resend_rate", RESEND_RATE))
    except (TypeError, ValueError) as err:
        rospy.logfatal(f"bad parameter: {err}")
        return 1

    odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
    tf_pub = _tf_publisher() if rospy.get_param("~publish_tf", True) else None

    def on_state(state: State) -> None:
        if rospy.is_shutdown():
            return
        stamp = rospy.Time.now()
        odom_pub.publish(_odometry(state, stamp, world, child))
        if tf_pub is not None:
            tf_pub.publish(_transform(state, stamp, world, child))

    log = Log(rospy.loginfo, rospy.logwarn, rospy.logerr)
    try:
        relay = Relay(mode, host, port, on_state, log, rate)
    except ValueError as err:
        rospy.logfatal(f"bad parameter: {err}")
        return 1

    def forward(build: Callable[[], dict[str, Any]], topic: str) -> None:
        try:
            relay.command(build())
        except ValueError as err:
            rospy.logwarn_throttle(WARN_EVERY, f"{topic}: message ignored: {err}")

    rospy.Subscriber(
        "joy", Joy, lambda m: forward(lambda: joy_frame(m.axes, m.buttons), "joy"), queue_size=1
    )
    rospy.Subscriber(
        "thruster_commands",
        Float64MultiArray,
        lambda m: forward(lambda: thrusters_frame(m.data), "thruster_commands"),
        queue_size=1,
    )
    rospy.Subscriber(
        "demand",
        Twist,
        lambda m: forward(
            lambda: demand_frame(
                (m.linear.x, m.linear.y, m.linear.z), (m.angular.x, m.angular.y, m.angular.z)
            ),
            "demand",
        ),
        queue_size=1,
    )

    if mode == "client":
        rospy.loginfo(f"urblc bridge connecting to urblc serve at {host}:{port}")
    try:
        relay.start()
    except OSError as err:
        rospy.logfatal(f"cannot listen on {host}:{port}: {err.strerror or err}")
        return 1
    rospy.on_shutdown(relay.stop)
    if mode == "server":
        url = f"tcp://{f'[{host}]' if ':' in host else host}:{relay.port}"
        rospy.loginfo(f"urblc bridge listening on {url}: urblc run --control {url}")
    rospy.spin()
    relay.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
