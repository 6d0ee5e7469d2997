#!/usr/bin/env python3
"""Generate ``vehicles/bluerov2/logs/joy.bag``: a 40 s joystick log to replay (ROS 1 bag).

An Xbox pad (the `joy` driver's axes, see docs/joystick.md) at 20 Hz flying the bundled
BlueROV2: right stick up (forward) for 15 s, then forward while turning left with the left
stick, a climb on the left stick, a sidestep right on the right stick, and the sticks back
at rest. A little stick noise, as a real pad gives. Deterministic (fixed seed and times),
so reruns write the same bytes; written with rosbags, no ROS needed.

Usage: python3 tools/make_example_bag.py [output_path]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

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


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "vehicles/bluerov2/logs/joy.bag"
    write(target)
    print(f"wrote {target} ({target.stat().st_size} bytes)")
