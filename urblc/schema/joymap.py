"""A resolved joystick mapping as plain data (what a build artifact stores), and its check.

``urblc.schema.joystick.JoystickSpec.mapping`` writes it; ``urblc.runtime.joystick``
reads it; ``urblc.compile.artifact`` checks it on load. Plain dicts, lists and numbers:
no pydantic needed to run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
RC_RELEASE = 0  # OverrideRCIn.CHAN_RELEASE: hand the channel back to the real RC
RC_NO_CHANGE = 65535  # OverrideRCIn.CHAN_NOCHANGE: keep what the channel had
_JOY_KEYS = {
    "axis": "index",
    "minus_axis": "index",
    "trigger": "bool",
    "button": "index",
    "minus_button": "index",
    "sign": "sign",
    "dead_zone": "dead_zone",
    "gain": "gain",
}
_RC_KEYS = {"channel": "channel", "sign": "sign", "dead_zone": "dead_zone", "gain": "gain"}


_EXPECTED = {
    "index": "an index >= 0 or null",
    "channel": "a channel number >= 1",
    "bool": "true or false",
    "sign": "1 or -1",
    "dead_zone": "a number in [0, 1)",
    "gain": "a number >= 0",
}


def _is_number(value: Any) -> bool:
    return (
        not isinstance(value, bool) and isinstance(value, int | float) and bool(np.isfinite(value))
    )


def _check_value(kind: str, value: Any, where: str) -> None:
    ok = {
        "index": value is None or (type(value) is int and value >= 0),
        "channel": type(value) is int and value >= 1,
        "bool": isinstance(value, bool),
        "sign": value in (1, -1) and not isinstance(value, bool),
        "dead_zone": _is_number(value) and 0 <= value < 1,
        "gain": _is_number(value) and value >= 0,
    }[kind]
    if not ok:
        raise ValueError(f"{where} is {value!r}, expected {_EXPECTED[kind]}")


def _check_entries(entries: Any, keys: dict[str, str], where: str) -> None:
    if not isinstance(entries, dict) or set(entries) != set(DOFS):
        raise ValueError(f"{where} must map each of {', '.join(DOFS)}")
    for dof, entry in entries.items():
        if entry is None:
            continue
        if not isinstance(entry, dict) or set(entry) != set(keys):
            raise ValueError(f"{where}.{dof} must have the keys {', '.join(keys)}")
        for key, kind in keys.items():
            _check_value(kind, entry[key], f"{where}.{dof}.{key}")


def check_mapping(mapping: Any) -> None:
    """Raise ``ValueError`` unless ``mapping`` is a resolved joystick mapping."""
    if not isinstance(mapping, dict) or not {"axes", "rc"} <= set(mapping):
        raise ValueError("joystick mapping must have 'axes' and 'rc'")
    _check_entries(mapping["axes"], _JOY_KEYS, "joystick.axes")
    rc = mapping["rc"]
    if not isinstance(rc, dict) or not {"neutral", "span", "channels"} <= set(rc):
        raise ValueError("joystick.rc must have 'neutral', 'span' and 'channels'")
    for key in ("neutral", "span"):
        if not (_is_number(rc[key]) and rc[key] > 0):
            raise ValueError(f"joystick.rc.{key} is {rc[key]!r}, expected a positive number")
    _check_entries(rc["channels"], _RC_KEYS, "joystick.rc.channels")
