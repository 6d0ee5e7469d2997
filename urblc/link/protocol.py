"""The urblc control-link wire protocol, version 1 (stdlib only: the ROS bridge shares it).

Besides the standard library it imports only ``urblc.errors.ProtocolError``, and that only
as ``urblc.link.protocol``: the ROS bridge (``ros_bridge.py``, in this folder) runs as a
script under a python without urblc and imports this file as the plain module ``protocol``.

Transport: TCP, loopback by default. Framing: one UTF-8 JSON object per line, ended by
``\\n``, at most ``MAX_FRAME`` bytes including the newline, nested at most ``MAX_DEPTH``
deep, numbers of at most ``MAX_NUMBER`` characters and finite. Whatever the bytes, the
parser gives a frame or a ``ProtocolError`` (``decode_frame``); it never raises anything
else. Each side first sends a hello:

    {"urblc": 1, "hello": "simulator", "vehicle": "bluerov2", "thrusters": ["t1", ...],
     "control_period": 0.02}
    {"urblc": 1, "hello": "controller", "name": "ros_bridge"}

Controller -> simulator, whenever it likes (the simulator samples the latest once per
control period):

    {"cmd": "thrusters", "u": [u1, ..., un]}        per-thruster commands in [-1, 1]
    {"cmd": "demand", "demand": [surge, sway, heave, roll, pitch, yaw]}   each in [-1, 1]
    {"cmd": "joy", "axes": [...], "buttons": [...]}  raw sensor_msgs/Joy, mapped by the
                                                     vehicle's joystick section
    optional in each: "seq": an integer the state frames echo back

Simulator -> controller, once per control period:

    {"state": t, "position": [x, y, z], "orientation": [qx, qy, qz, qw],
     "linear": [u, v, w], "angular": [p, q, r], "thrust": [F1, ..., Fn], "seq": s}

position/orientation: the body in the world (ENU); linear/angular: body-frame (FLU)
twist; thrust [N]; seq: the last command applied (null before any). docs/protocol.md
describes time-outs and what happens on disconnect.

Also here: the original URBL library's ``modelica_bridge`` wire format (one short TCP
exchange per sample, ASCII comma-separated values), so that a ROS setup built for the
paper's Modelica model can drive urblc unchanged.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any

if __package__:  # urblc.link.protocol: a ProtocolError is a UrblcError, which the CLI reports
    from urblc.errors import ProtocolError
else:  # `protocol` beside the ROS bridge run as a script: no urblc, and no need of its errors

    class ProtocolError(Exception):  # type: ignore[no-redef]
        """``urblc.errors.ProtocolError`` without urblc: the same message and ``offset``."""

        def __init__(self, message: str, offset: int | None = None) -> None:
            self.offset = offset
            super().__init__(message if offset is None else f"byte {offset}: {message}")


VERSION = 1
MAX_FRAME = 4096  # bytes, newline included
MAX_DEPTH = 16  # nesting of arrays and objects in a frame (valid frames need 2)
MAX_NUMBER = 40  # characters of one number (a double's shortest repr needs at most 24)
SEQ_BOUND = 2**63  # 'seq' must lie in [-2**63, 2**63 - 1]
COMMAND_KINDS = ("thrusters", "demand", "joy")
MAX_JOY = 64  # axes or buttons in a joy frame


def encode(frame: dict[str, Any]) -> bytes:
    """One frame on the wire; refuses frames that would exceed ``MAX_FRAME``."""
    data = json.dumps(frame, separators=(",", ":"), allow_nan=False).encode("utf-8") + b"\n"
    if len(data) > MAX_FRAME:
        raise ProtocolError(f"frame of {len(data)} bytes exceeds the {MAX_FRAME}-byte limit")
    return data


def hello_simulator(vehicle: str, thrusters: list[str], control_period: float) -> dict[str, Any]:
    """The simulator's first frame."""
    return {
        "urblc": VERSION,
        "hello": "simulator",
        "vehicle": vehicle,
        "thrusters": thrusters,
        "control_period": control_period,
    }


def hello_controller(name: str) -> dict[str, Any]:
    """A controller's first frame."""
    return {"urblc": VERSION, "hello": "controller", "name": name}


class FrameReader:
    """Splits a byte stream into frames; bad frames become ``ProtocolError`` items.

    ``feed`` returns, in order, each complete frame as a dict or, for a frame that cannot
    be used, the ``ProtocolError`` saying why (with its byte offset in the stream). An
    oversized frame is skipped up to its newline. The stream stays usable either way.
    """

    def __init__(self, limit: int = MAX_FRAME) -> None:
        self.limit = limit
        self._buffer = bytearray()
        self._offset = 0  # stream offset of the buffer's first byte
        self._skipping = False

    def feed(self, data: bytes) -> list[dict[str, Any] | ProtocolError]:
        """Add bytes; return what became complete."""
        out: list[dict[str, Any] | ProtocolError] = []
        self._buffer += data
        while True:
            end = self._buffer.find(b"\n")
            if end < 0:
                if len(self._buffer) >= self.limit and not self._skipping:
                    out.append(
                        ProtocolError(
                            f"frame longer than {self.limit} bytes; skipped to its end",
                            self._offset,
                        )
                    )
                    self._skipping = True
                if self._skipping:  # drop what we hold of the oversized frame
                    self._offset += len(self._buffer)
                    self._buffer.clear()
                return out
            line = bytes(self._buffer[:end])
            start = self._offset
            del self._buffer[: end + 1]
            self._offset += end + 1
            if self._skipping:
                self._skipping = False
                continue
            if len(line) + 1 > self.limit:
                out.append(
                    ProtocolError(
                        f"frame longer than {self.limit} bytes; skipped to its end", start
                    )
                )
                continue
            if not line.strip():
                continue
            out.append(decode_frame(line, start))

    @property
    def pending(self) -> int:
        """Bytes of an unfinished frame held (a truncated frame at disconnect)."""
        return 0 if self._skipping else len(self._buffer)


def _show(value: Any, width: int = 60) -> str:
    """``repr(value)`` cut to ``width`` characters, for one-line messages."""
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def _number(text: str) -> str:
    if len(text) > MAX_NUMBER:
        raise ProtocolError(f"number of {len(text)} characters (at most {MAX_NUMBER})")
    return text


def _int(text: str) -> int:
    return int(_number(text))


def _float(text: str) -> float:
    value = float(_number(text))
    if not math.isfinite(value):
        raise ProtocolError(f"number {text} is out of range")
    return value


def _constant(text: str) -> float:
    raise ProtocolError(f"{text} is not allowed (no NaN or infinity)")


# Strict JSON: numbers bounded in length, no NaN/Infinity (the decoder's hooks see the text).
_DECODER = json.JSONDecoder(parse_int=_int, parse_float=_float, parse_constant=_constant)
# Left to right: a whole string (escapes included), a quote opening a string that never
# ends (the rest is inside it), or a bracket. Linear in the frame's length.
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|["\[\]{}]', re.DOTALL)


def _nesting(text: str) -> int:
    """How deep arrays and objects nest in ``text`` (brackets inside strings not counted)."""
    depth = deepest = 0
    for match in _TOKEN.finditer(text):
        token = match.group()
        if token[0] == '"':
            if len(token) == 1:  # an unterminated string: the decoder stops there too
                break
        elif token in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_DEPTH:  # no need to look further
                    break
        else:
            depth -= 1
    return deepest


def decode_frame(line: bytes, offset: int = 0) -> dict[str, Any] | ProtocolError:
    """One frame (without its newline) as a dict, or the ``ProtocolError`` saying why not.

    Total: whatever the bytes, the answer is one or the other. The nesting depth is
    bounded before the JSON decoder sees the frame (``MAX_DEPTH``), numbers are bounded in
    length (``MAX_NUMBER``) and must be finite, and any failure of the decoder itself
    (recursion, memory) rejects the frame rather than raising.
    """
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError:
        return ProtocolError("frame is not UTF-8", offset)
    if _nesting(text) > MAX_DEPTH:
        return ProtocolError(f"frame nests arrays or objects deeper than {MAX_DEPTH}", offset)
    try:
        frame = _DECODER.decode(text)
    except json.JSONDecodeError as err:
        return ProtocolError(f"frame is not JSON ({err.msg} at column {err.colno})", offset)
    except ProtocolError as err:  # from the number hooks
        return ProtocolError(f"frame has a bad number: {err}", offset)
    except (RecursionError, ValueError, OverflowError, MemoryError) as err:
        return ProtocolError(f"frame cannot be decoded ({type(err).__name__})", offset)
    if not isinstance(frame, dict):
        return ProtocolError("frame is not a JSON object", offset)
    return frame


@dataclass(frozen=True)
class Command:
    """A validated command frame."""

    kind: str  # "thrusters" | "demand" | "joy"
    values: tuple[float, ...]  # u, demand, or joy axes
    buttons: tuple[int, ...] = ()
    seq: int | None = None


def _numbers(value: Any, key: str, count: int | None, bound: float) -> tuple[float, ...]:
    if not isinstance(value, list):
        raise ProtocolError(f"'{key}' must be a list of numbers")
    if count is not None and len(value) != count:
        raise ProtocolError(f"'{key}' must have {count} values, got {len(value)}")
    out = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise ProtocolError(f"'{key}' must hold finite numbers, got {_show(item)}")
        try:
            number = float(item)
        except OverflowError:  # an int beyond any double
            number = math.inf
        if not math.isfinite(number):
            raise ProtocolError(f"'{key}' must hold finite numbers, got {_show(item)}")
        if abs(number) > bound:
            raise ProtocolError(
                f"'{key}' values must be within [-{bound:g}, {bound:g}], got {_show(item)}"
            )
        out.append(number)
    return tuple(out)


def parse_command(frame: dict[str, Any], thrusters: int) -> Command:
    """Validate a controller's command frame for a vehicle with ``thrusters`` thrusters."""
    kind = frame.get("cmd")
    if not isinstance(kind, str) or kind not in COMMAND_KINDS:
        raise ProtocolError(
            f"unknown command {_show(kind)}; commands are: {', '.join(COMMAND_KINDS)}"
        )
    seq = frame.get("seq")
    if seq is not None and (isinstance(seq, bool) or not isinstance(seq, int)):
        raise ProtocolError(f"'seq' must be an integer, got {_show(seq)}")
    if seq is not None and not -SEQ_BOUND <= seq < SEQ_BOUND:
        raise ProtocolError("'seq' must fit in 64 bits (-2**63 to 2**63 - 1)")
    if kind == "thrusters":
        return Command(kind, _numbers(frame.get("u"), "u", thrusters, 1.0), seq=seq)
    if kind == "demand":
        return Command(kind, _numbers(frame.get("demand"), "demand", 6, 1.0), seq=seq)
    axes = _numbers(frame.get("axes"), "axes", None, 1.0)
    buttons = frame.get("buttons", [])
    if not isinstance(buttons, list) or not all(
        isinstance(b, int) and not isinstance(b, bool) for b in buttons
    ):
        raise ProtocolError("'buttons' must be a list of integers")
    if len(axes) > MAX_JOY or len(buttons) > MAX_JOY:
        raise ProtocolError(f"a joy frame has at most {MAX_JOY} axes and {MAX_JOY} buttons")
    return Command(kind, axes, tuple(buttons), seq)


def state_frame(
    t: float,
    position: list[float],
    orientation: list[float],
    linear: list[float],
    angular: list[float],
    thrust: list[float],
    seq: int | None,
) -> dict[str, Any]:
    """The simulator's per-period report (plain lists of floats)."""
    return {
        "state": round(t, 9),
        "position": position,
        "orientation": orientation,
        "linear": linear,
        "angular": angular,
        "thrust": thrust,
        "seq": seq,
    }


# --- the original library's modelica_bridge format ---------------------------------------

MODELICA_MAX = 1024  # bytes per message, both ways
MODELICA_REPLY_VALUES = 8  # the node always answers with 8 values


def modelica_feedback(values: list[float]) -> bytes:
    """``N,v1,...,vN`` and a NUL, sent in one ``send()`` (the node reads once, unterminated)."""
    text = ",".join([str(len(values)), *(f"{v:.6f}" for v in values)])
    data = text.encode("ascii") + b"\0"
    if len(data) > MODELICA_MAX:
        raise ProtocolError(f"modelica feedback of {len(data)} bytes exceeds {MODELICA_MAX}")
    return data


def parse_modelica_reply(data: bytes) -> tuple[float, ...]:
    """The node's ``%f,`` tokens (trailing comma, no newline) as floats."""
    try:
        text = data.split(b"\0", 1)[0].decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError("modelica reply is not ASCII") from None
    tokens = [tok for tok in text.strip().split(",") if tok.strip()]
    if not tokens:
        raise ProtocolError("empty modelica reply")
    try:
        values = tuple(float(tok) for tok in tokens)
    except ValueError:
        raise ProtocolError(f"modelica reply has a non-number: {text[:60]!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ProtocolError("modelica reply has a non-finite value")
    return values
