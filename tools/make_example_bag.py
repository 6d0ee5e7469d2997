#!/usr/bin/env python3
"""Generate the bundled example logs of ``vehicles/bluerov2/logs/`` (ROS 1 bags).

``joy.bag``: a 40 s joystick log. An Xbox pad (the `joy` driver's axes, see
docs/joystick.md) at 20 Hz flying the bundled BlueROV2: right stick up (forward) for 15 s,
then forward while turning left with the left stick, a climb on the left stick, a sidestep
right on the right stick, and the sticks back at rest. A little stick noise, as a real pad
gives.

``rcout.bag``: a 30 s ArduSub motor log, mavros ``/mavros/rc/out`` (mavros_msgs/RCOut, eight
servo outputs at 10 Hz), as ArduSub's vectored frame writes its motors for pilot demands:
PWM = 1500 + 400 · Σ factor · demand per motor (ArduSub's AP_Motors6DOF: the factors of
SUB_FRAME_VECTORED and calc_thrust_to_pwm; demands in its FRD frame, + = forward, right,
up, clockwise). Forward for 12 s, forward turning left, a climb, then neutral. Replay it
with ``urblc replay bluerov2/rcout.bag`` (the overlay's ``ardusub`` map).

Deterministic (fixed seed and times), so reruns write the same bytes; written with
rosbags, no ROS needed.

Usage: python3 tools/make_example_bag.py [joy_path [rcout_path]]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parents[1]
JOY = "sensor_msgs/msg/Joy"
RATE = 20.0  # [Hz]
START = 1_700_000_000  # [s] bag time of the first message
REST = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]  # xbox: the triggers (2, 5) rest at +1
# (start [s], end [s], axes moved): 0 LX yaw, 1 LY heave, 3 RX sway, 4 RY surge (+1 up/left)
SEGMENTS = [
    (0.0, 2.0, {}),
    (2.0, 17.0, {4: 0.8}),  # forward
    (17.0, 25.0, {4: 0.6, 0: 0.4}),  # forward, turning left
    (25.0, 30.0, {1: 0.5}),  # climb
    (30.0, 35.0, {3: -0.6}),  # sidestep right
    (35.0, 40.0, {}),  # sticks at rest
]


def axes_at(t: float, rng: np.random.Generator) -> list[float]:
    axes = list(REST)
    for start, end, moved in SEGMENTS:
        if start <= t < end:
            for index, value in moved.items():
                axes[index] = value
    for index in (0, 1, 3, 4):  # sticks wobble a little; triggers stay at rest
        axes[index] = float(np.clip(axes[index] + rng.normal(0.0, 0.01), -1.0, 1.0))
    return axes


def write(path: Path) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    rng = np.random.default_rng(2026)
    if path.exists():
        path.unlink()
    with Writer(path) as writer:
        connection = writer.add_connection("/joy", JOY, typestore=store)
        duration = SEGMENTS[-1][1]
        for k in range(round(duration * RATE) + 1):
            t = k / RATE
            ns = START * 10**9 + round(t * 1e9)
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            msg = T[JOY](
                header=T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id="joy"),
                axes=np.array(axes_at(t, rng), dtype=np.float32),
                buttons=np.zeros(11, dtype=np.int32),
            )
            writer.write(connection, ns, store.serialize_ros1(msg, JOY))


RCOUT = "mavros_msgs/msg/RCOut"
RCOUT_MSG = "std_msgs/Header header\nuint16[] channels\n"
RC_RATE = 10.0  # [Hz] mavros publishes servo outputs at about this rate
# ArduSub's vectored frame: motor -> (yaw, throttle, forward, lateral) factors
VECTORED = {
    1: (1, 0, -1, 1),
    2: (-1, 0, -1, -1),
    3: (-1, 0, 1, 1),
    4: (1, 0, 1, -1),
    5: (0, -1, 0, 0),
    6: (0, -1, 0, 0),
}
# (start [s], end [s], demands (yaw, throttle, forward, lateral)); yaw + = clockwise
RC_SEGMENTS = [
    (0.0, 2.0, (0.0, 0.0, 0.0, 0.0)),
    (2.0, 14.0, (0.0, 0.0, 0.5, 0.0)),  # forward
    (14.0, 22.0, (-0.02, 0.0, 0.4, 0.0)),  # forward, turning left
    (22.0, 26.0, (0.0, 0.4, 0.0, 0.0)),  # climb
    (26.0, 30.0, (0.0, 0.0, 0.0, 0.0)),  # neutral
]


def pwms_at(t: float) -> list[int]:
    demand = next(d for start, end, d in RC_SEGMENTS if start <= t < end or end == t == 30.0)
    out = [1500] * 8  # MAIN OUT 7 and 8 (lights, gripper) at neutral
    for motor, factors in VECTORED.items():
        thrust = float(np.clip(np.dot(factors, demand), -1.0, 1.0))
        out[motor - 1] = round(1500 + 400 * thrust)
    return out


def write_rcout(path: Path) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(RCOUT_MSG, RCOUT))
    T = store.types
    if path.exists():
        path.unlink()
    with Writer(path) as writer:
        connection = writer.add_connection("/mavros/rc/out", RCOUT, typestore=store)
        duration = RC_SEGMENTS[-1][1]
        for k in range(round(duration * RC_RATE) + 1):
            t = k / RC_RATE
            ns = START * 10**9 + round(t * 1e9)
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            msg = T[RCOUT](
                header=T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id=""),
                channels=np.array(pwms_at(t), dtype=np.uint16),
            )
            writer.write(connection, ns, store.serialize_ros1(msg, RCOUT))


if __name__ == "__main__":
    logs = ROOT / "vehicles/bluerov2/logs"
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else logs / "joy.bag"
    write(target)
    print(f"wrote {target} ({target.stat().st_size} bytes)")
    target = Path(sys.argv[2]) if len(sys.argv) > 2 else logs / "rcout.bag"
    write_rcout(target)
    print(f"wrote {target} ({target.stat().st_size} bytes)")
