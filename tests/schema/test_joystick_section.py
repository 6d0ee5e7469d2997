"""The overlay's ``joystick`` section: presets, their layouts and signs, overrides, errors,
and the resolved mapping carried by the compiled vehicle and the build artifact."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from urblc.bundled import vehicle_path
from urblc.compile.artifact import load, save
from urblc.compile.vehicle import CompiledVehicle, compile_path
from urblc.errors import ArtifactError, SpecError
from urblc.runtime.joystick import JoystickMap
from urblc.schema.joystick import (
    DOFS,
    PAD_PRESETS,
    JoyAxis,
    JoystickSpec,
    RcChannel,
    RcSpec,
    default_mapping,
)
from urblc.schema.vehicle import VehicleSpec, load_vehicle

SURGE, SWAY, HEAVE, ROLL, PITCH, YAW = range(6)
# rest positions of the ROS joy driver's axes: sticks and d-pad 0, analog triggers +1
REST = {
    "xbox": [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    "f310-x": [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    "f310-d": [0.0] * 6,
}
# (left stick x, left stick y, right stick x, right stick y) axis indices per preset
STICKS = {"xbox": (0, 1, 3, 4), "f310-x": (0, 1, 3, 4), "f310-d": (0, 1, 2, 3)}
BUTTONS = [0] * 12


def pad(preset: str, **axes: float) -> list[float]:
    """The preset's rest position with some axes moved (``a4=1.0``: axis 4 at +1)."""
    out = list(REST[preset])
    for name, value in axes.items():
        out[int(name[1:])] = value
    return out


def mapping(**section) -> JoystickMap:
    return JoystickMap(JoystickSpec.model_validate(section).mapping())


# --- presets: layouts and signs -------------------------------------------------------------


@pytest.mark.parametrize("preset", PAD_PRESETS)
def test_pad_preset_rests_at_zero(preset: str) -> None:
    joy = mapping(preset=preset)
    assert joy.demand_from_joy(REST[preset], BUTTONS).tolist() == [0.0] * 6


def moved(preset: str, axis: int, value: float) -> list[float]:
    """The demand from the preset's rest position with one axis moved."""
    return mapping(preset=preset).demand_from_joy(pad(preset, **{f"a{axis}": value})).tolist()


@pytest.mark.parametrize("preset", PAD_PRESETS)
def test_pad_preset_sticks_up_are_forward_and_up(preset: str) -> None:
    _, ly, _, ry = STICKS[preset]
    # ROS joy: +1 = stick up. Right stick up = surge forward, left stick up = heave up.
    assert moved(preset, ry, 1.0) == [1, 0, 0, 0, 0, 0]
    assert moved(preset, ly, 1.0) == [0, 0, 1, 0, 0, 0]
    assert moved(preset, ry, -1.0) == [-1, 0, 0, 0, 0, 0]
    assert moved(preset, ly, -1.0) == [0, 0, -1, 0, 0, 0]


@pytest.mark.parametrize("preset", PAD_PRESETS)
def test_pad_preset_sticks_left_are_left_and_yaw_left(preset: str) -> None:
    lx, _, rx, _ = STICKS[preset]
    # ROS joy: +1 = stick left. Right stick left = sway +y, left stick left = yaw +z (FLU).
    assert moved(preset, rx, 1.0) == [0, 1, 0, 0, 0, 0]
    assert moved(preset, lx, 1.0) == [0, 0, 0, 0, 0, 1]
    assert moved(preset, rx, -1.0) == [0, -1, 0, 0, 0, 0]
    assert moved(preset, lx, -1.0) == [0, 0, 0, 0, 0, -1]


@pytest.mark.parametrize("preset", ["xbox", "f310-x"])
def test_xbox_triggers_roll_right_minus_left_and_rest_at_zero(preset: str) -> None:
    joy = mapping(preset=preset)
    # LT is axis 2, RT axis 5; +1 at rest, −1 fully pressed
    assert joy.demand_from_joy(pad(preset), BUTTONS)[ROLL] == 0.0
    assert joy.demand_from_joy(pad(preset, a5=-1.0), BUTTONS)[ROLL] == 1.0  # RT: roll right
    assert joy.demand_from_joy(pad(preset, a2=-1.0), BUTTONS)[ROLL] == -1.0  # LT
    assert joy.demand_from_joy(pad(preset, a2=-1.0, a5=-1.0), BUTTONS)[ROLL] == 0.0
    # half pressed (a = 0): (1 − 0)/2 = 0.5, less the 5 % dead zone, rescaled
    assert joy.demand_from_joy(pad(preset, a5=0.0), BUTTONS)[ROLL] == pytest.approx(
        (0.5 - 0.05) / 0.95
    )
    # the triggers drive nothing else
    demand = joy.demand_from_joy(pad(preset, a2=-1.0, a5=0.3), BUTTONS)
    assert [d for i, d in enumerate(demand) if i != ROLL] == [0.0] * 5


def test_f310_directinput_triggers_are_buttons() -> None:
    joy = mapping(preset="f310-d")
    rest = REST["f310-d"]
    rt = [0] * 12
    rt[7] = 1
    lt = [0] * 12
    lt[6] = 1
    assert joy.demand_from_joy(rest, rt)[ROLL] == 1.0
    assert joy.demand_from_joy(rest, lt)[ROLL] == -1.0
    assert joy.demand_from_joy(rest, [1] * 12)[ROLL] == 0.0


def test_pad_presets_leave_pitch_free() -> None:
    for preset in PAD_PRESETS:
        assert JoystickSpec(preset=preset).mapping()["axes"]["pitch"] is None


def test_ardusub_rc_channels_and_signs() -> None:
    rc = mapping()  # every section has the ardusub RC layout unless told otherwise

    def moved(channel: int, pwm: int) -> list[int]:
        channels = [1500] * 18
        channels[channel - 1] = pwm
        return channels

    assert rc.demand_from_rc([1500] * 18).tolist() == [0.0] * 6
    assert rc.demand_from_rc(moved(5, 1900)).tolist() == [1, 0, 0, 0, 0, 0]  # forward
    assert rc.demand_from_rc(moved(3, 1900)).tolist() == [0, 0, 1, 0, 0, 0]  # throttle up
    # ArduSub is FRD: lateral > 1500 goes right = −y, yaw > 1500 turns right = −z,
    # pitch > 1500 raises the nose = −pitch (ours is nose down); roll > 1500 rolls right
    assert rc.demand_from_rc(moved(6, 1900)).tolist() == [0, -1, 0, 0, 0, 0]
    assert rc.demand_from_rc(moved(4, 1900)).tolist() == [0, 0, 0, 0, 0, -1]
    assert rc.demand_from_rc(moved(1, 1900)).tolist() == [0, 0, 0, 0, -1, 0]
    assert rc.demand_from_rc(moved(2, 1900)).tolist() == [0, 0, 0, 1, 0, 0]
    assert rc.demand_from_rc(moved(5, 1300)).tolist() == [-0.5, 0, 0, 0, 0, 0]


def test_default_is_the_xbox_preset() -> None:
    assert default_mapping() == JoystickSpec(preset="xbox").mapping()
    assert VehicleSpec(name="x", urdf="x.urdf").joystick.mapping() == default_mapping()
    assert default_mapping()["preset"] == "xbox"
    assert default_mapping()["rc"]["preset"] == "ardusub"
    json.dumps(default_mapping())  # plain data


def test_f310_xinput_is_the_xbox_layout() -> None:
    xbox, f310 = JoystickSpec(preset="xbox").mapping(), JoystickSpec(preset="f310-x").mapping()
    assert xbox["axes"] == f310["axes"]
    assert f310["preset"] == "f310-x"


# --- overrides ------------------------------------------------------------------------------


def test_shaping_keys_keep_the_preset_input() -> None:
    m = JoystickSpec.model_validate(
        {"surge": {"gain": 0.5}, "yaw": {"sign": -1, "dead_zone": 0.2}}
    ).mapping()
    assert m["axes"]["surge"] == {**default_mapping()["axes"]["surge"], "gain": 0.5}
    assert m["axes"]["yaw"]["axis"] == 0
    assert (m["axes"]["yaw"]["sign"], m["axes"]["yaw"]["dead_zone"]) == (-1, 0.2)


def test_an_input_key_replaces_the_preset_input_as_a_whole() -> None:
    m = JoystickSpec.model_validate({"roll": {"axis": 6}, "surge": {"gain": 2.0}}).mapping()
    roll = m["axes"]["roll"]
    assert (roll["axis"], roll["minus_axis"], roll["trigger"]) == (6, None, False)
    assert roll["gain"] == 1.0 and roll["dead_zone"] == 0.05


def test_null_unmaps_and_pitch_can_be_mapped() -> None:
    m = JoystickSpec.model_validate({"yaw": None, "pitch": {"axis": 7, "sign": -1}}).mapping()
    assert m["axes"]["yaw"] is None
    assert m["axes"]["pitch"]["axis"] == 7 and m["axes"]["pitch"]["sign"] == -1
    joy = JoystickMap(m)
    assert joy.demand_from_joy(pad("xbox", a0=1.0, a7=1.0)).tolist() == [0, 0, 0, 0, -1, 0]


def test_section_dead_zone_applies_where_an_axis_has_none() -> None:
    m = JoystickSpec.model_validate({"dead_zone": 0.1, "surge": {"dead_zone": 0.3}}).mapping()
    assert m["axes"]["surge"]["dead_zone"] == 0.3
    assert m["axes"]["heave"]["dead_zone"] == 0.1
    assert m["rc"]["channels"]["surge"]["dead_zone"] == 0.0  # RC has its own default


def test_rc_overrides() -> None:
    m = JoystickSpec.model_validate(
        {"rc": {"neutral": 1520, "span": 380, "dead_zone": 0.1, "sway": {"channel": 8}}}
    ).mapping()["rc"]
    assert (m["neutral"], m["span"]) == (1520.0, 380.0)
    assert m["channels"]["sway"] == {"channel": 8, "sign": -1, "dead_zone": 0.1, "gain": 1.0}
    assert m["channels"]["surge"]["dead_zone"] == 0.1


# --- errors, through an overlay file ----------------------------------------------------------

OVERLAY = "name: testbot\nurdf: bot.urdf\njoystick:\n"


def overlay_error(tmp_path: Path, section: str) -> str:
    path = tmp_path / "vehicle.yaml"
    path.write_text(OVERLAY + section, encoding="utf-8")
    with pytest.raises(SpecError) as err:
        load_vehicle(path)
    text = str(err.value)
    assert text.startswith(f"{path}:")
    return text[len(str(path)) :]


JOY_KEYS = "axis, button, dead_zone, gain, minus_axis, minus_button, sign, trigger"
SECTION_KEYS = "dead_zone, heave, pitch, preset, rc, roll, surge, sway, yaw"
RC_KEYS = "dead_zone, heave, neutral, pitch, preset, roll, span, surge, sway, yaw"


@pytest.mark.parametrize(
    ("section", "message"),
    [
        pytest.param(
            "  preset: ps4\n",
            ":4: joystick.preset: Input should be 'xbox', 'f310-x' or 'f310-d' (got 'ps4')",
            id="unknown-preset",
        ),
        pytest.param(
            "  preset: ardusub\n",
            ":4: joystick.preset: 'ardusub' is a preset of RC channels: write it as "
            "'rc: {preset: ardusub}'; pad presets are: xbox, f310-x, f310-d (got 'ardusub')",
            id="rc-preset-as-pad-preset",
        ),
        pytest.param(
            "  colour: red\n",
            f":4: joystick.colour: unknown key; valid keys here are: {SECTION_KEYS}",
            id="unknown-key",
        ),
        pytest.param(
            "  surge: {axis: 4, invert: true}\n",
            f":4: joystick.surge.invert: unknown key; valid keys here are: {JOY_KEYS}",
            id="unknown-axis-key",
        ),
        pytest.param(
            "  surge: {axis: -1}\n",
            ":4: joystick.surge.axis: Input should be greater than or equal to 0 (got -1)",
            id="negative-index",
        ),
        pytest.param(
            "  surge: {axis: 1.5}\n",
            ":4: joystick.surge.axis: Input should be a valid integer, got a number with a "
            "fractional part (got 1.5)",
            id="fractional-index",
        ),
        pytest.param(
            "  surge: {axis: true}\n",
            ":4: joystick.surge.axis: expected an integer index, not a boolean (got True)",
            id="boolean-index",
        ),
        pytest.param(
            "  surge: {sign: 2}\n",
            ":4: joystick.surge.sign: Input should be 1 or -1 (got 2)",
            id="bad-sign",
        ),
        pytest.param(
            "  dead_zone: 1\n",
            ":4: joystick.dead_zone: Input should be less than 1 (got 1)",
            id="dead-zone-one",
        ),
        pytest.param(
            "  surge: {gain: -1}\n",
            ":4: joystick.surge.gain: Input should be greater than or equal to 0 (got -1)",
            id="negative-gain",
        ),
        pytest.param(
            "  surge: {gain: .nan}\n",
            ":4: joystick.surge.gain: Input should be a finite number (got nan)",
            id="nan-gain",
        ),
        pytest.param(
            "  roll: {trigger: true}\n",
            ":4: joystick.roll: 'trigger: true' needs an 'axis' or 'minus_axis'",
            id="trigger-without-axis",
        ),
        pytest.param(
            "  pitch: {gain: 2}\n",
            ":3: joystick: pitch: the 'xbox' preset reads nothing for pitch; give 'axis' or "
            "'button' (or null to leave it free)",
            id="shaping-an-unmapped-axis",
        ),
        pytest.param(
            "  surge: 4\n",
            ":4: joystick.surge: expected a mapping, got 4",
            id="axis-not-a-mapping",
        ),
        pytest.param(
            "  rc: {preset: sbus}\n",
            ":4: joystick.rc.preset: Input should be 'ardusub' (got 'sbus')",
            id="unknown-rc-preset",
        ),
        pytest.param(
            "  rc: {sway: {channel: 0}}\n",
            ":4: joystick.rc.sway.channel: Input should be greater than or equal to 1 (got 0)",
            id="rc-channel-zero",
        ),
        pytest.param(
            "  rc: {span: 0}\n",
            ":4: joystick.rc.span: Input should be greater than 0 (got 0)",
            id="rc-span-zero",
        ),
        pytest.param(
            "  rc: {colour: red}\n",
            f":4: joystick.rc.colour: unknown key; valid keys here are: {RC_KEYS}",
            id="rc-unknown-key",
        ),
        pytest.param(
            "  rc: {surge: {axis: 4}}\n",
            ":4: joystick.rc.surge.axis: unknown key; valid keys here are: channel, dead_zone, "
            "gain, sign",
            id="rc-axis-key",
        ),
    ],
)
def test_bad_joystick_section(tmp_path: Path, section: str, message: str) -> None:
    assert overlay_error(tmp_path, section) == message


def test_good_section_in_an_overlay(tmp_path: Path) -> None:
    path = tmp_path / "vehicle.yaml"
    path.write_text(
        OVERLAY + "  preset: f310-d\n  surge: {gain: 0.5}\n  rc: {yaw: {sign: 1}}\n",
        encoding="utf-8",
    )
    m = load_vehicle(path).spec.joystick.mapping()
    assert m["preset"] == "f310-d"
    assert m["axes"]["surge"]["axis"] == 3 and m["axes"]["surge"]["gain"] == 0.5
    assert m["rc"]["channels"]["yaw"] == {"channel": 4, "sign": 1, "dead_zone": 0.0, "gain": 1.0}


def test_every_field_has_a_description_with_a_unit() -> None:
    for model in (JoystickSpec, JoyAxis, RcSpec, RcChannel):
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name} has no description"
            assert re.search(r"\[[^\]]+\]|`", field.description), (
                f"{model.__name__}.{name}: no unit or value list in {field.description!r}"
            )
    assert all(dof in JoystickSpec.model_fields for dof in DOFS)
    assert "joystick" in VehicleSpec.model_fields


def test_the_guide_documents_every_key_and_preset() -> None:
    text = (Path(__file__).resolve().parents[2] / "docs" / "joystick.md").read_text()
    for model in (JoystickSpec, JoyAxis, RcSpec, RcChannel):
        for name in model.model_fields:
            assert f"`{name}`" in text or f"`<axis>.{name}`" in text, name
    for preset in (*PAD_PRESETS, "ardusub"):
        assert f"`{preset}`" in text


# --- the compiled vehicle and the artifact ----------------------------------------------------


@pytest.fixture(scope="module")
def custom(tmp_path_factory: pytest.TempPathFactory) -> CompiledVehicle:
    folder = tmp_path_factory.mktemp("custom")
    source = vehicle_path()
    urdf = (source.parent / "../../urdf/bluerov2_ballasted.urdf").resolve()
    text = source.read_text(encoding="utf-8").replace(
        "urdf: ../../urdf/bluerov2_ballasted.urdf", f"urdf: {urdf}"
    )
    text += "\njoystick:\n  preset: f310-d\n  heave: {gain: 0.5}\n"
    (folder / "vehicle.yaml").write_text(text, encoding="utf-8")
    return compile_path(folder / "vehicle.yaml")


def test_compiled_vehicle_carries_the_resolved_mapping(
    bluerov2: CompiledVehicle, custom: CompiledVehicle
) -> None:
    assert bluerov2.joystick == default_mapping()
    assert custom.joystick["preset"] == "f310-d"
    assert custom.joystick["axes"]["heave"]["gain"] == 0.5
    demand = JoystickMap.for_vehicle(custom).demand_from_joy([0, 1.0, 0, 0, 0, 0])
    assert demand.tolist() == [0, 0, 0.5, 0, 0, 0]


def test_artifact_keeps_the_mapping(custom: CompiledVehicle, tmp_path: Path) -> None:
    save(custom, tmp_path / "v.urblc")
    assert load(tmp_path / "v.urblc").joystick == custom.joystick


def _rewrite_header(src: Path, dst: Path, change) -> Path:
    with np.load(src, allow_pickle=False) as npz:
        arrays = {key: npz[key] for key in npz.files}
    header = json.loads(str(arrays["header"]))
    change(header)
    arrays["header"] = np.array(json.dumps(header))
    with dst.open("wb") as f:
        np.savez(f, **arrays)
    return dst


def test_artifact_without_a_mapping_is_corrupted(custom: CompiledVehicle, tmp_path: Path) -> None:
    save(custom, tmp_path / "v.urblc")
    old = _rewrite_header(tmp_path / "v.urblc", tmp_path / "old.urblc", lambda h: h.pop("joystick"))
    with pytest.raises(ArtifactError, match=r"corrupted urblc build artifact \('joystick'\)"):
        load(old)


@pytest.mark.parametrize(
    ("change", "detail"),
    [
        pytest.param(
            lambda h: h.__setitem__("joystick", 5),
            "joystick mapping must have 'axes' and 'rc'",
            id="not-a-mapping",
        ),
        pytest.param(
            lambda h: h["joystick"]["axes"]["surge"].__setitem__("axis", -2),
            "joystick.axes.surge.axis is -2, expected an index >= 0 or null",
            id="negative-axis",
        ),
        pytest.param(
            lambda h: h["joystick"]["axes"].pop("yaw"),
            "joystick.axes must map each of surge, sway, heave, roll, pitch, yaw",
            id="missing-dof",
        ),
        pytest.param(
            lambda h: h["joystick"]["rc"]["channels"]["sway"].__setitem__("sign", 0),
            "joystick.rc.channels.sway.sign is 0, expected 1 or -1",
            id="rc-sign-zero",
        ),
        pytest.param(
            lambda h: h["joystick"]["rc"].__setitem__("span", -1),
            "joystick.rc.span is -1, expected a positive number",
            id="rc-span-negative",
        ),
    ],
)
def test_artifact_with_a_broken_mapping(
    custom: CompiledVehicle, tmp_path: Path, change, detail: str
) -> None:
    save(custom, tmp_path / "v.urblc")
    bad = _rewrite_header(tmp_path / "v.urblc", tmp_path / "bad.urblc", change)
    message = f"{bad}: corrupted urblc build artifact ({detail})"
    with pytest.raises(ArtifactError, match="^" + re.escape(message) + "$"):
        load(bad)
