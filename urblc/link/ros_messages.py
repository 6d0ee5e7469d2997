"""The ROS bridge's conversions: ROS messages to command frames, state frames to messages.

ROS-free but for the message classes, imported when a message is built. A sibling of
``ros_bridge.py``, imported the same two ways (see there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

if __package__:  # imported as urblc.link.ros_messages (tests, the venv)
    from urblc.link import protocol
else:  # beside ros_bridge.py run as a script by a python without urblc
    import protocol  # type: ignore[no-redef]


# --- frames from ROS messages, states from frames ---------------------------------------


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


# --- ROS messages from states -------------------------------------------------------------


def odometry_msg(state: State, stamp: Any, world: str, child: str) -> Any:
    """nav_msgs/Odometry: the pose in ``world``, the twist in ``child`` (REP-105)."""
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


def tf_msg(state: State, stamp: Any, world: str, child: str) -> Any:
    """A tf2_msgs/TFMessage holding the transform from ``world`` to ``child``."""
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
