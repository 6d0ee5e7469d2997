"""Replay a recorded topic of a ROS bag as a command source (rosbags; no ROS needed).

Reads ROS 1 ``.bag`` files, ROS 2 bags (a folder with ``metadata.yaml``, sqlite3 or mcap
storage) and bare ROS 2 ``.db3`` / ``.mcap`` files through ``rosbags.highlevel.AnyReader``.
One topic drives the run:

- ``sensor_msgs/msg/Joy``: axes and buttons -> the vehicle's joystick mapping -> demand;
- ``mavros_msgs/msg/OverrideRCIn``: PWM channels -> the RC mapping -> demand (a ROS 2 bag
  without the type's definition is read with a bundled one, ``uint16[18] channels``);
- ``std_msgs/msg/Float64MultiArray``: one command u per thruster, in the vehicle's order,
  clipped to [−1, 1];
- ``mavros_msgs/msg/RCOut``: what ArduSub sent its motors (PWM per servo channel) -> one
  command per thruster through the overlay's ``ardusub`` map (``urblc.schema.ardusub``:
  u = ±(PWM − neutral) / span, clipped to [−1, 1]); no allocation, the log already is
  per motor. mavros_msgs is not among rosbags' stock types: a bag without the definition
  is read with a bundled one (``std_msgs/Header header``, ``uint16[] channels``).

A demand (Joy, OverrideRCIn) goes through ``vehicle.allocation.demand_to_command``, as a
profile's does.

Time base: bag time, the time each message was recorded (not its header stamp). Run time
t = 0 is the first message on the topic plus ``start``; each message holds until the next
(zero-order hold), and the command is sampled once per control period: the command of
period k is that of the last message at or before bag time first + start + k·period. The
run ends at ``end`` (default: the last message), then goes on for ``extend`` seconds
holding the command in force at ``end`` (the zero-order hold continued: a recording that
ends with the sticks centred then coasts with the thrusters off). The samples are found per
message (change points), so memory and time grow with the messages, not with the time
between them.

A Joy message the mapping cannot read (a mapped axis NaN or infinite, fewer axes or buttons
than the mapping reads) is rejected: the command before it holds (the thrusters are off
before the first readable one), and ``BagSource.summary`` counts the rejected in one line.
So is an RCOut message with fewer channels than the map reads or a mapped channel's PWM
outside the map's [min, max] (0, a disabled output, too).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import BagError, SimulationError
from urblc.runtime.commands import ChangePointSource, commands_for_demands
from urblc.runtime.joystick import JOY_FAULTS, JoystickMap
from urblc.runtime.simulate import control_periods

JOY = "sensor_msgs/msg/Joy"
RC = "mavros_msgs/msg/OverrideRCIn"
ARRAY = "std_msgs/msg/Float64MultiArray"
RCOUT = "mavros_msgs/msg/RCOut"
SUPPORTED_TYPES = (JOY, RC, ARRAY, RCOUT)

# mavros_msgs/msg/OverrideRCIn as ROS 2 (and Noetic) mavros define it; ROS 1 bags carry
# their own definition (older mavros: uint16[8] channels), which is used instead.
OVERRIDE_RC_IN = """\
uint16 CHAN_RELEASE=0
uint16 CHAN_NOCHANGE=65535
uint16[18] channels
"""

# mavros_msgs/msg/RCOut (ROS 1 and ROS 2 mavros alike): the servo outputs, PWM [µs] each
RC_OUT = """\
std_msgs/Header header
uint16[] channels
"""

_MAGIC = (
    (b"#ROSBAG V2.0\n", "a ROS 1 bag", ".bag"),
    (b"\x89MCAP", "an MCAP file", ".mcap"),
    (b"SQLite format 3\x00", "an SQLite database", ".db3"),
    (b"(\xb5/\xfd", "a zstd-compressed file", None),
)


def _found(path: Path) -> str:
    """What is at ``path``, for error messages."""
    if path.is_dir():
        names = sorted(p.name for p in path.iterdir())
        if not names:
            return "an empty folder"
        shown = ", ".join(names[:6]) + (", …" if len(names) > 6 else "")
        return f"a folder with: {shown}"
    try:
        with path.open("rb") as f:
            head = f.read(16)
        size = path.stat().st_size
    except OSError as err:
        return f"a file that cannot be read ({err.strerror or err})"
    if size == 0:
        return "an empty file"
    for magic, what, _ in _MAGIC:
        if head.startswith(magic):
            return what
    return f"a file of {size} bytes starting {head!r}"


def _kind(path: Path) -> str:
    if path.is_dir():
        return "ROS 2 bag"
    return {".bag": "ROS 1 bag", ".db3": "ROS 2 sqlite3 file", ".mcap": "ROS 2 mcap file"}.get(
        path.suffix, "bag"
    )


def _detail(err: BaseException) -> str:
    text = " ".join(str(err).split()).rstrip(".")
    return text or type(err).__name__


def _resolve(path: Path | str) -> Path:
    path = Path(path)
    if path.name == "metadata.yaml" and path.is_file():
        return path.parent  # a ROS 2 bag named by its metadata file
    if not path.exists():
        raise BagError(f"{path}: bag not found")
    if path.is_dir() and not (path / "metadata.yaml").exists():
        raise BagError(
            f"{path}: not a ROS 2 bag: a ROS 2 bag folder holds a metadata.yaml "
            f"(found {_found(path)})"
        )
    if path.is_file() and path.suffix not in (".bag", ".db3", ".mcap"):
        found = _found(path)
        hint = next((f"; name it *{ext}" for _, what, ext in _MAGIC if what == found and ext), "")
        if path.name.endswith((".db3.zstd", ".mcap.zstd")):
            hint = "; a compressed ROS 2 file is read through its bag folder (with metadata.yaml)"
        raise BagError(
            f"{path}: not a ROS bag: expected a ROS 1 .bag file, a ROS 2 bag folder (with "
            f"metadata.yaml) or a ROS 2 .db3 / .mcap file (found {found}{hint})"
        )
    if path.is_file():
        expected = next(what for _, what, ext in _MAGIC if ext == path.suffix)
        found = _found(path)
        other = next((ext for _, what, ext in _MAGIC if what == found and ext), None)
        if found != expected and other is not None:
            raise BagError(
                f"{path}: a {path.suffix} file should be {expected}, but this is {found}; "
                f"name it *{other}"
            )
    return path


def _typestore(ros1: bool) -> Any:
    """The stock message types of ROS 1 Noetic or ROS 2 Humble, plus OverrideRCIn and RCOut."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    for name, text in ((RC, OVERRIDE_RC_IN), (RCOUT, RC_OUT)):
        if name not in store.fielddefs:
            store.register(get_types_from_msg(text, name))
    return store


@contextmanager
def _open(path: Path) -> Iterator[Any]:
    """An open ``AnyReader``; every failure to open is one ``BagError`` line."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:  # pragma: no cover - a dependency of urblc
        raise BagError("reading bags needs the 'rosbags' package: pip install rosbags") from None
    ros1 = path.suffix == ".bag"
    reader = None
    try:
        reader = AnyReader([path], default_typestore=_typestore(ros1))
        reader.open()
    except Exception as err:  # rosbags raises many kinds (its own, struct, Unicode, ...)
        detail = _detail(err)
        found = _found(path)
        hint = ""
        if ros1 and "index" in detail.lower():
            hint = "; a recording that was cut short can be repaired with `rosbag reindex`"
        raise BagError(
            f"{path}: cannot read this {_kind(path)}: {detail} (found {found}); the bag may "
            f"be truncated or corrupted{hint}"
        ) from None
    try:
        yield reader
    finally:
        with suppress(Exception):  # closing what could be opened
            reader.close()


def _topics(reader: Any) -> list[tuple[str, str, int]]:
    out: dict[str, tuple[set[str], int]] = {}
    for conn in reader.connections:
        types, count = out.get(conn.topic, (set(), 0))
        out[conn.topic] = (types | {conn.msgtype}, count + conn.msgcount)
    return [(topic, " | ".join(sorted(types)), n) for topic, (types, n) in sorted(out.items())]


def bag_topics(path: Path | str) -> list[tuple[str, str, int]]:
    """Every topic in a bag: (topic, message type, message count), sorted by topic."""
    path = _resolve(path)
    with _open(path) as reader:
        return _topics(reader)


def _listing(topics: list[tuple[str, str, int]]) -> str:
    if not topics:
        return "the bag has no topics"
    return "; ".join(
        f"{topic} ({msgtype}, {n} message{'s' if n != 1 else ''})" for topic, msgtype, n in topics
    )


def _thrust_output(topic: tuple[str, str, int]) -> bool:
    """Whether a topic is a ``.../thrusters`` Float64MultiArray: urblc's thrust output.

    The thrust [N] that urblc's runs publish and record (``urblc.record.mcap``, the ROS 2
    node), not commands: never chosen unasked.
    """
    return topic[1] == ARRAY and topic[0].rsplit("/", 1)[-1] == "thrusters"


def _choose(path: Path, topics: list[tuple[str, str, int]], topic: str | None) -> str:
    supported = ", ".join(SUPPORTED_TYPES)
    if topic is None:
        candidates = [t for t in topics if t[1] in SUPPORTED_TYPES and not _thrust_output(t)]
        if len(candidates) == 1:
            return candidates[0][0]
        if not candidates:
            output = [t[0] for t in topics if _thrust_output(t)]
            note = (
                f" ({', '.join(output)}: thrust in N, as urblc's runs record it, not "
                "commands; give --topic to replay it anyway)"
                if output
                else ""
            )
            raise BagError(
                f"{path}: no topic of a type that can be replayed ({supported}); topics: "
                f"{_listing(topics)}{note}"
            )
        raise BagError(
            f"{path}: {len(candidates)} topics can be replayed, choose one: {_listing(candidates)}"
        )
    match = [t for t in topics if t[0] == topic]
    if not match:
        raise BagError(f"{path}: no topic '{topic}' in the bag; topics: {_listing(topics)}")
    msgtype = match[0][1]
    if msgtype not in SUPPORTED_TYPES:
        raise BagError(
            f"{path}: topic {topic} is of type {msgtype}, which cannot be replayed; "
            f"supported types: {supported}"
        )
    return topic


def _check_seconds(path: Path | str, name: str, value: Any, positive: bool = False) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (positive and value == 0):
        what = "a positive" if positive else "0 or a positive"
        raise BagError(f"{path}: {name} must be {what} number of seconds, got {value!r}")
    return float(value)


MAX_SPAN_NS = 2**62  # [ns] (146 years) the longest span of a topic's messages


@dataclass(frozen=True)
class Replay:
    """A topic's messages as commands on the control-period grid of a run (see ``replay``).

    ``starts``/``values``: the change points (``ChangePointSource``) of ``count`` periods.
    """

    times: np.ndarray  # [s] each message's bag time from the first message
    message_commands: np.ndarray  # (messages, n) the command in force from each message on
    demands: np.ndarray | None  # (messages, 6) the same as demands (Joy, RC)
    rejected: np.ndarray  # (messages,) bool: messages that could not be read
    summary: str | None  # one line on the rejected messages, if any
    duration: float  # [s] the run's length
    start: float
    end: float
    extend: float
    count: int  # control periods sampled (the run's, plus its end)
    starts: np.ndarray
    values: np.ndarray


def replay(
    vehicle: CompiledVehicle,
    msgtype: str,
    stamps: Sequence[int],
    payloads: Sequence[Any],
    *,
    period: float,
    start: float = 0.0,
    end: float | None = None,
    extend: float = 0.0,
    where: str = "<bag>",
    topic: str = "<topic>",
    motors: dict[str, Any] | None = None,
) -> Replay:
    """Turn a topic's messages into the commands of a run; anything unusable is a BagError.

    ``stamps``: bag times [ns]; ``payloads``: per message what ``BagSource`` reads (Joy:
    (axes, buttons); RC, RCOut: channels; Float64MultiArray: data). ``motors``: for RCOut,
    the ArduSub motor map (``ArduSubSpec.mapping``; default: the vehicle's, see
    ``ardusub_motors``). The command of control
    period k is that of the last message at or before bag time first + start + k·period
    (clamped to ``end``), found per message rather than per period: memory and time grow
    with the messages, not with the gaps between them. A Joy message the mapping cannot
    read (``JoystickMap.joy_faults``: NaN or infinite axes, too few axes or buttons) is
    rejected: the command before it holds (zero before the first good one), and
    ``summary`` counts them; so is an RCOut message with too few channels or a mapped PWM
    outside the map's range.
    """
    period = _check_seconds(where, "the control period", period, positive=True)
    start = _check_seconds(where, "start", start)
    extend = _check_seconds(where, "extend", extend)
    if end is not None:
        end = _check_seconds(where, "end", end)
        if end <= start:
            raise BagError(f"{where}: end {end:g} s must be after start {start:g} s")
    if len(stamps) != len(payloads):
        raise BagError(f"{where}: {len(stamps)} message times for {len(payloads)} messages")
    if not len(stamps):
        raise BagError(f"{where}: topic {topic} has no messages")
    try:
        raw = np.array([int(s) for s in stamps], dtype=np.uint64)
    except (OverflowError, ValueError, TypeError):
        raise BagError(f"{where}: topic {topic}: message times must be 0 to 2^64 - 1 ns") from None
    order = np.argsort(raw, kind="stable")
    raw = raw[order]
    span_ns = int(raw[-1] - raw[0])
    if span_ns > MAX_SPAN_NS:
        raise BagError(
            f"{where}: the messages on {topic} span {span_ns / 1e9:.3g} s; at most "
            f"{MAX_SPAN_NS / 1e9:.3g} s (146 years) can be replayed"
        )
    rel = (raw - raw[0]).astype(np.int64)  # [ns] from the first message
    times = rel / 1e9
    payloads = [payloads[i] for i in order]
    span = float(times[-1])
    if end is None:
        end = span
    elif end > span + 1e-9:
        raise BagError(
            f"{where}: end {end:g} s is after the last message on {topic} "
            f"(at {span:g} s); use extend to run past it"
        )
    if start > span + 1e-9:
        raise BagError(
            f"{where}: start {start:g} s is after the last message on {topic} (at {span:g} s)"
        )
    if end - start <= 1e-9 and extend == 0:
        raise BagError(
            f"{where}: nothing to replay: from start {start:g} s to the last message on "
            f"{topic} (at {span:g} s) is no time; give extend [s] to hold its command"
        )
    duration = (end - start) + extend
    try:
        count = control_periods(duration, period) + 1
    except SimulationError as err:
        raise BagError(f"{where}: {err}") from None
    if msgtype == RCOUT and motors is None:
        motors = ardusub_motors(vehicle, where, topic)
    commands, demands, rejected, summary = _message_commands(
        vehicle, msgtype, payloads, times, where, topic, motors
    )
    first = _first_periods(rel, period, start, end, count)
    # the command of period k: the last message whose first period is k or earlier
    live = first < count
    last_of_each = np.flatnonzero(live & np.append(first[1:] != first[:-1], True))
    return Replay(
        times=times,
        message_commands=commands,
        demands=demands,
        rejected=rejected,
        summary=summary,
        duration=duration,
        start=start,
        end=end,
        extend=extend,
        count=count,
        starts=first[last_of_each],
        values=commands[last_of_each],
    )


def _first_periods(
    rel: np.ndarray, period: float, start: float, end: float, count: int
) -> np.ndarray:
    """Per message, the first control period whose sample reaches it (``count``: none).

    ``rel``: the messages' sorted bag times [ns] from the first one.
    Period k samples bag time round(min(start + k·period, end) · 1e9) ns from the first
    message: non-decreasing in k, so a bisection per message finds it exactly.
    """

    def sample(k: np.ndarray) -> np.ndarray:
        return np.round(np.minimum(start + k * period, end) * 1e9).astype(np.int64)

    lo = np.zeros(len(rel), dtype=np.int64)
    hi = np.full(len(rel), count - 1, dtype=np.int64)
    reached = sample(hi) >= rel
    while np.any(lo < hi):
        mid = (lo + hi) // 2
        ok = sample(mid) >= rel
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid + 1)
    return np.where(reached, lo, count)


def _message_commands(
    vehicle: CompiledVehicle,
    msgtype: str,
    payloads: list[Any],
    times: np.ndarray,
    where: str,
    topic: str,
    motors: dict[str, Any] | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, str | None]:
    """Per message: the command in force from it on, its demand, whether it was rejected.

    And the summary line of the rejected ones (None if none).
    """
    n = len(vehicle.thruster_names)
    m = len(payloads)
    rejected = np.zeros(m, dtype=bool)
    if msgtype == RCOUT:
        assert motors is not None
        return _motor_commands(motors, payloads, where, topic)
    if msgtype == ARRAY:
        for i, data in enumerate(payloads):
            if len(data) != n:
                raise BagError(
                    f"{where}: topic {topic}: message {i + 1} (t = {times[i]:.3f} s) has "
                    f"{len(data)} values, the vehicle has {n} thrusters "
                    f"({', '.join(vehicle.thruster_names)})"
                )
            if not np.all(np.isfinite(data)):
                raise BagError(
                    f"{where}: topic {topic}: message {i + 1} (t = {times[i]:.3f} s) has "
                    f"non-finite values: {np.asarray(data).tolist()}"
                )
        commands = np.clip(np.array(payloads, dtype=float).reshape(m, n), -1.0, 1.0)
        return commands, None, rejected, None
    if msgtype not in (JOY, RC):
        raise BagError(
            f"{where}: topic {topic} is of type {msgtype}, which cannot be replayed; "
            f"supported types: {', '.join(SUPPORTED_TYPES)}"
        )
    mapping = JoystickMap.for_vehicle(vehicle)
    summary = None
    if msgtype == JOY:
        axes = [p[0] for p in payloads]
        buttons = [p[1] for p in payloads]
        faults = mapping.joy_faults(axes, buttons)
        rejected = faults > 0
        if rejected.all():
            raise BagError(
                f"{where}: topic {topic}: all {m} messages rejected "
                f"({_faults(faults, mapping)}); nothing to replay"
            )
        if rejected.any():
            summary = (
                f"bag: {int(rejected.sum())} of {m} {topic} messages rejected "
                f"({_faults(faults, mapping)}), the previous command held"
            )
        good = np.flatnonzero(~rejected)
        demand = np.zeros((m, 6))
        demand[good] = mapping.demands_from_joy([axes[i] for i in good], [buttons[i] for i in good])
    else:
        demand = mapping.demands_from_rc(payloads)
    commands = np.clip(commands_for_demands(vehicle, demand), -1.0, 1.0)
    if rejected.any():  # hold the command in force before each rejected message
        held = np.maximum.accumulate(np.where(rejected, -1, np.arange(m)))
        commands = np.where((held >= 0)[:, None], commands[np.maximum(held, 0)], 0.0)
        demand = np.where((held >= 0)[:, None], demand[np.maximum(held, 0)], 0.0)
    return commands, demand, rejected, summary


# what ``_motor_commands`` finds wrong with an RCOut message (0: nothing)
MOTOR_FAULTS = ("", "fewer than {channels} channels", "a PWM outside {low:g}–{high:g} µs")


def _motor_commands(
    motors: dict[str, Any], payloads: list[Any], where: str, topic: str
) -> tuple[np.ndarray, None, np.ndarray, str | None]:
    """RCOut messages -> per thruster commands through the ArduSub map (see ``replay``)."""
    pwm = motors["pwm"]
    neutral, span, low, high = (float(pwm[k]) for k in ("neutral", "span", "min", "max"))
    channels = np.asarray(motors["channels"], dtype=np.intp) - 1  # 0-based
    sign = np.where(np.asarray(motors["reversed"], dtype=bool), -1.0, 1.0)
    m = len(payloads)
    need = int(channels.max()) + 1
    faults = np.zeros(m, dtype=np.intp)
    values = np.full((m, len(channels)), neutral)
    for i, row in enumerate(payloads):
        row = np.asarray(row, dtype=float).ravel()
        if len(row) < need:
            faults[i] = 1
            continue
        picked = row[channels]
        if not np.all((picked >= low) & (picked <= high)):  # NaN fails too
            faults[i] = 2
            continue
        values[i] = picked
    rejected = faults > 0
    texts = {code: MOTOR_FAULTS[code].format(channels=need, low=low, high=high) for code in (1, 2)}
    kinds = [(int(np.sum(faults == code)), texts[code]) for code in (1, 2)]
    kinds = [(count, text) for count, text in kinds if count]
    what = kinds[0][1] if len(kinds) == 1 else ", ".join(f"{c} with {t}" for c, t in kinds)
    if rejected.all():
        raise BagError(
            f"{where}: topic {topic}: all {m} messages rejected ({what}); nothing to replay"
        )
    summary = None
    if rejected.any():
        summary = (
            f"bag: {int(rejected.sum())} of {m} {topic} messages rejected ({what}), the "
            "previous command held"
        )
    commands = np.clip((values - neutral) / span, -1.0, 1.0) * sign + 0.0  # no −0
    if rejected.any():  # hold the command in force before each rejected message
        held = np.maximum.accumulate(np.where(rejected, -1, np.arange(m)))
        commands = np.where((held >= 0)[:, None], commands[np.maximum(held, 0)], 0.0)
    return commands, None, rejected, summary


def ardusub_motors(vehicle: CompiledVehicle, where: Path | str, topic: str) -> dict[str, Any]:
    """The vehicle's ArduSub motor map (``ArduSubSpec.mapping``), or a BagError saying why not.

    A compiled vehicle that carries the map (``vehicle.ardusub``) gives it; otherwise it is
    read from the overlay the vehicle was built from (``vehicle.source``).
    """
    mapping = getattr(vehicle, "ardusub", None)
    source = Path(vehicle.source) if vehicle.source else None
    if mapping is None and source is not None and source.suffix in (".yaml", ".yml"):
        mapping = _overlay_motors(vehicle, source, where)
    if mapping is None:
        if source is not None and source.suffix in (".yaml", ".yml"):
            where_map = f"its overlay {source} has no 'ardusub' section"
        else:
            where_map = (
                f"it was loaded from {source or 'memory'}, which does not carry the map; "
                "give the overlay YAML with --vehicle"
            )
        raise BagError(
            f"{where}: topic {topic} holds ArduSub motor outputs ({RCOUT}); replaying them "
            f"needs the vehicle's 'ardusub: motors:' map from each thruster "
            f"({', '.join(vehicle.thruster_names)}) to its servo channel, and "
            f"{vehicle.name}: {where_map} (docs/vehicle-format.md, `ardusub`)"
        )
    _check_motors(mapping, len(vehicle.thruster_names), where)
    return mapping


def _overlay_motors(
    vehicle: CompiledVehicle, source: Path, where: Path | str
) -> dict[str, Any] | None:
    """The map of the overlay ``source`` (None if it has none or is gone)."""
    if not source.is_file():
        return None
    from urblc.schema.vehicle import load_vehicle

    spec = load_vehicle(source).spec
    if spec.ardusub is None:
        return None
    if list(spec.thrusters) != list(vehicle.thruster_names):
        raise BagError(
            f"{where}: {source} now has thrusters {', '.join(spec.thrusters)}, the vehicle "
            f"was built with {', '.join(vehicle.thruster_names)}; rebuild it"
        )
    return spec.ardusub.mapping(list(vehicle.thruster_names))


def _check_motors(mapping: Any, n: int, where: Path | str) -> None:
    """A map of the shape ``ArduSubSpec.mapping`` gives, for n thrusters (BagError if not)."""
    try:
        ok = (
            len(mapping["channels"]) == n
            and len(mapping["reversed"]) == n
            and all(isinstance(c, int) and c >= 1 for c in mapping["channels"])
            and all(math.isfinite(float(mapping["pwm"][k])) for k in ("neutral", "span"))
            and float(mapping["pwm"]["span"]) > 0
            and float(mapping["pwm"]["min"]) < float(mapping["pwm"]["max"])
        )
    except (KeyError, TypeError, ValueError):
        ok = False
    if not ok:
        raise BagError(
            f"{where}: the vehicle's ArduSub motor map is not one channel and direction per "
            f"thruster ({n}) with a PWM range: {mapping!r}"
        )


def _faults(faults: np.ndarray, mapping: JoystickMap) -> str:
    """'3 NaN axes, 1 fewer than 6 axes' (just 'NaN axes' when there is one kind)."""
    need_axes, need_buttons = mapping.joy_needs()
    kinds = [(int(np.sum(faults == code)), code) for code in range(1, len(JOY_FAULTS))]
    kinds = [(count, code) for count, code in kinds if count]
    texts = [JOY_FAULTS[code].format(axes=need_axes, buttons=need_buttons) for _, code in kinds]
    if len(kinds) == 1:
        return texts[0]
    return ", ".join(f"{count} {text}" for (count, _), text in zip(kinds, texts, strict=True))


class BagSource(ChangePointSource):
    """A recorded topic as commands on the control-period grid of a run.

    ``duration`` [s] is the run length to pass to ``simulate``; ``topic`` and ``msgtype``
    say what is replayed; ``times`` [s] are the messages' bag times from the first one,
    ``message_commands`` their commands (before sampling); ``command(t)`` and
    ``held_until(k)`` sample them per control period (``commands`` lists every period's,
    for a short run). ``start``/``end`` trim the topic [s of bag time from its first
    message; ``end`` default: its last message]; ``extend`` [s] runs on after ``end``
    holding the command in force there. ``rejected`` marks the Joy and RCOut messages that
    could not be read; ``summary`` is the line that counts them (None if there are none).
    ``motors``: for an RCOut topic, the ArduSub motor map (default: the vehicle's,
    ``ardusub_motors``).
    """

    def __init__(
        self,
        vehicle: CompiledVehicle,
        path: Path | str,
        topic: str | None = None,
        *,
        control_period: float | None = None,
        start: float = 0.0,
        end: float | None = None,
        extend: float = 0.0,
        motors: dict[str, Any] | None = None,
    ) -> None:
        path = _resolve(path)
        self.path = path
        period = _check_seconds(
            path,
            "the control period",
            vehicle.run.control_period if control_period is None else control_period,
            positive=True,
        )
        start = _check_seconds(path, "start", start)
        extend = _check_seconds(path, "extend", extend)
        if end is not None:
            end = _check_seconds(path, "end", end)
            if end <= start:
                raise BagError(f"{path}: end {end:g} s must be after start {start:g} s")
        with _open(path) as reader:
            topics = _topics(reader)
            self.topic = _choose(path, topics, topic)
            self.msgtype = next(t[1] for t in topics if t[0] == self.topic)
            if self.msgtype == RCOUT and motors is None:  # before reading a long log
                motors = ardusub_motors(vehicle, path, self.topic)
            stamps, payloads = self._read(reader, vehicle)
        r = replay(
            vehicle,
            self.msgtype,
            stamps,
            payloads,
            period=period,
            start=start,
            end=end,
            extend=extend,
            where=str(path),
            topic=self.topic,
            motors=motors,
        )
        self.period = period
        self.times = r.times
        self.message_commands = r.message_commands
        self.demands = r.demands
        self.rejected = r.rejected
        self.summary = r.summary
        self.duration = r.duration
        self.start, self.end, self.extend = r.start, r.end, r.extend
        self.count = r.count
        self._set_changes(r.starts, r.values)

    @property
    def messages(self) -> int:
        """Messages read from the topic."""
        return len(self.times)

    def _read(self, reader: Any, vehicle: CompiledVehicle) -> tuple[list[int], list[Any]]:
        """Bag times [ns] and the fields that matter of every message on the topic."""
        conns = [c for c in reader.connections if c.topic == self.topic]
        msgtype = self.msgtype
        if msgtype in reader.typestore.fielddefs:
            deserialize = reader.deserialize
        else:  # a ROS 2 bag without this type's definition: the bundled one
            store = _typestore(not reader.is2)
            deserialize = store.deserialize_cdr if reader.is2 else store.deserialize_ros1
        stamps: list[int] = []
        payloads: list[Any] = []
        i = 0
        try:
            for _, stamp, raw in reader.messages(connections=conns):
                msg = deserialize(raw, msgtype)
                if msgtype == JOY:
                    payloads.append((np.asarray(msg.axes, float), np.asarray(msg.buttons, float)))
                elif msgtype in (RC, RCOUT):
                    payloads.append(np.asarray(msg.channels, float))
                else:
                    payloads.append(np.asarray(msg.data, float))
                stamps.append(int(stamp))
                i += 1
        except Exception as err:  # truncated chunks, bad bytes, ... (rosbags' many kinds)
            raise BagError(
                f"{self.path}: cannot read message {i + 1} of topic {self.topic}: "
                f"{_detail(err)}; the bag may be truncated or corrupted"
            ) from None
        return stamps, payloads
