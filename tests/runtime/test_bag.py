"""Bag replay: ROS 1, ROS 2 sqlite3 and mcap bags written here with rosbags, flown with the
bundled BlueROV2; the time base (zero-order hold, trimming, extension) and every error."""

from __future__ import annotations

import re
import sqlite3
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import BagError, UrblcError
from urblc.runtime.bag import (
    ARRAY,
    JOY,
    OVERRIDE_RC_IN,
    RC,
    RCOUT,
    BagSource,
    bag_topics,
    replay,
)
from urblc.runtime.commands import ConstantSource
from urblc.runtime.dynamics import System
from urblc.runtime.simulate import simulate

BASE = 1_700_000_000 * 10**9  # [ns] bag time of a plausible recording
STRING = "std_msgs/msg/String"
SUPPORTED = f"{JOY}, {RC}, {ARRAY}, {RCOUT}"
REST = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]  # xbox: LT (2) and RT (5) rest at +1
OVERRIDE_RC_IN_8 = "uint16[8] channels\n"  # older mavros


def _store(ros1: bool, rc: str | None = OVERRIDE_RC_IN) -> Any:
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if rc is not None:
        store.register(get_types_from_msg(rc, RC))
    return store


def _message(store: Any, ros1: bool, kind: str, value: Any) -> Any:
    T = store.types
    stamp = T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)  # header stamps are not used
    extra = {"seq": 0} if ros1 else {}
    if kind == JOY:
        axes, buttons = value
        return T[JOY](
            header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="", **extra),
            axes=np.array(axes, dtype=np.float32),
            buttons=np.array(buttons, dtype=np.int32),
        )
    if kind == RC:
        return T[RC](channels=np.array(value, dtype=np.uint16))
    if kind == ARRAY:
        layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        return T[ARRAY](layout=layout, data=np.array(value, dtype=np.float64))
    return T[STRING](data=str(value))


Messages = Sequence[tuple[float, Any]]  # (bag time from BASE [s], value)


def write_bag(
    path: Path,
    fmt: str,
    topics: dict[str, tuple[str, Messages]],
    rc: str | None = OVERRIDE_RC_IN,
) -> Path:
    """A bag at ``path`` in ``fmt`` (ros1, sqlite3, mcap) with the given topics."""
    ros1 = fmt == "ros1"
    store = _store(ros1, rc)
    if ros1:
        writer: Any = Writer1(path)
    else:
        plugin = StoragePlugin.SQLITE3 if fmt == "sqlite3" else StoragePlugin.MCAP
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer:
        conns = {
            topic: writer.add_connection(topic, msgtype, typestore=store)
            for topic, (msgtype, _) in topics.items()
        }
        events = sorted(
            (round(t * 1e9), topic, value)
            for topic, (_, msgs) in topics.items()
            for t, value in msgs
        )
        for ns, topic, value in events:
            msgtype = topics[topic][0]
            msg = _message(store, ros1, msgtype, value)
            raw = store.serialize_ros1(msg, msgtype) if ros1 else store.serialize_cdr(msg, msgtype)
            writer.write(conns[topic], BASE + ns, raw)
    return path


def joy(axes: Sequence[float], buttons: Sequence[int] = (0,) * 11) -> tuple:
    return (list(axes), list(buttons))


def stick(**moved: float) -> tuple:
    axes = list(REST)
    for name, value in moved.items():
        axes[int(name[1:])] = value
    return joy(axes)


def every(period: float, start: float, end: float, value: Any) -> list[tuple[float, Any]]:
    n = round((end - start) / period)
    return [(start + i * period, value) for i in range(n)]


def bag_error(match: str):
    return pytest.raises(BagError, match="^" + re.escape(match) + "$")


# --- flying recorded joysticks ------------------------------------------------------------


def test_xbox_log_at_rest_gives_no_motion(bluerov2_urbl: CompiledVehicle, tmp_path: Path) -> None:
    """8 axes, both triggers at rest (+1), sticks centred with a little noise: nothing moves
    but the vehicle's own buoyancy."""
    rng = np.random.default_rng(3)
    msgs = []
    for i in range(501):  # 10 s at 50 Hz
        noise = rng.uniform(-0.02, 0.02, 8)
        axes = np.array(REST) + noise * np.array([1, 1, 0, 1, 1, 0, 0, 0])
        axes[[2, 5]] = 1.0 - np.abs(noise[[2, 5]])  # triggers barely off their rest
        msgs.append((i * 0.02, joy(axes.tolist())))
    path = write_bag(tmp_path / "rest.bag", "ros1", {"/joy": (JOY, msgs)})
    source = BagSource(bluerov2_urbl, path)
    assert source.topic == "/joy" and source.messages == 501
    assert source.duration == pytest.approx(10.0)
    assert source.demands is not None and not np.any(source.demands)
    assert not np.any(source.commands)
    traj = simulate(bluerov2_urbl, source, source.duration)
    assert not np.any(traj.command)
    n = len(bluerov2_urbl.thruster_names)
    nv = System(bluerov2_urbl).nv
    assert not np.any(traj.y[:, nv + n :])  # supply voltages stay 0
    drift = simulate(bluerov2_urbl, ConstantSource(np.zeros(n)), source.duration)
    assert np.array_equal(traj.q, drift.q)
    # it only rises, at net buoyancy over drag
    assert bluerov2_urbl.net_buoyancy > 0
    x, y, z = traj.q[-1, :3] - traj.q[0, :3]
    assert z > 0.05 and abs(x) < 1e-3 * z and abs(y) < 1e-3 * z
    w = (traj.q[-1, 2] - traj.q[-21, 2]) / (traj.time[-1] - traj.time[-21])
    assert w == pytest.approx(
        bluerov2_urbl.net_buoyancy / bluerov2_urbl.params("field").damping[2, 2], rel=1e-3
    )


def test_joy_log_pushing_surge_moves_forward(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    msgs = [
        *every(0.05, 0.0, 1.0, stick()),
        *every(0.05, 1.0, 7.0, stick(a4=0.8)),  # right stick up
        *every(0.05, 7.0, 8.05, stick()),
    ]
    path = write_bag(tmp_path / "surge.bag", "ros1", {"/joy": (JOY, msgs)})
    source = BagSource(bluerov2, path)
    assert source.duration == pytest.approx(8.0)
    assert source.demands is not None
    assert source.demands[:, 0].max() == pytest.approx((0.8 - 0.05) / 0.95, rel=1e-6)
    traj = simulate(bluerov2, source, source.duration)
    x, y = traj.q[-1, 0], traj.q[-1, 1]
    assert x > 1.0 and abs(y) < 0.1 * x
    assert not np.any(traj.command[traj.time < 1.0 - 1e-9])  # nothing before the push


VARIED = [
    *every(0.05, 0.0, 0.5, stick()),
    (0.52, stick(a4=0.6)),
    (0.61, stick(a4=0.6, a0=0.4)),
    (1.013, stick(a4=0.3, a5=-0.5)),  # RT half pressed: roll
    (1.5, stick(a1=-0.7, a2=0.2)),
    (2.25, stick(a3=0.9)),
    (3.0, stick()),
]


@pytest.fixture(scope="module")
def varied_bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("varied")
    bags = {
        fmt: write_bag(folder / fmt, fmt, {"/joy": (JOY, VARIED)}) for fmt in ("sqlite3", "mcap")
    }
    bags["ros1"] = write_bag(folder / "varied.bag", "ros1", {"/joy": (JOY, VARIED)})
    bags["db3 file"] = next(bags["sqlite3"].glob("*.db3"))
    bags["mcap file"] = next(bags["mcap"].glob("*.mcap"))
    bags["metadata.yaml"] = bags["sqlite3"] / "metadata.yaml"
    return bags


def test_ros1_sqlite3_and_mcap_fly_the_same(
    bluerov2: CompiledVehicle, varied_bags: dict[str, Path]
) -> None:
    sources = {name: BagSource(bluerov2, path) for name, path in varied_bags.items()}
    reference = sources["ros1"]
    assert reference.duration == pytest.approx(3.0)
    assert len(np.unique(reference.commands, axis=0)) == 6  # the log's six distinct states
    trajectories = {name: simulate(bluerov2, s, s.duration) for name, s in sources.items()}
    for name, source in sources.items():
        assert source.topic == "/joy" and source.messages == len(VARIED), name
        assert np.array_equal(source.commands, reference.commands), name
        assert np.array_equal(trajectories[name].q, trajectories["ros1"].q), name
        assert np.array_equal(trajectories[name].y, trajectories["ros1"].y), name
    q = trajectories["ros1"].q[-1]
    assert np.linalg.norm(q[:2]) > 0.2  # it went somewhere


def test_bag_topics(varied_bags: dict[str, Path], tmp_path: Path) -> None:
    for path in varied_bags.values():
        assert bag_topics(path) == [("/joy", JOY, len(VARIED))]
    path = write_bag(
        tmp_path / "many.bag",
        "ros1",
        {
            "/rosout_text": (STRING, [(0.0, "a"), (1.0, "b")]),
            "/cmd": (ARRAY, [(0.5, [0.0] * 6)]),
            "/joy": (JOY, []),
        },
    )
    assert bag_topics(path) == [("/cmd", ARRAY, 1), ("/joy", JOY, 0), ("/rosout_text", STRING, 2)]


# --- RC overrides -------------------------------------------------------------------------


def _rc(surge_pwm: int, n: int = 18, special: int = 1500) -> list[int]:
    channels = [special] * n
    channels[4] = surge_pwm  # channel 5: forward
    return channels


RC_LOG = [(0.0, _rc(1500)), (0.4, _rc(1800)), (1.0, _rc(1500, special=65535)), (1.5, _rc(0))]
JOY_LOG = [(0.0, stick()), (0.4, stick(a4=0.75)), (1.0, stick()), (1.5, stick())]


@pytest.mark.parametrize(
    "fmt", ["ros1", "ros1 with 8 channels", "sqlite3 without definitions", "mcap"]
)
def test_rc_override_drives_like_the_same_stick(
    bluerov2: CompiledVehicle, tmp_path: Path, fmt: str
) -> None:
    log: list[tuple[float, Any]] = list(RC_LOG)
    rc_def = OVERRIDE_RC_IN
    if fmt == "ros1 with 8 channels":
        rc_def = OVERRIDE_RC_IN_8
        log = [(t, channels[:8]) for t, channels in log]
    kind = fmt.split()[0]
    name = "rc.bag" if kind == "ros1" else "rc"
    path = write_bag(tmp_path / name, kind, {"/mavros/rc/override": (RC, log)}, rc=rc_def)
    if fmt == "sqlite3 without definitions":  # as ROS 2 Humble records: no definitions
        db = next(path.glob("*.db3"))
        with sqlite3.connect(db) as con:
            con.execute("DELETE FROM message_definitions")
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            conn = reader.connections[0]
            raw = next(reader.messages())[2]
            with pytest.raises(Exception, match="OverrideRCIn"):  # stock types lack it
                reader.deserialize(raw, conn.msgtype)
    source = BagSource(bluerov2, path)
    assert source.topic == "/mavros/rc/override" and source.msgtype == RC
    assert source.demands is not None
    assert source.demands.tolist() == [[0.0] * 6, [0.75, 0, 0, 0, 0, 0], [0.0] * 6, [0.0] * 6]
    # the same demand from a pad (0.75 = (x − 0.05)/0.95 on the right stick's axis 4)
    x = 0.75 * 0.95 + 0.05
    stick_log = [(t, stick(a4=x) if t == 0.4 else value) for t, value in JOY_LOG]
    joy_path = write_bag(tmp_path / "joy.bag", "ros1", {"/joy": (JOY, stick_log)})
    joy_source = BagSource(bluerov2, joy_path)
    np.testing.assert_allclose(source.commands, joy_source.commands, atol=1e-6)
    assert np.any(source.commands)


def test_rc_type_definition_missing_for_one_topic_only(
    bluerov2: CompiledVehicle, tmp_path: Path
) -> None:
    """A ROS 2 bag with a definition for Joy but none for OverrideRCIn: the bundled one."""
    path = write_bag(
        tmp_path / "mixed",
        "sqlite3",
        {"/rc": (RC, RC_LOG), "/joy": (JOY, JOY_LOG)},
    )
    db = next(path.glob("*.db3"))
    with sqlite3.connect(db) as con:
        con.execute("DELETE FROM message_definitions WHERE topic_type = ?", (RC,))
    source = BagSource(bluerov2, path, "/rc")
    assert source.demands is not None
    assert source.demands[:, 0].tolist() == [0.0, 0.75, 0.0, 0.0]


# --- direct thruster commands -------------------------------------------------------------

M0, M1, M2 = ([0.1 * (i + 1) * s for i in range(6)] for s in (1, -1, 2))


@pytest.fixture(scope="module")
def zoh_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("zoh")
    return write_bag(
        folder / "zoh.bag", "ros1", {"/cmd": (ARRAY, [(0.0, M0), (0.06, M1), (0.13, M2)])}
    )


def _rows(source: BagSource) -> list[int]:
    """Which message each control period's command comes from."""
    table = np.clip(np.array([M0, M1, M2]), -1, 1)
    return [int(np.flatnonzero(np.all(table == row, axis=1))[0]) for row in source.commands]


def test_float64_multiarray_is_per_thruster_commands(
    bluerov2: CompiledVehicle, zoh_bag: Path
) -> None:
    source = BagSource(bluerov2, zoh_bag, control_period=0.02)
    assert source.msgtype == ARRAY and source.demands is None
    assert source.message_commands.tolist() == [M0, M1, [min(1.0, v) for v in M2]]  # clipped
    traj = simulate(bluerov2, source, source.duration)
    assert traj.command[0].tolist() == M0


def test_zero_order_hold(bluerov2: CompiledVehicle, zoh_bag: Path) -> None:
    source = BagSource(bluerov2, zoh_bag, control_period=0.02)
    assert source.times.tolist() == pytest.approx([0.0, 0.06, 0.13])
    assert source.duration == pytest.approx(0.13)
    # periods at 0, 0.02, ... 0.12, then 0.14 (past the end: what is in force at 0.13)
    assert _rows(source) == [0, 0, 0, 1, 1, 1, 1, 2]  # the message at 0.06 s holds from 0.06
    assert [source.held_until(k, 0.02) for k in (0, 2, 3, 6, 7)] == [3, 3, 7, 7, 8]
    assert source.command(0.0).tolist() == M0
    assert source.command(0.061).tolist() == M1
    assert source.command(99.0).tolist() == source.commands[-1].tolist()


@pytest.mark.parametrize(
    ("options", "duration", "rows"),
    [
        pytest.param({"start": 0.05}, 0.08, [0, 1, 1, 1, 2], id="start-between-messages"),
        pytest.param({"start": 0.06}, 0.07, [1, 1, 1, 1, 2], id="start-on-a-message"),
        pytest.param({"end": 0.1}, 0.1, [0, 0, 0, 1, 1, 1], id="end"),
        pytest.param({"start": 0.02, "end": 0.1}, 0.08, [0, 0, 1, 1, 1], id="start-and-end"),
        pytest.param(
            {"extend": 0.1}, 0.23, [0, 0, 0, 1, 1, 1, 1, *[2] * 6], id="extend-holds-the-last"
        ),
        pytest.param(
            {"end": 0.1, "extend": 0.05}, 0.15, [0, 0, 0, *[1] * 6], id="extend-holds-at-end"
        ),
        pytest.param({"start": 0.13, "extend": 0.1}, 0.1, [2] * 6, id="only-the-extension"),
    ],
)
def test_trim_and_extend(
    bluerov2: CompiledVehicle, zoh_bag: Path, options: dict, duration: float, rows: list[int]
) -> None:
    source = BagSource(bluerov2, zoh_bag, control_period=0.02, **options)
    assert source.duration == pytest.approx(duration)
    assert _rows(source) == rows


def test_extension_is_flown(bluerov2: CompiledVehicle, zoh_bag: Path) -> None:
    source = BagSource(bluerov2, zoh_bag, extend=1.0)
    traj = simulate(bluerov2, source, source.duration)
    assert source.duration == pytest.approx(1.13)
    assert traj.time[-1] == pytest.approx(1.14)  # simulate runs whole control periods
    assert traj.command[-1].tolist() == np.clip(M2, -1, 1).tolist()


def test_float64_multiarray_of_the_wrong_length(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(
        tmp_path / "short.bag", "ros1", {"/cmd": (ARRAY, [(0.0, [0.0] * 6), (0.5, [0.1] * 4)])}
    )
    with bag_error(
        f"{path}: topic /cmd: message 2 (t = 0.500 s) has 4 values, the vehicle has 6 "
        "thrusters (t1, t2, t3, t4, t5, t6)"
    ):
        BagSource(bluerov2, path)


def test_float64_multiarray_with_nan(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(
        tmp_path / "nan.bag", "ros1", {"/cmd": (ARRAY, [(0.0, [0.0] * 5 + [float("nan")])])}
    )
    with bag_error(
        f"{path}: topic /cmd: message 1 (t = 0.000 s) has non-finite values: "
        "[0.0, 0.0, 0.0, 0.0, 0.0, nan]"
    ):
        BagSource(bluerov2, path, extend=1.0)


# --- choosing the topic -------------------------------------------------------------------

TEXT = (STRING, [(0.0, "hello"), (0.5, "world")])


def test_the_only_replayable_topic_is_chosen(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "a.bag", "ros1", {"/chatter": TEXT, "/joy": (JOY, JOY_LOG)})
    assert BagSource(bluerov2, path).topic == "/joy"


def test_several_replayable_topics(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(
        tmp_path / "a.bag", "ros1", {"/chatter": TEXT, "/joy": (JOY, JOY_LOG), "/rc": (RC, RC_LOG)}
    )
    with bag_error(
        f"{path}: 2 topics can be replayed, choose one: /joy ({JOY}, 4 messages); "
        f"/rc ({RC}, 4 messages)"
    ):
        BagSource(bluerov2, path)
    assert BagSource(bluerov2, path, "/rc").topic == "/rc"


def test_no_replayable_topic(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "a.bag", "ros1", {"/chatter": TEXT})
    with bag_error(
        f"{path}: no topic of a type that can be replayed ({SUPPORTED}); topics: "
        f"/chatter ({STRING}, 2 messages)"
    ):
        BagSource(bluerov2, path)


def test_a_bag_without_topics(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "empty", "mcap", {})
    with bag_error(
        f"{path}: no topic of a type that can be replayed ({SUPPORTED}); topics: "
        "the bag has no topics"
    ):
        BagSource(bluerov2, path)


def test_topic_not_in_the_bag(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "a", "sqlite3", {"/chatter": TEXT, "/joy": (JOY, JOY_LOG[:1])})
    with bag_error(
        f"{path}: no topic '/jyo' in the bag; topics: /chatter ({STRING}, 2 messages); "
        f"/joy ({JOY}, 1 message)"
    ):
        BagSource(bluerov2, path, "/jyo")


def test_topic_of_an_unsupported_type(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "a.bag", "ros1", {"/chatter": TEXT, "/joy": (JOY, JOY_LOG)})
    with bag_error(
        f"{path}: topic /chatter is of type {STRING}, which cannot be replayed; "
        f"supported types: {SUPPORTED}"
    ):
        BagSource(bluerov2, path, "/chatter")


@pytest.mark.parametrize("fmt", ["ros1", "sqlite3", "mcap"])
def test_empty_topic(bluerov2: CompiledVehicle, tmp_path: Path, fmt: str) -> None:
    path = write_bag(tmp_path / ("a.bag" if fmt == "ros1" else "a"), fmt, {"/joy": (JOY, [])})
    with bag_error(f"{path}: topic /joy has no messages"):
        BagSource(bluerov2, path)


# --- options --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        pytest.param({"start": -1.0}, "start must be 0 or a positive number of seconds, got -1.0"),
        pytest.param(
            {"start": float("nan")}, "start must be 0 or a positive number of seconds, got nan"
        ),
        pytest.param(
            {"extend": -0.5}, "extend must be 0 or a positive number of seconds, got -0.5"
        ),
        pytest.param(
            {"control_period": 0.0},
            "the control period must be a positive number of seconds, got 0.0",
        ),
        pytest.param({"start": 0.1, "end": 0.1}, "end 0.1 s must be after start 0.1 s"),
        pytest.param(
            {"end": 0.2},
            "end 0.2 s is after the last message on /cmd (at 0.13 s); use extend to run past it",
        ),
        pytest.param({"start": 0.5}, "start 0.5 s is after the last message on /cmd (at 0.13 s)"),
        pytest.param(
            {"start": 0.13},
            "nothing to replay: from start 0.13 s to the last message on /cmd (at 0.13 s) is "
            "no time; give extend [s] to hold its command",
        ),
    ],
)
def test_bad_options(bluerov2: CompiledVehicle, zoh_bag: Path, options: dict, message: str) -> None:
    with bag_error(f"{zoh_bag}: {message}"):
        BagSource(bluerov2, zoh_bag, **options)


def test_a_single_message_needs_an_extension(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "one.bag", "ros1", {"/joy": (JOY, [(0.0, stick(a4=1.0))])})
    with bag_error(
        f"{path}: nothing to replay: from start 0 s to the last message on /joy (at 0 s) is "
        "no time; give extend [s] to hold its command"
    ):
        BagSource(bluerov2, path)
    source = BagSource(bluerov2, path, extend=0.5)
    assert source.duration == 0.5 and len(np.unique(source.commands, axis=0)) == 1
    assert np.any(source.commands)


# --- unreadable bags ------------------------------------------------------------------------


def test_bag_not_found(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = tmp_path / "nowhere.bag"
    with bag_error(f"{path}: bag not found"):
        BagSource(bluerov2, path)
    with bag_error(f"{path}: bag not found"):
        bag_topics(path)


def test_folder_without_metadata(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "run_0.db3").write_bytes(b"")
    with bag_error(
        f"{tmp_path}: not a ROS 2 bag: a ROS 2 bag folder holds a metadata.yaml (found a "
        "folder with: notes.txt, run_0.db3)"
    ):
        bag_topics(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    with bag_error(
        f"{empty}: not a ROS 2 bag: a ROS 2 bag folder holds a metadata.yaml (found an "
        "empty folder)"
    ):
        bag_topics(empty)


def test_unknown_file_kind(tmp_path: Path, varied_bags: dict[str, Path]) -> None:
    text = tmp_path / "joy.csv"
    text.write_text("t,axis\n0,1\n")
    expected = (
        "not a ROS bag: expected a ROS 1 .bag file, a ROS 2 bag folder (with metadata.yaml) "
        "or a ROS 2 .db3 / .mcap file"
    )
    with bag_error(f"{text}: {expected} (found a file of 11 bytes starting b't,axis\\n0,1\\n')"):
        bag_topics(text)
    renamed = tmp_path / "recording"
    renamed.write_bytes(varied_bags["ros1"].read_bytes())
    with bag_error(f"{renamed}: {expected} (found a ROS 1 bag; name it *.bag)"):
        bag_topics(renamed)


def _junk(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def test_not_a_bag(tmp_path: Path) -> None:
    junk = b"hello world\n" * 10
    path = _junk(tmp_path, "junk.bag", junk)
    with bag_error(
        f"{path}: cannot read this ROS 1 bag: File magic is invalid (found a file of 120 bytes "
        "starting b'hello world\\nhell'); the bag may be truncated or corrupted"
    ):
        bag_topics(path)
    path = _junk(tmp_path, "junk.mcap", junk)
    with bag_error(
        f"{path}: cannot read this ROS 2 mcap file: File magic is invalid (found a file of 120 "
        "bytes starting b'hello world\\nhell'); the bag may be truncated or corrupted"
    ):
        bag_topics(path)
    path = _junk(tmp_path, "junk.db3", junk)
    with bag_error(
        f"{path}: cannot read this ROS 2 sqlite3 file: Cannot open database {path}: file is "
        "not a database (found a file of 120 bytes starting b'hello world\\nhell'); the bag "
        "may be truncated or corrupted"
    ):
        bag_topics(path)
    path = _junk(tmp_path, "empty.bag", b"")
    with bag_error(
        f"{path}: cannot read this ROS 1 bag: File '{path}' seems to be empty (found an empty "
        "file); the bag may be truncated or corrupted"
    ):
        bag_topics(path)


def test_wrong_extension(tmp_path: Path, varied_bags: dict[str, Path]) -> None:
    path = _junk(tmp_path, "really_mcap.bag", varied_bags["mcap file"].read_bytes())
    with bag_error(
        f"{path}: a .bag file should be a ROS 1 bag, but this is an MCAP file; name it *.mcap"
    ):
        bag_topics(path)


def test_truncated_bags(tmp_path: Path, varied_bags: dict[str, Path]) -> None:
    data = varied_bags["ros1"].read_bytes()
    path = _junk(tmp_path, "cut.bag", data[: len(data) - 50])
    with bag_error(
        f"{path}: cannot read this ROS 1 bag: Bag index looks damaged: ('Header could not be "
        "read from file.',) (found a ROS 1 bag); the bag may be truncated or corrupted; a "
        "recording that was cut short can be repaired with `rosbag reindex`"
    ):
        bag_topics(path)
    data = varied_bags["mcap file"].read_bytes()
    path = _junk(tmp_path, "cut.mcap", data[: len(data) // 2])
    with bag_error(
        f"{path}: cannot read this ROS 2 mcap file: File end magic is invalid (found an MCAP "
        "file); the bag may be truncated or corrupted"
    ):
        bag_topics(path)


def test_bad_metadata(tmp_path: Path) -> None:
    (tmp_path / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    pattern = (
        f"^{re.escape(str(tmp_path))}: cannot read this ROS 2 bag: Could not load YAML from "
        r".*metadata\.yaml: .* \(found a folder with: metadata\.yaml\); the bag may be "
        "truncated or corrupted$"
    )
    with pytest.raises(BagError, match=pattern):
        bag_topics(tmp_path)


def test_corrupted_message(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    path = write_bag(tmp_path / "bad", "sqlite3", {"/joy": (JOY, JOY_LOG)})
    db = next(path.glob("*.db3"))
    with sqlite3.connect(db) as con:
        con.execute("UPDATE messages SET data = ? WHERE id = 3", (b"\x00\x01\x00\x00\xff",))
    pattern = (
        f"^{re.escape(str(path))}: cannot read message 3 of topic /joy: .+; the bag may be "
        "truncated or corrupted$"
    )
    with pytest.raises(BagError, match=pattern):
        BagSource(bluerov2, path)


# --- Joy messages that cannot be read ------------------------------------------------------

NAN = float("nan")
SURGE_LOG = [
    *every(0.02, 0.0, 2.0, stick()),
    *every(0.02, 2.0, 6.0, stick(a4=0.8)),
    *every(0.02, 6.0, 10.02, stick()),
]  # 501 messages at 50 Hz


def _with(log: list, changes: dict[int, tuple]) -> list:
    return [(t, changes.get(i, value)) for i, (t, value) in enumerate(log)]


@pytest.mark.parametrize(
    ("changes", "why"),
    [
        pytest.param(
            {100: stick(a4=NAN), 150: stick(a1=NAN), 400: stick(a2=NAN)}, "NaN axes", id="nan"
        ),
        pytest.param(
            {0: stick(a0=float("inf")), 250: stick(a5=-float("inf"))}, "infinite axes", id="inf"
        ),
        pytest.param(
            {120: joy([0.0, 0.0, 1.0, 0.0]), 300: joy([])}, "fewer than 6 axes", id="few-axes"
        ),
        pytest.param(
            {10: stick(a3=NAN), 20: stick(a4=NAN), 30: joy([0.0] * 5)},
            "2 NaN axes, 1 fewer than 6 axes",
            id="mixed",
        ),
    ],
)
def test_unreadable_joy_messages_are_rejected_and_counted(
    bluerov2: CompiledVehicle, tmp_path: Path, changes: dict, why: str
) -> None:
    """Each rejected message is as if it were not there: the command before it holds."""
    path = write_bag(tmp_path / "bad.bag", "ros1", {"/joy": (JOY, _with(SURGE_LOG, changes))})
    source = BagSource(bluerov2, path)
    n = len(changes)
    assert source.summary == (
        f"bag: {n} of 501 /joy messages rejected ({why}), the previous command held"
    )
    assert source.messages == 501 and source.rejected.sum() == n
    kept = [m for i, m in enumerate(SURGE_LOG) if i not in changes]
    clean = BagSource(bluerov2, write_bag(tmp_path / "clean.bag", "ros1", {"/joy": (JOY, kept)}))
    if 0 not in changes:  # the same run as a log without those messages
        assert np.array_equal(source.commands, clean.commands)
    else:  # the first one rejected: thrusters off until the next (time from the first)
        assert not np.any(source.commands[0]) and source.duration == pytest.approx(10.0)
        assert np.array_equal(np.unique(source.commands, axis=0), np.unique(clean.commands, axis=0))


def test_nan_in_an_axis_the_mapping_does_not_read_is_fine(
    bluerov2: CompiledVehicle, tmp_path: Path
) -> None:
    axes = list(REST)
    axes[6] = axes[7] = NAN  # the d-pad: not mapped
    log = _with(SURGE_LOG, {50: joy(axes)})
    source = BagSource(bluerov2, write_bag(tmp_path / "dpad.bag", "ros1", {"/joy": (JOY, log)}))
    assert source.summary is None and not source.rejected.any()


def test_a_log_of_only_unreadable_messages(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    log = [(0.0, stick(a0=NAN)), (0.5, joy([0.0])), (1.0, stick(a1=NAN))]
    path = write_bag(tmp_path / "junk.bag", "ros1", {"/joy": (JOY, log)})
    with bag_error(
        f"{path}: topic /joy: all 3 messages rejected (2 NaN axes, 1 fewer than 6 axes); "
        "nothing to replay"
    ):
        BagSource(bluerov2, path)


def test_replay_says_how_many_were_rejected_at_the_end(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from urblc.cli import main

    log = _with(SURGE_LOG, {100: stick(a4=NAN), 150: stick(a1=NAN), 400: stick(a2=NAN)})
    path = write_bag(tmp_path / "joy.bag", "ros1", {"/joy": (JOY, log)})
    result = CliRunner().invoke(main, ["replay", str(path), "-o", str(tmp_path / "r.csv")])
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        "urblc: bag: 3 of 501 /joy messages rejected (NaN axes), the previous command held\n"
    )
    assert result.stdout.splitlines()[-1] == f"wrote {tmp_path / 'r.csv'} (101 rows)"


# --- long gaps -----------------------------------------------------------------------------


def test_a_million_seconds_between_two_messages(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    """Two messages 10⁶ s apart: 5·10⁷ control periods, sampled by their change points."""
    import time
    import tracemalloc

    from urblc.runtime.simulate import fly

    log = [(0.0, stick(a4=0.8)), (1e6, stick())]
    path = write_bag(tmp_path / "gap.bag", "ros1", {"/joy": (JOY, log)})
    tracemalloc.start()
    started = time.perf_counter()
    source = BagSource(bluerov2, path)
    assert time.perf_counter() - started < 5
    assert tracemalloc.get_traced_memory()[1] < 5_000_000  # not 5·10⁷ samples
    tracemalloc.stop()
    assert source.count == 50_000_001 and source.duration == 1e6
    assert source.held_until(0, 0.02) == 50_000_000  # the integrator strides to the second
    assert np.any(source.command(999_999.98)) and not np.any(source.command(1e6))
    rows: list[float] = []
    flight = fly(bluerov2, source, source.duration, sink=lambda t, *_: rows.append(t),
                 stop=lambda: len(rows) >= 30)  # fmt: skip
    assert flight.stopped_at is not None and rows[:3] == [0.0, 0.1, 0.2]
    with pytest.raises(UrblcError, match=r"^50,000,001 control periods are too many to list"):
        source.commands  # noqa: B018


def test_a_gap_too_long_for_the_run_budget(bluerov2: CompiledVehicle, tmp_path: Path) -> None:
    log = [(0.0, stick()), (3e6, stick())]
    path = write_bag(tmp_path / "long.bag", "ros1", {"/joy": (JOY, log)})
    with bag_error(
        f"{path}: 3e+06 s at a control period of 0.02 s is 1.5e+08 control periods; a run has "
        "at most 100,000,000 (2e+06 s at this period): shorten it or lengthen the control "
        "period"
    ):
        BagSource(bluerov2, path)
    assert BagSource(bluerov2, path, control_period=0.1).count == 30_000_001


# --- messages to commands, for any message stream --------------------------------------------

finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=32)
STREAMS = {
    JOY: st.tuples(
        st.lists(finite_or_not, max_size=10), st.lists(st.integers(0, 1).map(float), max_size=12)
    ),
    RC: st.lists(st.integers(0, 65535).map(float), max_size=18),
    ARRAY: st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=5, max_size=7),
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_message_stream_gives_commands_or_one_bag_error(
    bluerov2: CompiledVehicle, data: st.DataObject
) -> None:
    msgtype = data.draw(st.sampled_from(sorted(STREAMS)))
    m = data.draw(st.integers(0, 12))
    stamps = data.draw(
        st.lists(
            st.one_of(st.integers(0, 2**64 - 1), st.integers(BASE, BASE + 10**16)),
            min_size=m,
            max_size=m,
        )
    )
    payloads = [np.array(p, dtype=float) if msgtype != JOY else tuple(np.array(a) for a in p)
                for p in data.draw(st.lists(STREAMS[msgtype], min_size=m, max_size=m))]  # fmt: skip
    seconds = st.one_of(st.floats(0, 1e7), st.just(0.0), st.floats(allow_nan=True))
    options = {
        "period": data.draw(st.one_of(st.floats(1e-9, 10.0), st.just(0.02), st.floats())),
        "start": data.draw(seconds),
        "end": data.draw(st.none() | seconds),
        "extend": data.draw(seconds),
    }
    try:
        r = replay(bluerov2, msgtype, stamps, payloads, where="x.bag", topic="/t", **options)
    except BagError as err:
        text = str(err)
        assert text.startswith("x.bag: ") and "\n" not in text, text
        return
    assert r.count >= 2 and r.starts[0] == 0 and np.all(np.diff(r.starts) > 0)
    assert r.starts[-1] < r.count and np.all(np.isfinite(r.values))
    assert np.all(np.abs(r.values) <= 1.0) and r.values.shape[1] == 6
    assert len(r.times) == m and (r.summary is None) == (not r.rejected.any())
    if r.summary is not None:
        assert "\n" not in r.summary and r.summary.endswith(", the previous command held")


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    gaps=st.lists(st.integers(0, 3 * 10**8), min_size=1, max_size=30),
    period=st.sampled_from([0.02, 0.01, 0.1, 0.05, 0.013, 1 / 3]),
    trim=st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 2)),
)
def test_change_points_sample_as_every_period_did(
    bluerov2: CompiledVehicle, gaps: list[int], period: float, trim: tuple
) -> None:
    """The per-message change points give each period the command that sampling every
    period (the way replay used to) gives it."""
    stamps = BASE + np.cumsum([0, *gaps])  # [ns], ties included
    span = (stamps[-1] - stamps[0]) / 1e9
    start = trim[0] * span
    end = None if trim[1] == 1 else start + trim[1] * (span - start)  # None: the last message
    extend = trim[2] or 0.1  # (from start to end may be no time)
    values = [np.full(6, (i % 7) / 7.0) for i in range(len(stamps))]
    try:
        r = replay(bluerov2, ARRAY, list(stamps), values, period=period, start=start, end=end,
                   extend=extend)  # fmt: skip
    except BagError as err:  # an end that rounds onto start
        assert f"must be after start {start:g} s" in str(err), err
        return
    ns = stamps - stamps[0]
    k = np.arange(r.count)
    sample_ns = np.round(np.minimum(r.start + k * period, r.end) * 1e9).astype(np.int64)
    every_period = np.array(values)[np.searchsorted(ns, sample_ns, side="right") - 1]
    lengths = np.diff(np.append(r.starts, r.count))
    assert np.array_equal(np.repeat(r.values, lengths, axis=0), every_period)
