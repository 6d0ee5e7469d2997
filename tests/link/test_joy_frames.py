"""A joy frame the vehicle's joystick mapping cannot read is a rejected frame, not 'at rest'.

The bundled BlueROV2 maps the xbox preset: axes 0-5 (RT is axis 5), no buttons. A frame
with fewer axes than that, or a NaN in a mapped axis, is refused with the reason, as a
replayed bag refuses such a message (docs/joystick.md), and the link counts it.
"""

from __future__ import annotations

import pytest

from urblc.errors import ProtocolError
from urblc.link.protocol import Command
from urblc.link.sources import convert_command
from urblc.runtime.commands import command_mapper

REST = (0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


def test_a_full_joy_frame_at_rest_commands_nothing(bluerov2):
    u = convert_command(command_mapper(bluerov2), Command("joy", REST, (0,) * 11), 6)
    assert not u.any()


@pytest.mark.parametrize(
    ("axes", "reason"),
    [
        (REST[:4], "fewer than 6 axes"),
        ((0.0, float("nan"), 1.0, 0.0, 0.0, 1.0), "NaN axes"),
        ((0.0, 0.0, 1.0, 0.0, float("inf"), 1.0), "infinite axes"),
    ],
)
def test_a_joy_frame_the_mapping_cannot_read_is_rejected(bluerov2, axes, reason):
    with pytest.raises(ProtocolError) as err:
        convert_command(command_mapper(bluerov2), Command("joy", axes, ()), 6)
    assert (
        str(err.value) == f"joy command not usable: the joystick mapping cannot read it ({reason})"
    )
