"""Command profiles: malformed files give one ``SpecError`` line; ``sample`` on good ones.

Cases marked ``xfail(strict=True)`` describe what a user *should* see where the current
message is wrong or unclear; the reason says what happens today.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from urblc.errors import SpecError
from urblc.schema.profile import AXES, LoadedProfile, load_profile

NAMES = ["t1", "t2", "t3"]
DEMAND_KEYS = "heave, pitch, roll, surge, sway, yaw"


def line_with(text: str, marker: str) -> int:
    hits = [i for i, line in enumerate(text.splitlines(), 1) if marker in line]
    assert len(hits) == 1, f"marker {marker!r} is on lines {hits}"
    return hits[0]


@dataclass(frozen=True)
class Bad:
    """A broken profile and the error it must give."""

    text: str
    key: str | None
    message: str  # regex of the message after ``file:line: key: ``
    at: str | None = None  # marker of the reported line
    line: int | None = None  # explicit line (when there is no marker)

    def expected_line(self) -> int | None:
        return line_with(self.text, self.at) if self.at is not None else self.line


def pattern(path: Path, case: Bad) -> str:
    line = case.expected_line()
    where = f"{path}:{line}" if line is not None else str(path)
    prefix = f"{where}: {case.key}: " if case.key else f"{where}: "
    return "^" + re.escape(prefix) + case.message + "$"


def write(tmp_path: Path, text: str, name: str = "profile.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def seg(body: str) -> str:
    """A one-segment profile; ``body`` is the segment's extra lines (4-space indented)."""
    return "description: test\nsegments:\n  - duration: 2.0\n" + body


ONE_OF = re.escape("give exactly one of 'demand' or 'thrusters'")

CASES = [
    pytest.param(
        Bad(
            seg("    demand: {surge: 0.5, spin: 1}\n"),
            "segments[0].demand.spin",
            re.escape(f"unknown key; valid keys here are: {DEMAND_KEYS}"),
            at="spin",
        ),
        id="unknown-demand-axis",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: 1.5}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be less than or equal to 1 (got 1.5)"),
            at="surge",
        ),
        id="demand-above-one",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: -1.01}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be greater than or equal to -1 (got -1.01)"),
            at="surge",
        ),
        id="demand-below-minus-one",
    ),
    pytest.param(
        Bad(
            seg("    thrusters: {t1: 2}\n"),
            "segments[0].thrusters.t1",
            re.escape("Input should be less than or equal to 1 (got 2)"),
            at="t1: 2",
        ),
        id="thruster-command-above-one",
    ),
    pytest.param(
        Bad(
            seg("    thrusters: {t1: no}\n"),
            "segments[0].thrusters.t1",
            re.escape("expected a number in [-1, 1], not a boolean (got False)"),
            at="t1: no",
        ),
        id="thruster-command-boolean",
    ),
    pytest.param(
        Bad(
            seg("    thrusters: {t1: [0, 2]}\n"),
            "segments[0].thrusters.t1",
            re.escape("Input should be less than or equal to 1 (ramp end) (got [0, 2])"),
            at="t1: [0, 2]",
        ),
        id="thruster-ramp-end-above-one",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [0, 0.5, 1]}\n"),
            "segments[0].demand.surge",
            re.escape("a ramp is [from, to]: 2 numbers, not 3 (got [0, 0.5, 1])"),
            at="surge",
        ),
        id="ramp-with-three-numbers",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [0.5]}\n"),
            "segments[0].demand.surge",
            re.escape("a ramp is [from, to]: 2 numbers, not 1 (got [0.5])"),
            at="surge",
        ),
        id="ramp-with-one-number",
    ),
    pytest.param(
        Bad(
            seg("    demand:\n      surge:\n        - 0\n        - 1\n        - 1\n"),
            "segments[0].demand.surge",
            re.escape("a ramp is [from, to]: 2 numbers, not 3 (got [0, 1, 1])"),
            at="surge:",
        ),
        id="block-ramp-with-three-numbers",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [0, 1.5]}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be less than or equal to 1 (ramp end) (got [0, 1.5])"),
            at="surge",
        ),
        id="ramp-end-above-one",
    ),
    pytest.param(
        Bad(
            seg("    demand: {heave: [-1.5, 0]}\n"),
            "segments[0].demand.heave",
            re.escape("Input should be greater than or equal to -1 (ramp start) (got [-1.5, 0])"),
            at="heave",
        ),
        id="ramp-start-below-minus-one",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [0, true]}\n"),
            "segments[0].demand.surge",
            re.escape("expected a number in [-1, 1] (ramp end), not a boolean (got [0, True])"),
            at="surge",
        ),
        id="ramp-end-boolean",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [0, null]}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be a valid number (ramp end) (got [0, None])"),
            at="surge",
        ),
        id="ramp-end-null",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: [fast, 0]}\n"),
            "segments[0].demand.surge",
            re.escape(
                "Input should be a valid number, unable to parse string as a number "
                "(ramp start) (got ['fast', 0])"
            ),
            at="surge",
        ),
        id="ramp-start-not-a-number",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: fast}\n"),
            "segments[0].demand.surge",
            re.escape(
                "Input should be a valid number, unable to parse string as a number (got 'fast')"
            ),
            at="surge",
        ),
        id="demand-not-a-number",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: null}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be a valid number (got None)"),
            at="surge",
        ),
        id="demand-null",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: .inf}\n"),
            "segments[0].demand.surge",
            re.escape("Input should be less than or equal to 1 (got inf)"),
            at="surge",
        ),
        id="demand-infinite",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: true}\n"),
            "segments[0].demand.surge",
            re.escape("expected a number in [-1, 1], not a boolean (got True)"),
            at="surge",
        ),
        id="demand-boolean",
    ),
    pytest.param(
        Bad(
            seg("    demand: {surge: 0.5}\n    thrusters: {t1: 0.2}\n"),
            "segments[0]",
            ONE_OF,
            at="duration: 2.0",
        ),
        id="demand-and-thrusters",
    ),
    pytest.param(
        Bad(seg(""), "segments[0]", ONE_OF, at="duration: 2.0"),
        id="neither-demand-nor-thrusters",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: -1.0\n    demand: {surge: 0.5}\n",
            "segments[0].duration",
            re.escape("Input should be greater than 0 (got -1.0)"),
            at="duration",
        ),
        id="negative-duration",
    ),
    pytest.param(
        Bad(
            "segments:\n  - {duration: 1.0, demand: {}}\n  - {duration: 0, demand: {}}\n",
            "segments[1].duration",
            re.escape("Input should be greater than 0 (got 0)"),
            at="duration: 0,",
        ),
        id="zero-duration-second-segment",
    ),
    pytest.param(
        Bad(
            "segments:\n  - {duration: true, demand: {}}\n",
            "segments[0].duration",
            re.escape("expected a number, not a boolean (got True)"),
            at="duration: true",
        ),
        id="duration-boolean",
    ),
    pytest.param(
        Bad(
            "description: nothing to do\nsegments: []\n",
            "segments",
            re.escape("List should have at least 1 item after validation, not 0 (got [])"),
            at="segments",
        ),
        id="empty-segments",
    ),
    pytest.param(
        Bad("description: no segments key\n", "segments", "required key is missing", line=1),
        id="missing-segments",
    ),
    pytest.param(
        Bad(
            "segments: {duration: 1.0}\n",
            "segments",
            re.escape("Input should be a valid list"),
            at="segments",
        ),
        id="segments-not-a-list",
    ),
    pytest.param(
        Bad("segments:\n  - 5\n", "segments[0]", "expected a mapping, got 5", at="- 5"),
        id="segment-not-a-mapping",
    ),
    pytest.param(
        Bad(
            "segments:\n  - {duration: 1.0, demand: {}, colour: red}\n",
            "segments[0].colour",
            re.escape("unknown key; valid keys here are: demand, duration, thrusters"),
            at="colour",
        ),
        id="unknown-segment-key",
    ),
    pytest.param(
        Bad(
            "title: x\nsegments:\n  - {duration: 1.0, demand: {}}\n",
            "title",
            re.escape("unknown key; valid keys here are: description, duration, segments"),
            at="title",
        ),
        id="unknown-top-level-key",
    ),
    pytest.param(
        Bad(
            "duration: -5\nsegments:\n  - {duration: 1.0, demand: {}}\n",
            "duration",
            re.escape("Input should be greater than 0 (got -5)"),
            at="duration: -5",
        ),
        id="negative-profile-duration",
    ),
    pytest.param(
        Bad(
            seg("    demand: 0.5\n"),
            "segments[0].demand",
            "expected a mapping, got 0.5",
            at="demand",
        ),
        id="demand-a-number",
    ),
    pytest.param(
        Bad(
            "- duration: 1.0\n  demand: {surge: 0.5}\n",
            None,
            re.escape("expected a mapping with 'segments' at the top level"),
            line=1,
        ),
        id="not-a-mapping",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: 1.0\n    demand: {surge: 0.5\n",
            None,
            re.escape(
                "invalid YAML: while parsing a flow mapping, expected ',' or '}', "
                "but got '<stream end>'"
            ),
            at="surge",
        ),
        id="invalid-yaml",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: 1.0\n    demand: {surge: 'half}\n",
            None,
            re.escape(
                "invalid YAML: while scanning a quoted scalar, found unexpected end of stream"
            ),
            at="surge",
        ),
        id="unterminated-quote",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: 1.0\n    demand: {surge: 0.5}  # \x1b[0m\n",
            None,
            re.escape("invalid YAML: control character '\\x1b' is not allowed"),
            at="surge",
        ),
        id="control-character",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: 1.0: 2\n    demand: {}\n",
            None,
            re.escape("invalid YAML: mapping values are not allowed here"),
            at="duration",
        ),
        id="invalid-yaml-colon",
    ),
    pytest.param(
        Bad(
            "segments:\n  - duration: 1.0\n    duration: 2.0\n    demand: {}\n",
            "segments[0].duration",
            "duplicate key",
            at="duration: 2.0",
        ),
        id="duplicate-key",
    ),
    pytest.param(Bad("", None, re.escape("the file is empty (no YAML content)")), id="empty-file"),
    pytest.param(
        Bad("# todo\n", None, re.escape("the file is empty (no YAML content)")),
        id="comments-only-file",
    ),
]


@pytest.mark.parametrize("case", CASES)
def test_bad_profile(tmp_path: Path, case: Bad) -> None:
    path = write(tmp_path, case.text)
    with pytest.raises(SpecError, match=pattern(path, case)) as err:
        load_profile(path)
    assert "\n" not in str(err.value)
    assert err.value.path == path
    assert err.value.key == case.key
    assert err.value.line == case.expected_line()


@pytest.mark.parametrize(
    ("body", "bound"),
    [
        pytest.param("    demand: {surge: 1.5}\n", "less than or equal to 1 (got 1.5)", id="high"),
        pytest.param(
            "    demand: {yaw: -1.01}\n", "greater than or equal to -1 (got -1.01)", id="low"
        ),
        pytest.param("    thrusters: {t1: 2}\n", "less than or equal to 1 (got 2)", id="thruster"),
    ],
)
def test_out_of_range_reports_line_and_bound(tmp_path: Path, body: str, bound: str) -> None:
    """Out-of-range values on any axis: the line, the segment and the bound."""
    text = seg(body)
    path = write(tmp_path, text)
    with pytest.raises(SpecError, match=re.escape(bound) + "$") as err:
        load_profile(path)
    assert err.value.line == 4
    assert err.value.key.startswith("segments[0].")


def test_ramp_with_three_numbers_reports_line_and_input(tmp_path: Path) -> None:
    """A 3-number ramp: the line, the axis and the input shown."""
    path = write(tmp_path, seg("    demand: {surge: [0, 0.5, 1]}\n"))
    with pytest.raises(SpecError, match=re.escape("(got [0, 0.5, 1])") + "$") as err:
        load_profile(path)
    assert err.value.line == 4
    assert err.value.key.startswith("segments[0].demand.surge")


def test_unknown_thruster_name(tmp_path: Path) -> None:
    text = (
        "segments:\n"
        "  - duration: 1.0\n"
        "    thrusters: {t1: 0.2}\n"
        "  - duration: 1.0\n"
        "    thrusters: {t2: 0.1, t9: 0.2}\n"
    )
    path = write(tmp_path, text)
    profile = load_profile(path)  # a valid file; the name is checked against a vehicle
    message = "no thruster 't9' on this vehicle; thrusters are: t1, t2, t3"
    expected = "^" + re.escape(f"{path}:5: segments[1].thrusters.t9: {message}") + "$"
    with pytest.raises(SpecError, match=expected) as err:
        profile.check_thrusters(NAMES)
    assert err.value.line == 5
    assert err.value.key == "segments[1].thrusters.t9"
    with pytest.raises(SpecError, match=re.escape(message)):
        profile.sample(np.array([0.0, 1.5]), NAMES)


def test_missing_profile_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(SpecError, match="^" + re.escape(f"{path}: file not found") + "$"):
        load_profile(path)


# --- sampling good profiles ---------------------------------------------------------------------


def profile(tmp_path: Path, text: str, name: str = "p.yaml") -> LoadedProfile:
    return load_profile(write(tmp_path, text, name))


def surge(demand: np.ndarray) -> np.ndarray:
    return demand[:, AXES.index("surge")]


def test_ramp_is_linear_over_the_segment(tmp_path: Path) -> None:
    prof = profile(tmp_path, "segments:\n  - {duration: 10.0, demand: {surge: [0, 1]}}\n")
    times = np.array([0.0, 2.5, 5.0, 9.0])
    demand, direct = prof.sample(times, NAMES)
    np.testing.assert_allclose(surge(demand), [0.0, 0.25, 0.5, 0.9], rtol=0, atol=1e-12)
    assert demand.shape == (4, 6)
    assert direct.shape == (4, 3)
    assert not direct.any()
    others = np.delete(demand, AXES.index("surge"), axis=1)
    assert not others.any()


def test_constant_and_downward_ramp(tmp_path: Path) -> None:
    prof = profile(
        tmp_path,
        "segments:\n  - {duration: 4.0, demand: {yaw: -0.3, heave: [0.8, -0.8]}}\n",
    )
    demand, _ = prof.sample(np.array([0.0, 1.0, 2.0, 3.0]), NAMES)
    np.testing.assert_allclose(demand[:, AXES.index("yaw")], -0.3)
    np.testing.assert_allclose(demand[:, AXES.index("heave")], [0.8, 0.4, 0.0, -0.4], atol=1e-12)


def test_boundary_belongs_to_the_later_segment(tmp_path: Path) -> None:
    prof = profile(
        tmp_path,
        "segments:\n"
        "  - {duration: 1.0, demand: {surge: 0.2}}\n"
        "  - {duration: 1.0, demand: {surge: [0.7, 0.9]}}\n",
    )
    demand, _ = prof.sample(np.array([0.999, 1.0, 1.001]), NAMES)
    np.testing.assert_allclose(surge(demand), [0.2, 0.7, 0.7002], atol=1e-12)


def test_boundaries_on_a_float_grid(tmp_path: Path) -> None:
    """0.1 + 0.2 != 0.3 in floats: a grid time 0.3 must still start the third segment."""
    prof = profile(
        tmp_path,
        "segments:\n"
        "  - {duration: 0.1, demand: {surge: 0.1}}\n"
        "  - {duration: 0.2, demand: {surge: 0.2}}\n"
        "  - {duration: 0.3, demand: {surge: 0.3}}\n",
    )
    times = np.arange(61) * 0.01
    demand, _ = prof.sample(times, NAMES)
    values = surge(demand)
    assert values[9] == 0.1 and values[10] == 0.2  # t = 0.09, 0.10
    assert values[29] == 0.2 and values[30] == 0.3  # t = 0.29, 0.30
    assert values[59] == 0.3 and values[60] == 0.0  # t = 0.59, 0.60 (after the end)


def test_after_the_last_segment_commands_are_zero(tmp_path: Path) -> None:
    prof = profile(
        tmp_path,
        "segments:\n"
        "  - {duration: 1.0, demand: {surge: 0.5, yaw: 0.2}}\n"
        "  - {duration: 1.0, thrusters: {t2: -0.4}}\n",
    )
    demand, direct = prof.sample(np.array([0.5, 1.5, 2.0, 2.5, 100.0]), NAMES)
    np.testing.assert_array_equal(direct[:, 1], [0.0, -0.4, 0.0, 0.0, 0.0])
    assert surge(demand)[0] == 0.5
    assert not demand[1:].any()
    assert not direct[2:].any()


def test_thruster_segment_sets_named_thrusters_only(tmp_path: Path) -> None:
    prof = profile(tmp_path, "segments:\n  - {duration: 2.0, thrusters: {t3: [0, 1], t1: 0.3}}\n")
    demand, direct = prof.sample(np.array([0.0, 1.0]), NAMES)
    np.testing.assert_allclose(direct, [[0.3, 0.0, 0.0], [0.3, 0.0, 0.5]], atol=1e-12)
    assert not demand.any()


def test_duration_defaults_to_the_sum_of_segments(tmp_path: Path) -> None:
    prof = profile(
        tmp_path,
        "segments:\n"
        "  - {duration: 2.5, demand: {}}\n"
        "  - {duration: 10.0, demand: {sway: 0.1}}\n"
        "  - {duration: 0.25, thrusters: {t1: 0.1}}\n",
        name="three_parts.yaml",
    )
    assert prof.duration == pytest.approx(12.75)
    assert prof.name == "three_parts"


def test_explicit_duration_wins(tmp_path: Path) -> None:
    prof = profile(tmp_path, "duration: 3.0\nsegments:\n  - {duration: 10.0, demand: {}}\n")
    assert prof.duration == 3.0


def test_bundled_profiles_all_load() -> None:
    folder = Path(__file__).resolve().parents[2] / "vehicles" / "bluerov2" / "profiles"
    names = sorted(p.stem for p in folder.glob("*.yaml"))
    assert {"forward", "yaw", "composite"} <= set(names)
    for path in folder.glob("*.yaml"):
        prof = load_profile(path)
        assert prof.duration > 0
        prof.check_thrusters(["t1", "t2", "t3", "t4", "t5", "t6"])
