"""``JoystickMap``: dead zones, gains, clipping, missing and odd inputs, RC channels, and the
demand's path through the allocation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from urblc.compile.vehicle import CompiledVehicle
from urblc.runtime.commands import ProfileSource
from urblc.runtime.joystick import JoystickMap, check_mapping
from urblc.schema.joystick import JoystickSpec, default_mapping
from urblc.schema.profile import LoadedProfile, ProfileSpec
from urblc.schema.yamlio import LineMap

SURGE, SWAY, HEAVE, ROLL, PITCH, YAW = range(6)
REST = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]  # xbox: triggers (2, 5) rest at +1


def joy_map(**section) -> JoystickMap:
    return JoystickMap(JoystickSpec.model_validate(section).mapping())


def axes(**moved: float) -> list[float]:
    out = list(REST)
    for name, value in moved.items():
        out[int(name[1:])] = value
    return out


def test_dead_zone_is_scaled() -> None:
    joy = joy_map(surge={"dead_zone": 0.2})
    surge = [joy.demand_from_joy(axes(a4=x))[SURGE] for x in (0.1, 0.2, 0.3, 0.6, 1.0)]
    assert surge == pytest.approx([0.0, 0.0, 0.125, 0.5, 1.0], abs=1e-15)
    assert joy.demand_from_joy(axes(a4=-0.6))[SURGE] == pytest.approx(-0.5)


def test_default_dead_zone_hides_stick_noise() -> None:
    joy = joy_map()
    noisy = [0.04, -0.049, 0.999, -0.03, 0.05, 0.9995, 0.0, 0.0]  # centred, triggers ~rest
    assert joy.demand_from_joy(noisy).tolist() == [0.0] * 6


def test_zero_dead_zone_passes_everything() -> None:
    joy = joy_map(dead_zone=0.0)
    assert joy.demand_from_joy(axes(a4=0.01))[SURGE] == pytest.approx(0.01)


def test_gain_then_clip() -> None:
    joy = joy_map(dead_zone=0.0, surge={"gain": 0.5}, heave={"gain": 2.0})
    demand = joy.demand_from_joy(axes(a4=0.8, a1=0.75))
    assert demand[SURGE] == pytest.approx(0.4)
    assert demand[HEAVE] == 1.0  # 1.5 clipped
    assert joy_map(surge={"gain": 0.0}).demand_from_joy(axes(a4=1.0))[SURGE] == 0.0


def test_sign_flips() -> None:
    joy = joy_map(surge={"sign": -1})
    assert joy.demand_from_joy(axes(a4=1.0))[SURGE] == -1.0


def test_readings_beyond_full_travel_are_clipped() -> None:
    joy = joy_map()
    assert joy.demand_from_joy(axes(a4=3.0))[SURGE] == 1.0
    assert joy.demand_from_joy(axes(a5=-2.0))[ROLL] == 1.0  # a trigger past −1


def test_axes_the_message_lacks_count_as_at_rest() -> None:
    joy = joy_map()
    assert joy.demand_from_joy([]).tolist() == [0.0] * 6
    # 2 axes only: heave and yaw read, the triggers (2, 5) are missing: no roll (not 0.5)
    assert joy.demand_from_joy([0.5, 1.0]).tolist() == pytest.approx(
        [0, 0, 1, 0, 0, (0.5 - 0.05) / 0.95]
    )
    # a far index on a short message
    far = joy_map(surge={"axis": 40})
    assert far.demand_from_joy(axes(a4=1.0))[SURGE] == 0.0


def test_non_finite_readings_count_as_at_rest() -> None:
    joy = joy_map()
    assert joy.demand_from_joy(axes(a4=float("nan"), a5=float("nan"))).tolist() == [0.0] * 6
    assert joy.demand_from_joy(axes(a1=float("inf")))[HEAVE] == 0.0


def test_buttons() -> None:
    joy = joy_map(pitch={"button": 3, "minus_button": 0, "gain": 0.5})
    assert joy.demand_from_joy(REST, [0, 0, 0, 1])[PITCH] == 0.5
    assert joy.demand_from_joy(REST, [1, 0, 0, 0])[PITCH] == -0.5
    assert joy.demand_from_joy(REST, [1, 0, 0, 1])[PITCH] == 0.0
    assert joy.demand_from_joy(REST, [0, 0, 0, 2])[PITCH] == 0.5  # pressed is non-zero
    assert joy.demand_from_joy(REST, [1])[PITCH] == -0.5  # button 3 missing: not pressed
    assert joy.demand_from_joy(REST)[PITCH] == 0.0


def test_stick_and_button_add() -> None:
    joy = joy_map(dead_zone=0.0, surge={"axis": 4, "button": 0})
    assert joy.demand_from_joy(axes(a4=0.25), [1])[SURGE] == 1.0  # clipped
    assert joy.demand_from_joy(axes(a4=-0.25), [1])[SURGE] == 0.75


def test_rows_of_different_lengths() -> None:
    joy = joy_map()
    rows = [REST, [0.0, 1.0], axes(a4=1.0, a5=-1.0)]
    demands = joy.demands_from_joy(rows, [[], [], []])
    assert demands.tolist() == [[0] * 6, [0, 0, 1, 0, 0, 0], [1, 0, 0, 1, 0, 0]]
    assert demands.tolist() == [joy.demand_from_joy(row).tolist() for row in rows]
    with pytest.raises(ValueError, match=r"^3 rows of axes but 1 rows of buttons$"):
        joy.demands_from_joy(rows, [[]])


def test_rc_neutral_release_and_no_change() -> None:
    joy = joy_map()
    base = [1500] * 18
    for special in (0, 65535):
        channels = list(base)
        channels[4] = special  # surge
        assert joy.demand_from_rc(channels).tolist() == [0.0] * 6
    assert joy.demand_from_rc([0] * 18).tolist() == [0.0] * 6
    assert joy.demand_from_rc([65535] * 18).tolist() == [0.0] * 6


def test_rc_span_clip_and_short_messages() -> None:
    joy = joy_map()
    assert joy.demand_from_rc([1500, 1500, 2100, 1500, 1000, 1500])[HEAVE] == 1.0
    assert joy.demand_from_rc([1500, 1500, 2100, 1500, 1000, 1500])[SURGE] == -1.0
    # an 8-channel message (older mavros) and a 4-channel one: missing channels are neutral
    assert joy.demand_from_rc([1500, 1500, 1500, 1500, 1700, 1500, 1500, 1500])[SURGE] == 0.5
    assert joy.demand_from_rc([1500, 1500, 1700, 1500]).tolist() == [0, 0, 0.5, 0, 0, 0]
    assert joy.demand_from_rc([]).tolist() == [0.0] * 6


def test_rc_neutral_span_and_dead_zone_settings() -> None:
    joy = joy_map(rc={"neutral": 1520, "span": 380, "dead_zone": 0.1})
    channels = [1520] * 8
    channels[4] = 1558  # 38 µs = 0.1 of the span: inside the dead zone
    assert joy.demand_from_rc(channels)[SURGE] == 0.0
    channels[4] = 1900
    assert joy.demand_from_rc(channels)[SURGE] == 1.0
    channels[4] = 1710  # 0.5 of the span -> (0.5 − 0.1)/0.9
    assert joy.demand_from_rc(channels)[SURGE] == pytest.approx(0.4 / 0.9)


def test_rc_gain_sign_and_unmapped() -> None:
    joy = joy_map(rc={"surge": {"gain": 0.5, "sign": -1}, "yaw": None})
    channels = [1500] * 18
    channels[4] = 1900
    channels[3] = 1900
    assert joy.demand_from_rc(channels).tolist() == [-0.5, 0, 0, 0, 0, 0]


def test_check_mapping_rejects_broken_data() -> None:
    check_mapping(default_mapping())
    broken = default_mapping()
    broken["axes"]["roll"]["trigger"] = "yes"
    with pytest.raises(ValueError, match=r"^joystick.axes.roll.trigger is 'yes', expected true"):
        JoystickMap(broken)
    broken = default_mapping()
    broken["axes"]["roll"]["dead_zone"] = 1.0
    with pytest.raises(ValueError, match=r"dead_zone is 1.0, expected a number in \[0, 1\)$"):
        check_mapping(broken)
    broken = default_mapping()
    del broken["axes"]["roll"]["gain"]
    with pytest.raises(ValueError, match=r"^joystick.axes.roll must have the keys axis, "):
        check_mapping(broken)
    broken = default_mapping()
    broken["rc"]["channels"]["surge"]["channel"] = True
    with pytest.raises(ValueError, match=r"channel is True, expected a channel number >= 1$"):
        check_mapping(broken)


def test_joystick_demand_takes_the_profile_path(bluerov2: CompiledVehicle) -> None:
    joy = JoystickMap.for_vehicle(bluerov2)
    demand = joy.demand_from_joy(axes(a4=0.6, a3=-0.3, a1=0.2), [0] * 11)
    commands = bluerov2.allocation.demand_to_command(demand)
    spec = ProfileSpec.model_validate(
        {
            "segments": [
                {
                    "duration": 1.0,
                    "demand": dict(
                        zip(("surge", "sway", "heave"), demand[:3].tolist(), strict=True)
                    ),
                }
            ]
        }
    )
    profile = LoadedProfile(spec, Path("joy.yaml"), LineMap(Path("joy.yaml")))
    source = ProfileSource(profile, bluerov2, 0.02, 1.0)
    assert np.array_equal(source.command(0.0), np.clip(commands, -1, 1))
    assert np.any(commands != 0)
