"""A ROS 1 node relaying between ROS topics and urblc's control link (docs/ros.md).

It runs under the system python with rospy (Debian's ``ros-core``) and needs none of
urblc's numerical dependencies: besides ROS it imports only modules beside it in
``urblc/link/`` (python puts a script's own folder on the path), so it works from an
installed urblc or a checkout::

    /usr/bin/python3 "$(python3 -c 'import urblc.link.ros_bridge as b; print(b.__file__)')" \\
        _port:=9092

Topics (relative names, so ``joy:=/other`` remapping and namespaces work):

- ``joy`` (sensor_msgs/Joy) -> a "joy" frame (axes clipped to [-1, 1], buttons);
- ``thruster_commands`` (std_msgs/Float64MultiArray) -> a "thrusters" frame, clipped;
- ``demand`` (geometry_msgs/Twist) -> a "demand" frame [linear.x, linear.y, linear.z,
  angular.x, angular.y, angular.z], each clipped to [-1, 1];
- state frames -> ``/clock`` (rosgraph_msgs/Clock: the simulated time, so nodes with
  ``/use_sim_time`` follow the simulation, also when it runs faster than real time),
  ``odom`` (nav_msgs/Odometry: pose in ``~world_frame``, twist in ``~child_frame`` as
  REP-105 says) and, when tf2_msgs is installed, ``/tf``. Their stamps are the simulated
  time; with ``~publish_clock`` false there is no ``/clock`` and they are stamped with the
  ROS time at which the state arrived.

The latest command of any kind is sent at once and re-sent at ``~resend_rate`` Hz, so a
simulator that connects late gets it (right after its hello). Private parameters:
``~mode`` (``server``, the default: the model connects to us, as in the paper; or
``client``: we connect to ``urblc serve``), ``~host`` (127.0.0.1), ``~port`` (9092),
``~world_frame`` (world), ``~child_frame`` (base_link), ``~publish_tf`` (true),
``~publish_clock`` (true), ``~resend_rate`` (20 Hz).

The node is this file; beside it are the wire format ``protocol.py`` (which urblc's own
link uses too), ``ros_messages.py`` (messages to frames and back) and ``ros_relay.py``
(the TCP side, ROS-free). Each imports the others as ``urblc.link.<name>`` when it is part
of the package (tests, the venv) and as the plain module ``<name>`` when the bridge runs
as a script.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

if __package__:  # imported as urblc.link.ros_bridge (tests, the venv)
    from urblc.link.ros_messages import (
        State,
        demand_frame,
        joy_frame,
        odometry_msg,
        tf_msg,
        thrusters_frame,
    )
    from urblc.link.ros_relay import RESEND_RATE, WARN_EVERY, Log, Relay
else:  # run as a script by the system python, which has no urblc: its own folder is on the path
    from ros_messages import (  # type: ignore[no-redef]
        State,
        demand_frame,
        joy_frame,
        odometry_msg,
        tf_msg,
        thrusters_frame,
    )
    from ros_relay import RESEND_RATE, WARN_EVERY, Log, Relay  # type: ignore[no-redef]

DEFAULT_PORT = 9092

USAGE = """usage: /usr/bin/python3 ros_bridge.py [_mode:=server|client] [_host:=127.0.0.1]
       [_port:=9092] [_world_frame:=world] [_child_frame:=base_link]
       [_publish_tf:=true] [_publish_clock:=true] [_resend_rate:=20] [joy:=/other ...]
       (docs/ros.md)"""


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
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64MultiArray
    except ImportError as err:
        print(
            f"urblc ros bridge: {err}; run it with the system python (/usr/bin/python3) "
            "after `apt install ros-core python3-sensor-msgs python3-geometry-msgs "
            "python3-nav-msgs python3-std-msgs python3-rosgraph-msgs`",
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
    clock_pub = (
        rospy.Publisher("/clock", Clock, queue_size=10)
        if rospy.get_param("~publish_clock", True)
        else None
    )

    def on_state(state: State) -> None:
        if rospy.is_shutdown():
            return
        if clock_pub is not None:  # the simulated time, first: stamps follow it
            stamp = sim_time(rospy.Time, state.t)
            clock_pub.publish(Clock(clock=stamp))
        else:
            stamp = rospy.Time.now()
        odom_pub.publish(odometry_msg(state, stamp, world, child))
        if tf_pub is not None:
            tf_pub.publish(tf_msg(state, stamp, world, child))

    log = Log(rospy.loginfo, rospy.logwarn, rospy.logerr)
    try:
        relay = Relay(mode, host, port, on_state, log, rate)
    except ValueError as err:
        rospy.logfatal(f"bad parameter: {err}")
        return 1
    _subscribe(relay, Joy, Float64MultiArray, Twist)
    return _run(relay, mode, host, port)


def sim_time(time_class: Any, t: float) -> Any:
    """A ROS time (``rospy.Time``) of simulated time t [s], to the nanosecond (0 if t < 0)."""
    ns = max(round(t * 1e9), 0)
    return time_class(ns // 1_000_000_000, ns % 1_000_000_000)


def _tf_publisher() -> Any:
    """A /tf publisher, or None (logged) without tf2_msgs (python3-tf2-msgs)."""
    import rospy

    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        rospy.loginfo("tf2_msgs not installed (apt install python3-tf2-msgs): no /tf")
        return None
    return rospy.Publisher("/tf", TFMessage, queue_size=10)


def _subscribe(relay: Relay, joy: Any, thrusters: Any, twist: Any) -> None:
    """Commands from the ``joy``, ``thruster_commands`` and ``demand`` topics to ``relay``."""
    import rospy

    def forward(build: Callable[[], dict[str, Any]], topic: str) -> None:
        try:
            relay.command(build())
        except ValueError as err:
            rospy.logwarn_throttle(WARN_EVERY, f"{topic}: message ignored: {err}")

    rospy.Subscriber(
        "joy", joy, lambda m: forward(lambda: joy_frame(m.axes, m.buttons), "joy"), queue_size=1
    )
    rospy.Subscriber(
        "thruster_commands",
        thrusters,
        lambda m: forward(lambda: thrusters_frame(m.data), "thruster_commands"),
        queue_size=1,
    )
    rospy.Subscriber(
        "demand",
        twist,
        lambda m: forward(
            lambda: demand_frame(
                (m.linear.x, m.linear.y, m.linear.z), (m.angular.x, m.angular.y, m.angular.z)
            ),
            "demand",
        ),
        queue_size=1,
    )


def _run(relay: Relay, mode: str, host: str, port: int) -> int:
    """Start ``relay`` and spin until ROS shuts down; 1 if it cannot listen."""
    import rospy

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
