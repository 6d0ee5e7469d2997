"""Joystick and RC input -> normalised 6-DOF demand, by the vehicle's ``joystick`` section.

``JoystickMap`` reads the resolved mapping a ``CompiledVehicle`` carries (plain data, see
``urblc.schema.joystick.JoystickSpec.mapping``; no pydantic needed) and turns a
``sensor_msgs/Joy`` message (axes, buttons) or an RC override (PWM channels) into a demand
[surge, sway, heave, roll, pitch, yaw], each in [−1, 1]. The demand then goes through
``vehicle.allocation.demand_to_command`` like a profile's.

Per demand axis: each input is read (a stick axis as it is, clipped to [−1, 1]; a trigger
as (1 − a)/2, 0 at rest and 1 fully pressed; a button as 1 while pressed), its dead zone
applied (|x| ≤ d counts as 0, the rest is rescaled to reach 1 at full travel), the inputs
summed (``axis`` − ``minus_axis`` + ``button`` − ``minus_button``), then multiplied by
``sign`` and ``gain`` and clipped to [−1, 1]. An input the message does not have (an index
beyond its axes or buttons) or a non-finite reading counts as at rest: it adds 0 (a bag
replay rejects such messages instead, see ``JoystickMap.joy_faults``). RC: the
reading is (PWM − neutral) / span, clipped to [−1, 1]; a channel of 0 or 65535 (mavros
``OverrideRCIn``'s "release" / "no change"), or beyond the message's channels, is neutral.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from urblc.schema.joymap import DOFS, RC_NO_CHANGE, RC_RELEASE, check_mapping

if TYPE_CHECKING:
    from urblc.compile.vehicle import CompiledVehicle

__all__ = ["DOFS", "JOY_FAULTS", "RC_NO_CHANGE", "RC_RELEASE", "JoystickMap", "check_mapping"]

# what ``JoystickMap.joy_faults`` finds wrong with a Joy message (0: nothing)
JOY_FAULTS = (
    "",
    "NaN axes",
    "infinite axes",
    "fewer than {buttons} buttons",
    "fewer than {axes} axes",
)


def _dead(x: np.ndarray, zone: float) -> np.ndarray:
    """Scaled dead zone: |x| ≤ zone -> 0, then linear up to 1 at |x| = 1."""
    if zone <= 0:
        return x
    return np.sign(x) * np.maximum(np.abs(x) - zone, 0.0) / (1.0 - zone)


def _rows(values: Sequence[Sequence[float]] | np.ndarray, fill: float) -> np.ndarray:
    """Rows of possibly different lengths -> a float matrix, padded with ``fill``."""
    if isinstance(values, np.ndarray) and values.ndim == 2:
        return values.astype(float)
    rows = [np.asarray(row, dtype=float).ravel() for row in values]
    width = max((len(row) for row in rows), default=0)
    out = np.full((len(rows), width), fill)
    for i, row in enumerate(rows):
        out[i, : len(row)] = row
    return out


class JoystickMap:
    """A vehicle's joystick mapping: Joy messages and RC channels -> demand."""

    def __init__(self, mapping: dict[str, Any]) -> None:
        check_mapping(mapping)
        self.mapping = mapping
        self.axes: dict[str, dict[str, Any] | None] = mapping["axes"]
        rc = mapping["rc"]
        self.neutral = float(rc["neutral"])
        self.span = float(rc["span"])
        self.channels: dict[str, dict[str, Any] | None] = rc["channels"]

    @classmethod
    def for_vehicle(cls, vehicle: CompiledVehicle) -> JoystickMap:
        """The mapping of a compiled vehicle."""
        return cls(vehicle.joystick)

    # --- Joy ------------------------------------------------------------------------------

    def demands_from_joy(
        self,
        axes: Sequence[Sequence[float]] | np.ndarray,
        buttons: Sequence[Sequence[int]] | np.ndarray | None = None,
    ) -> np.ndarray:
        """Demands (m, 6) for m Joy messages: rows of axes and of buttons.

        Rows may differ in length: what a row lacks is at rest.
        """
        A = _rows(axes, np.nan)
        m = len(A)
        B = _rows(buttons if buttons is not None else [[] for _ in range(m)], 0.0)
        if len(B) != m:
            raise ValueError(f"{m} rows of axes but {len(B)} rows of buttons")
        out = np.zeros((m, 6))
        for j, dof in enumerate(DOFS):
            entry = self.axes[dof]
            if entry is None:
                continue
            zone = float(entry["dead_zone"])
            value = np.zeros(m)
            for key, sign in (("axis", 1.0), ("minus_axis", -1.0)):
                index = entry[key]
                if index is None or index >= A.shape[1]:
                    continue
                a = A[:, index]
                finite = np.isfinite(a)
                a = np.clip(np.where(finite, a, 0.0), -1.0, 1.0)
                reading = (1.0 - a) / 2.0 if entry["trigger"] else a
                value += sign * np.where(finite, _dead(reading, zone), 0.0)
            for key, sign in (("button", 1.0), ("minus_button", -1.0)):
                index = entry[key]
                if index is None or index >= B.shape[1]:
                    continue
                value += sign * (B[:, index] != 0)
            out[:, j] = np.clip(entry["sign"] * entry["gain"] * value, -1.0, 1.0) + 0.0  # no −0
        return out

    def joy_needs(self) -> tuple[int, int]:
        """How many axes and buttons a Joy message must have for every mapped input."""
        axes = buttons = 0
        for entry in self.axes.values():
            if entry is None:
                continue
            for key in ("axis", "minus_axis"):
                if entry[key] is not None:
                    axes = max(axes, entry[key] + 1)
            for key in ("button", "minus_button"):
                if entry[key] is not None:
                    buttons = max(buttons, entry[key] + 1)
        return axes, buttons

    def joy_faults(
        self,
        axes: Sequence[Sequence[float]] | np.ndarray,
        buttons: Sequence[Sequence[int]] | np.ndarray,
    ) -> np.ndarray:
        """Why each of m Joy messages cannot be read as a demand: an index of JOY_FAULTS.

        0: it can. A message is faulty when it has fewer axes or buttons than the mapping
        reads (``joy_needs``), or a mapped axis is NaN or infinite. (``demands_from_joy``
        reads such inputs as at rest; a replayed log rejects the message instead.)
        """
        need_axes, need_buttons = self.joy_needs()
        n_axes = np.array([np.size(row) for row in axes], dtype=np.intp)
        n_buttons = np.array([np.size(row) for row in buttons], dtype=np.intp)
        faults = np.zeros(len(n_axes), dtype=np.intp)
        faults[n_buttons < need_buttons] = 3
        mapped = sorted(
            {
                entry[key]
                for entry in self.axes.values()
                if entry is not None
                for key in ("axis", "minus_axis")
                if entry[key] is not None
            }
        )
        if mapped and len(n_axes):
            A = _rows(axes, 0.0)
            if A.shape[1] < need_axes:
                A = np.hstack((A, np.zeros((len(A), need_axes - A.shape[1]))))
            values = A[:, mapped]
            faults[np.any(np.isinf(values), axis=1)] = 2
            faults[np.any(np.isnan(values), axis=1)] = 1
        faults[n_axes < need_axes] = 4
        return faults

    def demand_from_joy(
        self, axes: Sequence[float], buttons: Sequence[int] | None = None
    ) -> np.ndarray:
        """Demand (6,) for one Joy message: its ``axes`` and ``buttons``."""
        return self.demands_from_joy([axes], [buttons if buttons is not None else []])[0]

    # --- RC -------------------------------------------------------------------------------

    def demands_from_rc(self, channels: Sequence[Sequence[int]] | np.ndarray) -> np.ndarray:
        """Demands (m, 6) for m RC overrides (rows of PWM [µs], channel 1 first)."""
        C = _rows(channels, np.nan)
        m = len(C)
        out = np.zeros((m, 6))
        for j, dof in enumerate(DOFS):
            entry = self.channels[dof]
            if entry is None or entry["channel"] > C.shape[1]:
                continue
            pwm = C[:, entry["channel"] - 1]
            neutral = ~np.isfinite(pwm) | (pwm == RC_RELEASE) | (pwm == RC_NO_CHANGE)
            reading = np.clip(
                (np.where(neutral, self.neutral, pwm) - self.neutral) / self.span, -1.0, 1.0
            )
            value = _dead(reading, float(entry["dead_zone"]))
            out[:, j] = np.clip(entry["sign"] * entry["gain"] * value, -1.0, 1.0) + 0.0  # no −0
        return out

    def demand_from_rc(self, channels: Sequence[int]) -> np.ndarray:
        """Demand (6,) for one RC override: PWM per channel [µs], channel 1 first."""
        return self.demands_from_rc([channels])[0]
