"""Replay a recorded topic of a ROS bag as a command source (rosbags; no ROS needed).

Reads ROS 1 ``.bag`` files, ROS 2 bags (a folder with ``metadata.yaml``, sqlite3 or mcap
storage) and bare ROS 2 ``.db3`` / ``.mcap`` files through ``rosbags.highlevel.AnyReader``.
One topic drives the run:

- ``sensor_msgs/msg/Joy``: axes and buttons -> the vehicle's joystick mapping -> demand;
- ``mavros_msgs/msg/OverrideRCIn``: PWM channels -> the RC mapping -> demand (a ROS 2 bag
  without the type's definition is read with a bundled one, ``uint16[18] channels``);
- ``std_msgs/msg/Float64MultiArray``: one command u per thruster, in the vehicle's order,
  clipped to [−1, 1].

A demand goes through ``vehicle.allocation.demand_to_command``, as a profile's does.

Time base: bag time, the time each message was recorded (not its header stamp). Run time
t = 0 is the first message on the topic plus ``start``; each message holds until the next
(zero-order hold), and the command is sampled once per control period: the command of
period k is that of the last message at or before bag time first + start + k·period. The
run ends at ``end`` (default: the last message), then goes on for ``extend`` seconds
holding the command in force at ``end`` (the zero-order hold continued: a recording that
ends with the sticks centred then coasts with the thrusters off).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import BagError
from urblc.runtime.commands import SampledSource, commands_for_demands
from urblc.runtime.joystick import JoystickMap

JOY = "sensor_msgs/msg/Joy"
RC = "mavros_msgs/msg/OverrideRCIn"
ARRAY = "std_msgs/msg/Float64MultiArray"
SUPPORTED_TYPES = (JOY, RC, ARRAY)

# mavros_msgs/msg/OverrideRCIn as ROS 2 (and Noetic) mavros define it; ROS 1 bags carry
# their own definition (older mavros: uint16[8] channels), which is used instead.
OVERRIDE_RC_IN = """\
uint16 CHAN_RELEASE=0
uint16 CHAN_NOCHANGE=65535
uint16[18] channels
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
    """The stock message types of ROS 1 Noetic or ROS 2 Humble, plus OverrideRCIn."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if RC not in store.fielddefs:
        store.register(get_types_from_msg(OVERRIDE_RC_IN, RC))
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


def _choose(path: Path, topics: list[tuple[str, str, int]], topic: str | None) -> str:
    supported = ", ".join(SUPPORTED_TYPES)
    if topic is None:
        candidates = [t for t in topics if t[1] in SUPPORTED_TYPES]
        if len(candidates) == 1:
            return candidates[0][0]
        if not candidates:
            raise BagError(
                f"{path}: no topic of a type that can be replayed ({supported}); topics: "
                f"{_listing(topics)}"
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


def _check_seconds(path: Path, name: str, value: float, positive: bool = False) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (positive and value == 0):
        what = "a positive" if positive else "0 or a positive"
        raise BagError(f"{path}: {name} must be {what} number of seconds, got {value!r}")
    return float(value)


class BagSource(SampledSource):
    """A recorded topic as commands, precomputed on the control-period grid of a run.

    ``duration`` [s] is the run length to pass to ``simulate``; ``topic`` and ``msgtype``
    say what is replayed; ``times`` [s] are the messages' bag times from the first one,
    ``message_commands`` their commands (before sampling), ``commands`` the per-period
    samples (row k for t = k·period). ``start``/``end`` trim the topic [s of bag time from
    its first message; ``end`` default: its last message]; ``extend`` [s] runs on after
    ``end`` holding the command in force there.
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
            stamps, payloads = self._read(reader, vehicle)
        if not stamps:
            raise BagError(f"{path}: topic {self.topic} has no messages")
        order = np.argsort(np.array(stamps, dtype=np.int64), kind="stable")
        ns = np.array(stamps, dtype=np.int64)[order]
        payloads = [payloads[i] for i in order]
        self.times = (ns - ns[0]) / 1e9
        span = float(self.times[-1])
        if end is None:
            end = span
        elif end > span + 1e-9:
            raise BagError(
                f"{path}: end {end:g} s is after the last message on {self.topic} "
                f"(at {span:g} s); use extend to run past it"
            )
        if start > span + 1e-9:
            raise BagError(
                f"{path}: start {start:g} s is after the last message on {self.topic} "
                f"(at {span:g} s)"
            )
        if end - start <= 1e-9 and extend == 0:
            raise BagError(
                f"{path}: nothing to replay: from start {start:g} s to the last message on "
                f"{self.topic} (at {span:g} s) is no time; give extend [s] to hold its command"
            )
        self.period = period
        self.start, self.end, self.extend = start, end, extend
        self.duration = (end - start) + extend
        self.demands: np.ndarray | None = None  # per message (Joy, RC)
        self.message_commands = self._commands(vehicle, payloads)
        periods = max(1, math.ceil(self.duration / period - 1e-9))
        k = np.arange(periods + 1)
        at = np.minimum(start + k * period, end)  # after end: hold what is in force there
        sample_ns = ns[0] + np.round(at * 1e9).astype(np.int64)
        index = np.searchsorted(ns, sample_ns, side="right") - 1
        self.commands = self.message_commands[np.maximum(index, 0)]
        self._index_changes()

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
                elif msgtype == RC:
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

    def _commands(self, vehicle: CompiledVehicle, payloads: list[Any]) -> np.ndarray:
        """Per-thruster commands of every message."""
        n = len(vehicle.thruster_names)
        if self.msgtype == ARRAY:
            for i, data in enumerate(payloads):
                if len(data) != n:
                    raise BagError(
                        f"{self.path}: topic {self.topic}: message {i + 1} (t = "
                        f"{self.times[i]:.3f} s) has {len(data)} values, the vehicle has {n} "
                        f"thrusters ({', '.join(vehicle.thruster_names)})"
                    )
                if not np.all(np.isfinite(data)):
                    raise BagError(
                        f"{self.path}: topic {self.topic}: message {i + 1} (t = "
                        f"{self.times[i]:.3f} s) has non-finite values: {data.tolist()}"
                    )
            return np.clip(np.array(payloads, dtype=float).reshape(len(payloads), n), -1.0, 1.0)
        mapping = JoystickMap.for_vehicle(vehicle)
        if self.msgtype == JOY:
            demand = mapping.demands_from_joy([p[0] for p in payloads], [p[1] for p in payloads])
        else:
            demand = mapping.demands_from_rc(payloads)
        self.demands = demand
        return np.clip(commands_for_demands(vehicle, demand), -1.0, 1.0)
