"""The optional ``joystick:`` section of a vehicle overlay: joystick axes and RC channels -> demand.

```yaml
joystick:
  preset: xbox            # pad layout: xbox (default), f310-x, f310-d
  dead_zone: 0.05         # every axis without its own
  surge: {gain: 0.5}      # keep the preset's axis, halve its demand
  pitch: {axis: 7}        # the d-pad's up/down pitches (the pad presets leave pitch free)
  rc:                     # mavros OverrideRCIn channels (ArduSub numbering)
    preset: ardusub
```

A pad preset maps ``sensor_msgs/Joy`` axes the way QGroundControl drives an ArduSub
vehicle: left stick up/down heave, left stick left/right yaw, right stick up/down surge,
right stick left/right sway; on pads with analog triggers, RT − LT rolls. ROS ``joy``
reports +1 for a stick pushed left or up, which is +y (left) / +z (up, yaw left) in our FLU
body frame, so the presets' signs are all +1. ``docs/joystick.md`` is the user's guide.

``JoystickSpec.mapping()`` resolves the section to a plain JSON-able dict that the
compiled vehicle and the build artifact carry and ``urblc.runtime.joystick.JoystickMap``
reads (it needs no pydantic).
"""

from __future__ import annotations

import copy
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, field_validator, model_validator

from urblc.spec import Frozen, NonNegative, Number, Positive

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
PAD_PRESETS = ("xbox", "f310-x", "f310-d")
RC_PRESETS = ("ardusub",)
INPUT_KEYS = ("axis", "minus_axis", "trigger", "button", "minus_button")


def _index(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("expected an integer index, not a boolean")
    if isinstance(value, str | bytes):
        try:
            int(value)
        except ValueError:
            raise ValueError(
                "Input should be a valid integer, unable to parse string as an integer"
            ) from None
        raise ValueError("expected an integer index, not a string (write it without quotes)")
    return value


def _plus_minus_one(value: Any) -> Any:
    if isinstance(value, bool) or value not in (1, -1):
        raise ValueError("Input should be 1 or -1")
    return value


Index = Annotated[int, BeforeValidator(_index), Field(ge=0)]
Channel = Annotated[int, BeforeValidator(_index), Field(ge=1)]
Sign = Annotated[Literal[1, -1], BeforeValidator(_plus_minus_one)]
DeadZone = Annotated[Number, Field(ge=0, lt=1)]


def _axis(axis: int | None = None, **kw: Any) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "axis": axis,
        "minus_axis": None,
        "trigger": False,
        "button": None,
        "minus_button": None,
        "sign": 1,
        "dead_zone": None,
        "gain": 1.0,
    }
    entry.update(kw)
    return entry


def _channel(channel: int, sign: int = 1) -> dict[str, Any]:
    return {"channel": channel, "sign": sign, "dead_zone": None, "gain": 1.0}


# ROS joy driver layout of an Xbox 360 / One pad: axes 0 LX, 1 LY, 2 LT, 3 RX, 4 RY, 5 RT,
# 6 d-pad x, 7 d-pad y. Sticks and d-pad: +1 left / up. Triggers: +1 at rest, −1 pressed.
_XBOX: dict[str, dict[str, Any] | None] = {
    "surge": _axis(4),  # right stick up = forward
    "sway": _axis(3),  # right stick left = left (+y)
    "heave": _axis(1),  # left stick up = up
    "roll": _axis(5, minus_axis=2, trigger=True),  # RT − LT: RT rolls right (+x)
    "pitch": None,
    "yaw": _axis(0),  # left stick left = yaw left (+z)
}
# Logitech F310 in DirectInput mode (switch at "D"): axes 0 LX, 1 LY, 2 RX, 3 RY,
# 4 d-pad x, 5 d-pad y; the triggers are buttons 6 (LT) and 7 (RT).
_F310_D: dict[str, dict[str, Any] | None] = {
    "surge": _axis(3),
    "sway": _axis(2),
    "heave": _axis(1),
    "roll": _axis(None, button=7, minus_button=6),  # RT − LT, on or off
    "pitch": None,
    "yaw": _axis(0),
}
PAD_LAYOUTS: dict[str, dict[str, dict[str, Any] | None]] = {
    "xbox": _XBOX,
    "f310-x": _XBOX,  # the F310 in XInput mode (switch at "X") is an Xbox pad to the driver
    "f310-d": _F310_D,
}
# ArduSub RC input (what QGroundControl's joystick becomes, and what mavros OverrideRCIn
# sends): 1 pitch, 2 roll, 3 throttle (heave), 4 yaw, 5 forward (surge), 6 lateral (sway);
# PWM 1100–1900 µs, 1500 neutral. ArduSub's body frame is FRD (NED): a high lateral PWM
# goes right, a high yaw PWM turns right (clockwise from above), a high pitch PWM raises
# the nose; in our FLU frame those are −sway, −yaw and −pitch.
RC_LAYOUTS: dict[str, dict[str, dict[str, Any] | None]] = {
    "ardusub": {
        "surge": _channel(5),
        "sway": _channel(6, -1),
        "heave": _channel(3),
        "roll": _channel(2),
        "pitch": _channel(1, -1),
        "yaw": _channel(4, -1),
    }
}
RC_NEUTRAL = 1500.0  # [µs]
RC_SPAN = 400.0  # [µs]
DEAD_ZONE = 0.05  # [1] the pads' default


class JoyAxis(Frozen):
    """One demand axis read from a `sensor_msgs/Joy` message."""

    axis: Index | None = Field(
        None, description="index into the message's `axes` [index from 0]; null: none"
    )
    minus_axis: Index | None = Field(
        None,
        description="index of an axis read the same way and subtracted (LT in RT − LT) "
        "[index from 0]; null: none",
    )
    trigger: bool = Field(
        False,
        description="the axes are triggers that rest at +1 and read −1 fully pressed; "
        "they count (1 − a)/2: 0 at rest, 1 pressed [true/false]",
    )
    button: Index | None = Field(
        None, description="index into `buttons`: adds 1 while pressed [index from 0]; null: none"
    )
    minus_button: Index | None = Field(
        None,
        description="index into `buttons`: subtracts 1 while pressed [index from 0]; null: none",
    )
    sign: Sign = Field(1, description="+1 or −1: multiplies the reading [1]")
    dead_zone: DeadZone | None = Field(
        None,
        description="readings of at most this magnitude count as 0, the rest is rescaled to "
        "reach 1 at full travel [fraction of full travel, 0 ≤ x < 1]; default: the section's",
    )
    gain: NonNegative = Field(
        1.0, description="demand per unit reading [1]; the result is clipped to [−1, 1]"
    )

    @model_validator(mode="after")
    def _trigger_needs_axis(self) -> JoyAxis:
        if self.trigger and self.axis is None and self.minus_axis is None:
            raise ValueError("'trigger: true' needs an 'axis' or 'minus_axis'")
        return self


class RcChannel(Frozen):
    """One demand axis read from an RC channel (mavros `OverrideRCIn`)."""

    channel: Channel | None = Field(
        None, description="RC channel, numbered from 1 as ArduSub does [channel number]"
    )
    sign: Sign = Field(1, description="+1 or −1: multiplies the reading [1]")
    dead_zone: DeadZone | None = Field(
        None,
        description="readings of at most this magnitude count as 0 [fraction of the span, "
        "0 ≤ x < 1]; default: the `rc` section's",
    )
    gain: NonNegative = Field(
        1.0, description="demand per unit reading [1]; the result is clipped to [−1, 1]"
    )


class RcSpec(Frozen):
    """The `joystick.rc` section: RC channels (PWM) -> demand."""

    preset: Literal["ardusub"] = Field(
        "ardusub",
        description="channel layout: `ardusub` (1 pitch, 2 roll, 3 heave, 4 yaw, 5 surge, 6 sway)",
    )
    neutral: Positive = Field(RC_NEUTRAL, description="PWM of a centred stick [µs]")
    span: Positive = Field(
        RC_SPAN,
        description="PWM change from neutral to full travel [µs]; reading = "
        "(PWM − neutral) / span, clipped to [−1, 1]",
    )
    dead_zone: DeadZone = Field(
        0.0, description="default dead zone of every channel [fraction of the span, 0 ≤ x < 1]"
    )
    surge: RcChannel | None = Field(None, description="the channel of surge (forward, +x) [1]")
    sway: RcChannel | None = Field(None, description="the channel of sway (left, +y) [1]")
    heave: RcChannel | None = Field(None, description="the channel of heave (up, +z) [1]")
    roll: RcChannel | None = Field(None, description="the channel of roll (about +x) [1]")
    pitch: RcChannel | None = Field(
        None, description="the channel of pitch (about +y, nose down) [1]"
    )
    yaw: RcChannel | None = Field(None, description="the channel of yaw (about +z, left) [1]")

    def mapping(self) -> dict[str, Any]:
        """The resolved RC mapping (see ``JoystickSpec.mapping``)."""
        layout = RC_LAYOUTS[self.preset]
        channels: dict[str, dict[str, Any] | None] = {}
        for dof in DOFS:
            entry = _override(
                layout[dof], getattr(self, dof), dof in self.model_fields_set, ("channel",)
            )
            if entry is not None and entry["channel"] is None:
                raise ValueError(
                    f"{dof}: the '{self.preset}' preset reads no channel for {dof}; give 'channel'"
                )
            if entry is not None and entry["dead_zone"] is None:
                entry["dead_zone"] = self.dead_zone
            channels[dof] = entry
        return {
            "preset": self.preset,
            "neutral": self.neutral,
            "span": self.span,
            "channels": channels,
        }

    @model_validator(mode="after")
    def _resolves(self) -> RcSpec:
        self.mapping()
        return self


def _override(
    base: dict[str, Any] | None, given: Frozen | None, is_set: bool, inputs: tuple[str, ...]
) -> dict[str, Any] | None:
    """The preset's entry with what the user gave over it.

    ``null`` unmaps the axis. Keys that choose the input (``inputs``) replace the preset's
    input as a whole: naming any of them resets the others to their defaults. The shaping
    keys (sign, dead zone, gain) replace the preset's one by one.
    """
    if not is_set:
        return copy.deepcopy(base)
    if given is None:
        return None
    given_keys = given.model_fields_set
    entry = copy.deepcopy(base) if base is not None else given.model_dump()
    full = given.model_dump()
    if given_keys & set(inputs) or base is None:
        for key in inputs:
            entry[key] = full[key]
    for key in given_keys - set(inputs):
        entry[key] = full[key]
    return entry


class JoystickSpec(Frozen):
    """The `joystick` section: how a `sensor_msgs/Joy` pad and RC channels give demands."""

    preset: Literal["xbox", "f310-x", "f310-d"] = Field(
        "xbox",
        description="pad layout of the ROS joy driver: `xbox` (Xbox 360/One), `f310-x` "
        "(Logitech F310 in XInput mode, as xbox), `f310-d` (F310 in DirectInput mode)",
    )
    dead_zone: DeadZone = Field(
        DEAD_ZONE,
        description="default dead zone of every axis [fraction of full travel, 0 ≤ x < 1]",
    )
    surge: JoyAxis | None = Field(None, description="what drives surge (forward, +x) [1]")
    sway: JoyAxis | None = Field(None, description="what drives sway (left, +y) [1]")
    heave: JoyAxis | None = Field(None, description="what drives heave (up, +z) [1]")
    roll: JoyAxis | None = Field(None, description="what drives roll (about +x) [1]")
    pitch: JoyAxis | None = Field(None, description="what drives pitch (about +y, nose down) [1]")
    yaw: JoyAxis | None = Field(None, description="what drives yaw (about +z, left) [1]")
    rc: RcSpec = Field(RcSpec(), description="RC channels (mavros OverrideRCIn) [1]")

    @field_validator("preset", mode="before")
    @classmethod
    def _rc_preset_here(cls, value: Any) -> Any:
        if value in RC_PRESETS:
            raise ValueError(
                f"'{value}' is a preset of RC channels: write it as 'rc: {{preset: {value}}}'; "
                f"pad presets are: {', '.join(PAD_PRESETS)}"
            )
        return value

    def mapping(self) -> dict[str, Any]:
        """The resolved mapping, plain JSON-able data.

        ``{"preset": str, "axes": {dof: entry | None}, "rc": {"preset", "neutral", "span",
        "channels": {dof: entry | None}}}``; a Joy entry has ``axis``, ``minus_axis``,
        ``trigger``, ``button``, ``minus_button``, ``sign``, ``dead_zone``, ``gain``; an RC
        entry ``channel``, ``sign``, ``dead_zone``, ``gain``. ``None``: nothing drives it.
        """
        layout = PAD_LAYOUTS[self.preset]
        axes: dict[str, dict[str, Any] | None] = {}
        for dof in DOFS:
            entry = _override(
                layout[dof], getattr(self, dof), dof in self.model_fields_set, INPUT_KEYS
            )
            if entry is not None and all(
                entry[key] is None for key in ("axis", "minus_axis", "button", "minus_button")
            ):
                raise ValueError(
                    f"{dof}: the '{self.preset}' preset reads nothing for {dof}; give 'axis' "
                    "or 'button' (or null to leave it free)"
                )
            if entry is not None and entry["dead_zone"] is None:
                entry["dead_zone"] = self.dead_zone
            axes[dof] = entry
        return {"preset": self.preset, "axes": axes, "rc": self.rc.mapping()}

    @model_validator(mode="after")
    def _resolves(self) -> JoystickSpec:
        self.mapping()
        return self


def default_mapping() -> dict[str, Any]:
    """The mapping of a vehicle without a ``joystick`` section (the xbox preset)."""
    return JoystickSpec().mapping()
