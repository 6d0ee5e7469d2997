"""The wire-format parser is total: any input is a valid command or a ProtocolError.

Hypothesis feeds it arbitrary bytes, arbitrary nested JSON-ish values (deep, huge integers,
NaN and infinities, lone surrogates) and truncated, oversized and arbitrarily split
streams; the examples that once broke it (a frame nested 2000 deep, a 400-digit integer)
are pinned below with the messages they now get.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from urblc.errors import ProtocolError
from urblc.link.protocol import (
    COMMAND_KINDS,
    MAX_DEPTH,
    MAX_FRAME,
    MAX_JOY,
    MAX_NUMBER,
    SEQ_BOUND,
    Command,
    FrameReader,
    decode_frame,
    parse_command,
)
from urblc.link.sources import MAX_NAME, check_hello

N = 6  # thrusters of the test vehicle
BUDGET = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# --- strategies -------------------------------------------------------------------------------

scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.integers(min_value=-(10**450), max_value=10**450)  # beyond any double
    | st.floats()  # NaN and infinities included
    | st.floats(min_value=-1.0, max_value=1.0)
    | st.text(max_size=20)  # lone surrogates included
    | st.sampled_from(COMMAND_KINDS)
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=8) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=16,
)
huge = st.integers(min_value=-(10**450), max_value=10**450)
items = st.floats(min_value=-1.0, max_value=1.0) | st.integers(-1, 1) | huge | st.floats() | scalars
numbers = (
    st.lists(st.floats(min_value=-1.0, max_value=1.0), min_size=N, max_size=N)
    | st.lists(items, min_size=N, max_size=N)
    | st.lists(items, max_size=MAX_JOY + 2)
    | values
)
KEY = {"thrusters": "u", "demand": "demand", "joy": "axes"}


@st.composite
def command_like(draw) -> dict[str, Any]:
    """Dicts shaped like command frames, with any values in the places that matter."""
    known = draw(st.integers(0, 9)) > 0  # mostly a known kind, so that its checks run
    kind = draw(st.sampled_from(COMMAND_KINDS)) if known else draw(values)
    frame: dict[str, Any] = {"cmd": kind}
    for key in KEY.values():
        if (known and key == KEY[kind]) or draw(st.integers(0, 3)) == 0:
            frame[key] = draw(numbers)
    if draw(st.booleans()):
        frame["buttons"] = draw(st.lists(st.integers(0, 1) | huge, max_size=MAX_JOY + 2) | values)
    if draw(st.booleans()):
        frame["seq"] = draw(st.integers() | st.integers(-(2**70), 2**70) | huge | values)
    if draw(st.booleans()):
        frame[draw(st.text(max_size=5))] = draw(values)
    return frame


def nested(depth: int, leaf: str = "0") -> str:
    """Arrays and objects nested ``depth`` deep, alternately."""
    opening = "".join("[" if k % 2 == 0 else '{"a":' for k in range(depth))
    closing = "".join("]" if k % 2 == 0 else "}" for k in reversed(range(depth)))
    return opening + leaf + closing


def dumps(value: Any) -> bytes:
    """JSON text as a sloppy peer might write it: NaN/Infinity allowed, any unicode."""
    return json.dumps(value, allow_nan=True).encode("utf-8", "surrogatepass")


# --- what a valid outcome is ------------------------------------------------------------------


def check_command(cmd: Command) -> None:
    assert cmd.kind in COMMAND_KINDS
    assert all(type(v) is float and math.isfinite(v) and abs(v) <= 1.0 for v in cmd.values)
    if cmd.kind in ("thrusters", "demand"):
        assert len(cmd.values) == N and cmd.buttons == ()
    else:
        assert len(cmd.values) <= MAX_JOY and len(cmd.buttons) <= MAX_JOY
        assert all(type(b) is int for b in cmd.buttons)
    assert cmd.seq is None or (type(cmd.seq) is int and -SEQ_BOUND <= cmd.seq < SEQ_BOUND)


def outcome(frame: dict[str, Any]) -> Command | ProtocolError:
    """parse_command must return a valid command or raise ProtocolError, nothing else."""
    try:
        cmd = parse_command(frame, N)
    except ProtocolError as err:
        return err
    check_command(cmd)
    return cmd


def hello_outcome(frame: dict[str, Any]) -> None:
    try:
        name = check_hello(frame)
    except ProtocolError:
        return
    assert isinstance(name, str) and name.isprintable() and 0 < len(name) <= MAX_NAME


def decoded(line: bytes) -> dict[str, Any] | ProtocolError:
    """decode_frame, then (for a dict) both checks a frame can meet."""
    item = decode_frame(line, 17)
    if isinstance(item, ProtocolError):
        assert item.offset == 17 and str(item).startswith("byte 17: ")
        return item
    assert isinstance(item, dict)
    outcome(item)
    hello_outcome(item)
    return item


# --- properties -------------------------------------------------------------------------------


@BUDGET
@given(st.binary(max_size=2 * MAX_FRAME))
def test_any_bytes_decode_to_a_frame_or_a_protocol_error(data):
    decoded(data)


@BUDGET
@given(values)
def test_any_json_value_on_the_wire_is_a_frame_or_a_protocol_error(value):
    decoded(dumps(value))


@BUDGET
@given(command_like())
def test_any_command_shaped_frame_is_a_valid_command_or_a_protocol_error(frame):
    direct = outcome(frame)  # as a dict, even with values the wire cannot carry
    hello_outcome(frame)
    try:
        wire = dumps(frame)
    except ValueError:  # an integer too long to print (Python's digit limit)
        return
    item = decoded(wire)
    if isinstance(direct, Command) and isinstance(item, dict):
        assert outcome(item) == direct  # the wire changes nothing of a valid command


@BUDGET
@given(st.integers(min_value=1, max_value=3000), st.sampled_from(["0", '"x"', "[]", "NaN"]))
def test_any_nesting_is_decoded_or_rejected_without_recursing(depth, leaf):
    text = '{"cmd": "joy", "axes": ' + nested(depth, leaf) + "}"
    item = decoded(text.encode())
    if depth + 1 > MAX_DEPTH:
        assert isinstance(item, ProtocolError)
        assert f"nests arrays or objects deeper than {MAX_DEPTH}" in str(item)


@BUDGET
@given(
    st.lists(st.binary(max_size=200) | scalars.map(dumps) | values.map(dumps), max_size=5),
    st.data(),
)
def test_a_stream_split_anywhere_gives_the_same_frames_and_recovers(pieces, data):
    """Truncated, oversized and garbage frames, cut into random chunks: the items come out
    the same as in one piece, each a frame or a ProtocolError with an offset inside the
    stream, and a good frame after them still arrives."""
    oversized = data.draw(st.booleans())
    if oversized:
        pieces.append(b'{"cmd": "joy", "axes": [' + b"0," * MAX_FRAME + b"0]}")
    stream = b"\n".join(pieces)
    if data.draw(st.booleans()):  # cut short: a truncated frame
        stream = stream[: data.draw(st.integers(0, len(stream)))]
    good = b'{"cmd": "thrusters", "u": [0.5, 0, 0, 0, 0, -0.5], "seq": 9}\n'
    stream += b"\n" + good
    whole = FrameReader().feed(stream)
    reader = FrameReader()
    split: list[dict[str, Any] | ProtocolError] = []
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=8)))
    for start, end in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        split += reader.feed(stream[start:end])
    assert [repr(item) for item in split] == [repr(item) for item in whole]
    assert reader.pending == 0
    for item in whole:
        if isinstance(item, ProtocolError):
            assert item.offset is not None and 0 <= item.offset < len(stream)
        else:
            outcome(item)
    assert whole[-1] == json.loads(good)
    assert parse_command(whole[-1], N) == Command(
        "thrusters", (0.5, 0.0, 0.0, 0.0, 0.0, -0.5), seq=9
    )


# --- the examples that used to kill the link thread, and their messages ----------------------

U = '{"cmd": "thrusters", "u": [%s, 0, 0, 0, 0, 0]}'


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        pytest.param(
            b"[" * 2000 + b"]" * 2000,
            f"byte 17: frame nests arrays or objects deeper than {MAX_DEPTH}",
            id="2000-deep",
        ),
        pytest.param(
            nested(MAX_DEPTH + 1).encode(),
            f"byte 17: frame nests arrays or objects deeper than {MAX_DEPTH}",
            id="one-too-deep",
        ),
        pytest.param(
            (U % ("9" * 400)).encode(),
            f"byte 17: frame has a bad number: number of 400 characters (at most {MAX_NUMBER})",
            id="400-digit-int",
        ),
        pytest.param(
            (U % ("0." + "1" * 5000)).encode(),
            f"byte 17: frame has a bad number: number of 5002 characters (at most {MAX_NUMBER})",
            id="5000-digit-float",
        ),
        pytest.param(
            (U % "1e400").encode(),
            "byte 17: frame has a bad number: number 1e400 is out of range",
            id="float-overflow",
        ),
        pytest.param(
            (U % "NaN").encode(),
            "byte 17: frame has a bad number: NaN is not allowed (no NaN or infinity)",
            id="nan",
        ),
        pytest.param(
            (U % "-Infinity").encode(),
            "byte 17: frame has a bad number: -Infinity is not allowed (no NaN or infinity)",
            id="minus-infinity",
        ),
        pytest.param(b"\xc3\x28{}", "byte 17: frame is not UTF-8", id="not-utf8"),
        pytest.param(
            b"\xef\xbb\xbf{}", "byte 17: frame is not JSON (Expecting value at column 1)", id="bom"
        ),
    ],
)
def test_frames_that_once_raised_are_rejected_with_their_offset(raw, message):
    item = decode_frame(raw, 17)
    assert isinstance(item, ProtocolError)
    assert str(item) == message and item.offset == 17


def test_depth_is_counted_outside_strings_only():
    deep_text = '"' + "[{" * 100 + '\\"' + "}]" * 100 + '"'
    frame = decode_frame(f'{{"cmd": "joy", "name": {deep_text}, "axes": [0.5]}}'.encode())
    assert isinstance(frame, dict) and frame["name"].startswith("[{[{")
    assert parse_command(frame, N) == Command("joy", (0.5,))
    at_limit = decode_frame(('{"cmd": "joy", "axes": ' + nested(MAX_DEPTH - 1) + "}").encode())
    assert isinstance(at_limit, dict)


def test_longest_numbers_allowed_still_parse():
    double = "-2.2250738585072014e-308"  # the longest repr a double needs (24 characters)
    frame = decode_frame((U % double).encode())
    assert isinstance(frame, dict) and frame["u"][0] == float(double)
    seq = "-" + "9" * (MAX_NUMBER - 1)
    assert isinstance(decode_frame(f'{{"seq": {seq}}}'.encode()), dict)


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        pytest.param(
            {"cmd": "thrusters", "u": [10**400, 0, 0, 0, 0, 0]},
            f"'u' must hold finite numbers, got {str(10**400)[:57]}...",
            id="huge-int-value",
        ),
        pytest.param(
            {"cmd": "demand", "demand": [0, 0, 0, 0, 0, float("inf")]},
            "'demand' must hold finite numbers, got inf",
            id="inf-value",
        ),
        pytest.param(
            {"cmd": "demand", "demand": [0] * 6, "seq": 2**63},
            "'seq' must fit in 64 bits (-2**63 to 2**63 - 1)",
            id="seq-too-big",
        ),
        pytest.param(
            {"cmd": "x" * 500},
            "unknown command 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...; "
            "commands are: thrusters, demand, joy",
            id="long-unknown-command",
        ),
        pytest.param(
            {"cmd": ["thrusters"]},
            "unknown command ['thrusters']; commands are: thrusters, demand, joy",
            id="unhashable-command",
        ),
    ],
)
def test_parse_command_rejects_values_the_wire_cannot_carry(frame, message):
    with pytest.raises(ProtocolError) as caught:
        parse_command(frame, N)
    assert str(caught.value) == message


def test_seq_at_the_64_bit_bounds_is_accepted():
    for seq in (-(2**63), 2**63 - 1):
        assert parse_command({"cmd": "demand", "demand": [0] * 6, "seq": seq}, N).seq == seq


@pytest.mark.parametrize(
    ("name", "shown"),
    [
        ("pilot", "pilot"),
        ("\x1b[2Jevil\n", "\\x1b[2Jevil\\n"),
        ("\ud800x", "\\ud800x"),
        ("n" * 100, "n" * (MAX_NAME - 3) + "..."),
        ("", "unnamed"),
        (7, "unnamed"),
    ],
)
def test_a_controllers_name_is_kept_printable_and_short(name, shown):
    assert check_hello({"urblc": 1, "hello": "controller", "name": name}) == shown


@pytest.mark.parametrize(
    "text",
    [
        '"' + '\\"' * 2040,  # one string that never ends, full of escaped quotes
        '"\\' * 2040,
        '["' * 2040,
        '{"a": "' + "x" * 4000 + '"}',
        '"' * 4090,
    ],
    ids=["escaped-quotes", "quote-backslash", "bracket-quote", "long-string", "quotes"],
)
def test_checking_a_frame_is_linear_in_its_length(text):
    """The depth scan once retried each escaped quote to the end: 25 ms for 2.7 KB, quadratic
    (the link thread holds the GIL meanwhile). Now well under a millisecond per 4 KB frame."""
    raw = text.encode()
    assert len(raw) < MAX_FRAME
    best = math.inf
    for _ in range(5):  # the best of five: robust to a loaded machine
        start = time.perf_counter()
        decode_frame(raw)
        best = min(best, time.perf_counter() - start)
    assert best < 0.01
