"""Rotations: unit quaternions (x, y, z, w), roll, pitch and yaw, and the cross matrix.

As every part of urblc uses them (runtime, record, link). Plain numpy; no Pinocchio.
"""

from __future__ import annotations

import numpy as np


def world_to_body(quat: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """R(quat)ᵀ vec for unit quaternions (x, y, z, w), one or rows of them."""
    x, y, z, w = np.moveaxis(np.asarray(quat, dtype=float), -1, 0)
    a, b, c = vec
    return np.stack(
        [
            (1 - 2 * (y * y + z * z)) * a + 2 * (x * y + w * z) * b + 2 * (x * z - w * y) * c,
            2 * (x * y - w * z) * a + (1 - 2 * (x * x + z * z)) * b + 2 * (y * z + w * x) * c,
            2 * (x * z + w * y) * a + 2 * (y * z - w * x) * b + (1 - 2 * (x * x + y * y)) * c,
        ],
        axis=-1,
    )


def quat_to_rpy(quat: np.ndarray) -> np.ndarray:
    """Rows of (x, y, z, w) -> roll, pitch, yaw [rad] with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    x, y, z, w = quat.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.column_stack((roll, pitch, yaw))


def skew(r: np.ndarray) -> np.ndarray:
    """[r]× such that [r]× a = r × a."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
