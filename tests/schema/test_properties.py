"""Property tests (issue #11): whatever the file, a loader loads it or raises one ``SpecError``.

Random mutations of the bundled BlueROV2 overlay (text edits with YAML's hostile pieces,
and values swapped deep in its tree) and random YAML documents go through the vehicle
loader, the profile loader and ``urblc build FILE -o OUT``. Nothing may escape but a
``SpecError`` whose message is one line naming the file; the command line exits 1 with one
line on stderr and writes nothing. Fixed example budgets keep the whole file under 20 s.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from urblc.cli import main
from urblc.errors import SpecError
from urblc.schema.profile import load_profile
from urblc.schema.vehicle import load_vehicle

REPO = Path(__file__).resolve().parents[2]
URDF_NAME = "bluerov2_ballasted.urdf"
BASE = (
    (REPO / "vehicles" / "bluerov2" / "vehicle.yaml")
    .read_text(encoding="utf-8")
    .replace(f"../../urdf/{URDF_NAME}", URDF_NAME)
)
BASE_DATA = yaml.safe_load(BASE)
PROFILE = (REPO / "vehicles" / "bluerov2" / "profiles" / "composite.yaml").read_text(
    encoding="utf-8"
)
PROFILE_DATA = yaml.safe_load(PROFILE)

SETTINGS = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# pieces of YAML that have broken loaders: structure, tags, anchors, numbers out of range
TOKENS = [
    ":", ": ", "-", "- ", "[", "]", "{", "}", ",", "?", "|", ">", "#", "%", "@", "`", "'", '"',
    "\n", "\t", " ", "  ", "\r\n", "\x00", "\x07", "\ufeff", "\u2028", "é",
    "&a ", "*a", "&a [*a]", "<<: *a", "<<: ", "!!int ", "!!float ", "!!bool ", "!!str ",
    "!!null ", "!!timestamp ", "!!binary ", "!!set ", "!!omap ", "!!python/object:os.system ",
    "!local ", "%YAML 1.1\n", "---\n", "...\n", "~", "null", "true", "yes", "off",
    ".nan", ".inf", "-.inf", "1e308", "1.0e+308", "-1.0e+308", "1e-300", "5e-324", "0",
    "-0.0", "0.5", "'0.5'", "1_000", "0x1F", "0o17", "1:30:00", "2001-13-45", "9" * 5000,
    "0x" + "f" * 200, "[" * 300, "{a: " * 300, "../x", "/dev/zero", "a/b", ".hidden",
]  # fmt: skip


@st.composite
def text_edit(draw: st.DrawFn, text: str) -> str:
    """``text`` with one to four insertions, deletions or replacements."""
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        piece = draw(st.sampled_from(TOKENS) | st.text(max_size=4))
        kind = draw(st.sampled_from(["insert", "replace", "delete"]))
        if kind == "insert":
            text = text[:at] + piece + text[at:]
        else:
            end = min(len(text), at + draw(st.integers(1, 12)))
            text = text[:at] + (piece if kind == "replace" else "") + text[end:]
    return text


def scalars() -> st.SearchStrategy[Any]:
    return st.one_of(
        st.none(),
        st.booleans(),
        st.integers(),
        st.integers(1, 4000).map(lambda digits: -int("9" * digits)),  # (5000 digits: TOKENS)
        st.floats(),
        st.sampled_from([1e308, -1e308, 1e-300, 5e-324, math.inf, -math.inf, math.nan, 0.0]),
        st.text(max_size=12),
        st.sampled_from(["0.5", "1e-6", "../x", "/dev/zero", "a/b", ".hidden", "t200", "frd"]),
    )


def values() -> st.SearchStrategy[Any]:
    return st.recursive(
        scalars(),
        lambda inner: (
            st.lists(inner, max_size=4)
            | st.dictionaries(
                st.text(max_size=8) | st.sampled_from(["density", "axis"]), inner, max_size=4
            )
        ),
        max_leaves=12,
    )


def paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of ``data`` (mappings and lists), the empty one first."""
    out = [prefix]
    if isinstance(data, dict):
        for key, value in data.items():
            out += paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out += paths(value, (*prefix, i))
    return out


BASE_PATHS = paths(BASE_DATA)
PROFILE_PATHS = paths(PROFILE_DATA)


@st.composite
def tree_edit(draw: st.DrawFn, data: Any, where: list[tuple]) -> str:
    """``data`` with one to three values swapped, deleted or added, dumped as YAML."""
    data = yaml.safe_load(yaml.safe_dump(data))  # a copy
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(where))
        holder, last = data, None
        try:
            for part in path[:-1]:
                holder = holder[part]
            last = path[-1] if path else None
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit took it away
        kind = draw(st.sampled_from(["swap", "delete", "add"]))
        if last is None:
            data = draw(values()) if kind == "swap" else data
            continue
        if not isinstance(holder, dict | list):
            continue
        if kind == "swap":
            try:
                holder[last] = draw(values())
            except (KeyError, IndexError, TypeError):
                continue
        elif kind == "delete":
            try:
                del holder[last]
            except (KeyError, IndexError, TypeError):
                continue
        elif isinstance(holder, dict):
            holder[draw(st.text(max_size=8))] = draw(values())
    style = draw(st.sampled_from([None, True, False]))
    return yaml.safe_dump(data, default_flow_style=style, allow_unicode=draw(st.booleans()))


def documents() -> st.SearchStrategy[str]:
    """Random YAML: dumped random data, or random text from YAML's pieces."""
    dumped = values().map(lambda v: yaml.safe_dump(v, default_flow_style=None))
    pieces = st.lists(st.sampled_from(TOKENS) | st.text(max_size=6), max_size=12).map("".join)
    return dumped | pieces


def vehicles() -> st.SearchStrategy[str]:
    return st.one_of(text_edit(BASE), tree_edit(BASE_DATA, BASE_PATHS), documents())


def profiles() -> st.SearchStrategy[str]:
    return st.one_of(text_edit(PROFILE), tree_edit(PROFILE_DATA, PROFILE_PATHS), documents())


@pytest.fixture(scope="module")
def place(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("hostile")
    (folder / URDF_NAME).write_text(
        (REPO / "urdf" / URDF_NAME).read_text(encoding="utf-8"), encoding="utf-8"
    )
    return folder


def write(path: Path, text: str) -> Path:
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    return path


def loads_or_refuses(loader, path: Path) -> None:
    try:
        loader(path)
    except SpecError as err:
        message = str(err)
        assert len(message.splitlines()) == 1 and "\r" not in message, message
        assert message.startswith(f"{path}:") or message.startswith(f"{path} "), message
        assert err.path == path


def test_the_bases_load(place: Path) -> None:
    load_vehicle(write(place / "vehicle.yaml", BASE))
    load_profile(write(place / "profile.yaml", PROFILE))


@SETTINGS
@given(text=vehicles())
def test_vehicle_loader_loads_or_raises_one_spec_error(place: Path, text: str) -> None:
    loads_or_refuses(load_vehicle, write(place / "vehicle.yaml", text))


@SETTINGS
@given(text=profiles())
def test_profile_loader_loads_or_raises_one_spec_error(place: Path, text: str) -> None:
    loads_or_refuses(load_profile, write(place / "profile.yaml", text))


def runner() -> CliRunner:
    """A runner that keeps stderr apart (click < 8.2 needs ``mix_stderr=False``)."""
    if "mix_stderr" in inspect.signature(CliRunner.__init__).parameters:
        return CliRunner(mix_stderr=False)  # pragma: no cover
    return CliRunner()


@settings(SETTINGS, max_examples=100)
@given(text=vehicles())
def test_build_exits_1_with_one_line_and_writes_nothing(place: Path, text: str) -> None:
    path = write(place / "cli.yaml", text)
    out = place / "out" / "built.urblc"
    out.parent.mkdir(exist_ok=True)
    for old in out.parent.iterdir():
        old.unlink()
    result = runner().invoke(main, ["build", str(path), "-o", str(out)])
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(
        result.exception
    )
    if result.exit_code == 0:
        assert out.exists()
        return
    lines = result.stderr.splitlines()
    assert result.exit_code == 1, result.stderr
    assert len(lines) == 1 and lines[0].startswith("urblc: error: "), result.stderr
    assert list(out.parent.iterdir()) == [], "a failed build leaves nothing behind"
