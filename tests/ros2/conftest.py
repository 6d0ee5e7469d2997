"""The live ROS 2 tests: real rclpy (the urblc[ros2] wheels); skipped, saying why, without."""

from __future__ import annotations

import os

# discovery on this machine only, for the peers these tests start (urblc sets it too)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
