"""Live ROS 1 tests: a real roscore, the bridge under the system python, urblc on the link.

One roscore and one bridge (server mode, the paper's direction) serve the whole module.
Every process runs in its own session and is stopped in ``finally`` (SIGINT, then
SIGKILL to its group and to anything roscore spawned), and every wait is bounded.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
import xmlrpc.client
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import urblc.link.protocol
import urblc.link.ros_bridge

ROSCORE = Path("/usr/bin/roscore")
SYSTEM_PYTHON = "/usr/bin/python3"  # Debian's rospy lives here, not in this interpreter
BRIDGE = str(Path(urblc.link.ros_bridge.__file__).resolve())
URBLC = [sys.executable, "-c", "import sys; from urblc.cli import main; sys.exit(main())"]

pytestmark = [
    pytest.mark.ros,
    pytest.mark.skipif(
        not ROSCORE.exists(),
        reason="ROS 1 is not installed (/usr/bin/roscore missing; .ci/run installs ros-core)",
    ),
]

# The bundled BlueROV2's joystick is the xbox preset: axis 1 = left stick up/down (heave),
# axis 4 = right stick up/down (surge), +1 = up/forward; the triggers (2, 5) rest at +1.
JOY_AXES = [0.0, 0.0, 1.0, 0.0, 0.8, 1.0, 0.0, 0.0]
JOY_MSG = f"{{header: {{stamp: now}}, axes: {JOY_AXES}, buttons: {[0] * 11}}}"
LIVE_SECONDS = 8.0

# Under the system python: collects /odom (and /tf) until SIGINT, then writes JSON.
PROBE = r"""
import json, sys, time
import rospy
from nav_msgs.msg import Odometry
rospy.init_node("odom_probe", anonymous=True)
odom, tf = [], [0]
def on_odom(m):
    p = m.pose.pose.position
    odom.append([time.monotonic(), m.header.frame_id, m.child_frame_id, p.x, p.y, p.z,
                 m.twist.twist.linear.x])
rospy.Subscriber("/odom", Odometry, on_odom, queue_size=1000)
try:
    from tf2_msgs.msg import TFMessage
    rospy.Subscriber("/tf", TFMessage, lambda m: tf.__setitem__(0, tf[0] + 1))
    has_tf = True
except ImportError:
    has_tf = False
end = time.monotonic() + 90
while not rospy.is_shutdown() and time.monotonic() < end:
    time.sleep(0.02)
with open(sys.argv[1], "w") as f:
    json.dump({"odom": odom, "tf": tf[0], "has_tf": has_tf}, f)
"""

# Under the system python: collects /clock and the stamps of /odom until SIGINT.
CLOCK_PROBE = r"""
import json, sys, time
import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
rospy.init_node("clock_probe", anonymous=True)
clock, odom = [], []
rospy.Subscriber("/clock", Clock, lambda m: clock.append([m.clock.secs, m.clock.nsecs]),
                 queue_size=1000)
rospy.Subscriber("/odom", Odometry, lambda m: odom.append(
    [m.header.stamp.secs, m.header.stamp.nsecs, m.pose.pose.position.x]), queue_size=1000)
end = time.monotonic() + 90
while not rospy.is_shutdown() and time.monotonic() < end:
    time.sleep(0.02)
with open(sys.argv[1], "w") as f:
    json.dump({"clock": clock, "odom": odom}, f)
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int) -> bool:
    """Whether something listens on TCP ``port`` (from /proc, without connecting)."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[3] == "0A" and int(fields[1].rsplit(":", 1)[1], 16) == port:
                return True
    return False


def _started(pid: int) -> str | None:
    """A live process's start time (to tell it from a later one with the same id)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return None if fields[0] in "ZX" else fields[19]


def children(pid: int) -> list[tuple[int, str | None]]:
    """All descendants of ``pid`` with their start times (roslaunch puts rosmaster and
    rosout in process groups of their own, so killing roscore's group misses them)."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            parents.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            out.append((child, _started(child)))
            todo.append(child)
    return out


def wait_for(predicate, timeout: float, what: str, proc=None, log=None) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        if proc is not None and proc.poll() is not None:
            break
        time.sleep(0.05)
    tail = log.read_text()[-2000:] if log is not None and log.exists() else ""
    raise AssertionError(f"timed out after {timeout} s waiting for {what}\n{tail}")


class Procs:
    """Processes of a test, each in its own session, logged to files, all stopped at the end."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.running: list[tuple[subprocess.Popen, Path]] = []

    def start(self, name: str, argv: list[str], env: dict, cwd: Path | None = None):
        log = self.folder / f"{name}.log"
        with open(log, "ab") as out:
            proc = subprocess.Popen(
                argv,
                env=env,
                cwd=cwd or self.folder,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.running.append((proc, log))
        return proc, log

    def stop(self, proc: subprocess.Popen, grace: float = 8.0) -> None:
        """SIGINT (ROS tools finish their files on it) to it and everything it started,
        wait for all of them to end, then SIGKILL whatever is left."""
        kin = children(proc.pid) if proc.poll() is None else []

        def left() -> list[int]:
            return [pid for pid, started in kin if started and _started(pid) == started]

        if proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGINT)
        end = time.monotonic() + grace
        while (proc.poll() is None or left()) and time.monotonic() < end:
            time.sleep(0.05)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)  # what is left of its session
        for pid in left():  # and its descendants in sessions of their own
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=5)
        self.running = [(p, log) for p, log in self.running if p is not proc]

    def stop_all(self) -> None:
        for proc, _log in reversed(list(self.running)):
            self.stop(proc)


@dataclass
class Ros:
    """A running roscore and bridge."""

    env: dict
    folder: Path
    master: str
    bridge_port: int
    bridge_log: Path
    procs: Procs

    def start(self, name: str, argv: list[str], cwd: Path | None = None):
        return self.procs.start(name, argv, self.env, cwd)

    def flowing(self, topic: str, timeout: float = 15.0) -> None:
        """Wait until ``topic`` carries messages (rostopic echo -n 1)."""
        out = subprocess.run(
            ["rostopic", "echo", "-n", "1", "--noarr", topic],
            env=self.env,
            capture_output=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )
        assert out.returncode == 0, out.stderr.decode()[-1000:]

    def subscribed(self, topic: str, node_prefix: str) -> bool:
        """Whether a node whose name starts with ``node_prefix`` subscribes to ``topic``."""
        master = xmlrpc.client.ServerProxy(self.master)
        _code, _msg, (_pubs, subs, _srvs) = master.getSystemState("/urblc_test")
        return any(t == topic and any(n.startswith(node_prefix) for n in ns) for t, ns in subs)

    def probe(self, name: str, out: Path):
        script = self.folder / "odom_probe.py"
        script.write_text(PROBE)
        proc, log = self.start(name, [SYSTEM_PYTHON, str(script), str(out)])
        wait_for(lambda: self.subscribed("/odom", "/odom_probe"), 15, "the odom probe", proc, log)
        return proc

    def read_probe(self, proc, out: Path) -> dict:
        self.procs.stop(proc)
        assert out.exists(), "the odom probe wrote nothing"
        return json.loads(out.read_text())

    def fly(self, folder: Path, seconds: float) -> subprocess.CompletedProcess:
        """``urblc run`` connected to the bridge, paced to the wall clock."""
        url = f"tcp://127.0.0.1:{self.bridge_port}"
        argv = ["run", "--control", url, "--realtime", "1", "--duration", str(seconds)]
        return subprocess.run(
            [*URBLC, *argv, "-o", str(folder / "out.csv")],
            cwd=folder,
            capture_output=True,
            text=True,
            timeout=seconds + 45,
            stdin=subprocess.DEVNULL,
        )


@pytest.fixture(scope="module")
def ros(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ros")
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "ROS_"))}
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=str(folder / "home"),
        ROS_LOG_DIR=str(folder / "log"),
        PATH="/usr/bin:" + env.get("PATH", "/bin"),  # rostopic etc. before pyenv's shims
    )
    procs = Procs(folder)
    try:
        core, core_log = procs.start("roscore", [str(ROSCORE), "-p", str(port)], env)
        master = f"http://127.0.0.1:{port}"

        def master_up() -> bool:
            try:
                xmlrpc.client.ServerProxy(master).getPid("/urblc_test")
            except OSError:
                return False
            return True

        wait_for(master_up, 20, "roscore", core, core_log)
        bridge_port = free_port()
        bridge, bridge_log = procs.start(
            "bridge", [SYSTEM_PYTHON, BRIDGE, f"_port:={bridge_port}"], env
        )
        wait_for(lambda: listening(bridge_port), 20, "the bridge to listen", bridge, bridge_log)
        yield Ros(env, folder, master, bridge_port, bridge_log, procs)
        assert bridge.poll() is None, "the bridge died:\n" + bridge_log.read_text()[-2000:]
    finally:
        procs.stop_all()


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = [row for row in csv.reader(f) if row and not row[0].startswith("#")]
    table = np.array(rows[1:], dtype=float)
    return {name.split(" ")[0]: table[:, i] for i, name in enumerate(rows[0])}


def onset(data: dict[str, np.ndarray]) -> float:
    """Time of the first row with a horizontal thruster commanded [s]."""
    moving = np.flatnonzero(np.abs(data["t1_command"]) > 1e-6)
    assert moving.size, "no thruster was ever commanded"
    return float(data["time"][moving[0]])


# --- the bridge's ROS side against a fake simulator (needs no urblc CLI) --------------------


def test_bridge_relays_demand_and_publishes_odometry_for_a_fake_simulator(ros):
    folder = ros.folder / "fake"
    folder.mkdir()
    probe = ros.probe("fake-probe", folder / "odom.json")
    pub, _ = ros.start(
        "demand-pub",
        [
            "rostopic",
            "pub",
            "-r",
            "20",
            "/demand",
            "geometry_msgs/Twist",
            "{linear: {x: 2.0, z: -0.25}, angular: {z: 0.5}}",
        ],
    )
    try:
        ros.flowing("/demand")
        reader = urblc.link.protocol.FrameReader()
        got: list[dict] = []
        with socket.create_connection(("127.0.0.1", ros.bridge_port), timeout=5) as sim:
            sim.sendall(
                b'{"urblc":1,"hello":"simulator","vehicle":"fake","thrusters":["a"],'
                b'"control_period":0.02}\n'
            )
            sim.settimeout(0.05)
            end = time.monotonic() + 2.0
            i = 0
            while time.monotonic() < end:
                state = {
                    "state": i * 0.02,
                    "position": [0.01 * i, 0.0, 0.0],
                    "orientation": [0.0, 0.0, 0.0, 1.0],
                    "linear": [0.5, 0.0, 0.0],
                    "angular": [0.0, 0.0, 0.0],
                    "thrust": [0.0],
                    "seq": None,
                }
                sim.sendall(json.dumps(state).encode() + b"\n")
                if i % 10 == 5:  # garbage between good frames: logged and ignored
                    sim.sendall(b'not json\n{"state": 1, "position": "here"}\n')
                i += 1
                with contextlib.suppress(TimeoutError):
                    got += [f for f in reader.feed(sim.recv(65536)) if isinstance(f, dict)]
                time.sleep(0.02)
    finally:
        ros.procs.stop(pub)
    result = ros.read_probe(probe, folder / "odom.json")
    assert got[0] == {"urblc": 1, "hello": "controller", "name": "ros_bridge"}
    demands = [f for f in got if f.get("cmd") == "demand"]
    assert len(demands) >= 20, got[:5]  # published at 20 Hz and re-sent at 20 Hz
    assert demands[-1]["demand"] == [1.0, 0.0, -0.25, 0.0, 0.0, 0.5]  # surge clipped to 1
    odom = result["odom"]
    assert len(odom) >= 30, f"{len(odom)} odometry messages in 2 s of 50 Hz states"
    assert {(o[1], o[2]) for o in odom} == {("world", "base_link")}
    assert all(abs(o[3] * 100 - round(o[3] * 100)) < 1e-9 for o in odom)  # only good frames
    if result["has_tf"]:
        assert result["tf"] >= 30
    log = ros.bridge_log.read_text()
    assert "frame is not JSON" in log and "bad state frame" in log


def test_bridge_publishes_the_simulated_time_on_clock(ros):
    """/clock carries each state's simulated time (here 5x the wall clock's pace), and
    /odom is stamped with it, so nodes with /use_sim_time follow the simulation."""
    folder = ros.folder / "clock"
    folder.mkdir()
    script = folder / "clock_probe.py"
    script.write_text(CLOCK_PROBE)
    out = folder / "clock.json"
    probe, log = ros.start("clock-probe", [SYSTEM_PYTHON, str(script), str(out)])
    wait_for(lambda: ros.subscribed("/clock", "/clock_probe"), 15, "the clock probe", probe, log)
    sent = [(i * 100_000_000 + 7) for i in range(60)]  # [ns] 0.1 s of simulation a frame
    with socket.create_connection(("127.0.0.1", ros.bridge_port), timeout=5) as sim:
        sim.sendall(
            b'{"urblc":1,"hello":"simulator","vehicle":"fake","thrusters":["a"],'
            b'"control_period":0.1}\n'
        )
        for i, ns in enumerate(sent):
            state = {
                "state": ns / 1e9,
                "position": [0.5 * i, 0.0, 0.0],
                "orientation": [0.0, 0.0, 0.0, 1.0],
                "linear": [0.5, 0.0, 0.0],
                "angular": [0.0, 0.0, 0.0],
                "thrust": [0.0],
                "seq": None,
            }
            sim.sendall(json.dumps(state).encode() + b"\n")
            time.sleep(0.02)  # 50 frames a wall second: 5 simulated seconds each second
        time.sleep(0.5)
    result = ros.read_probe(probe, out)
    clock = [sec * 10**9 + nsec for sec, nsec in result["clock"]]
    assert len(clock) >= 30, f"{len(clock)} /clock messages for {len(sent)} states"
    assert set(clock) <= set(sent), "a /clock time that no state had"
    assert clock == sorted(clock) and len(set(clock)) == len(clock)
    stamps = {sec * 10**9 + nsec: x for sec, nsec, x in result["odom"]}
    assert set(stamps) <= set(sent) and len(stamps) >= 30
    for ns, x in stamps.items():  # each odometry is stamped with its own state's time
        assert x == 0.5 * sent.index(ns)


# --- urblc run --control against the bridge ---------------------------------------------------


@dataclass
class Live:
    run: subprocess.CompletedProcess
    folder: Path
    probe: dict
    bag: Path


@pytest.fixture(scope="module")
def live(ros):
    """Fly LIVE_SECONDS on the right stick through ROS, recording /joy into a bag."""
    folder = ros.folder / "live"
    folder.mkdir()
    probe = ros.probe("live-probe", folder / "odom.json")
    pub, _ = ros.start(
        "joy-pub", ["rostopic", "pub", "-s", "-r", "20", "/joy", "sensor_msgs/Joy", JOY_MSG]
    )
    try:
        ros.flowing("/joy")
        rec, rec_log = ros.start("rosbag", ["rosbag", "record", "-O", "joy.bag", "/joy"], folder)
        try:
            wait_for(lambda: ros.subscribed("/joy", "/record"), 15, "rosbag record", rec, rec_log)
            time.sleep(0.3)  # its connection to the publisher
            run = ros.fly(folder, LIVE_SECONDS)
        finally:
            ros.procs.stop(rec)  # SIGINT: rosbag closes joy.bag
    finally:
        ros.procs.stop(pub)
    yield Live(run, folder, ros.read_probe(probe, folder / "odom.json"), folder / "joy.bag")


def ran(run: subprocess.CompletedProcess, what: str) -> None:
    assert run.returncode == 0, (
        f"{what} failed (exit {run.returncode}):\n{run.stdout[-1500:]}\n{run.stderr[-1500:]}"
    )


def test_joystick_through_ros_flies_forward_and_odometry_follows(live):
    ran(live.run, "urblc run --control")
    data = read_csv(live.folder / "out.csv")
    assert data["time"][-1] == pytest.approx(LIVE_SECONDS)
    x, y = data["x"][-1], data["y"][-1]
    assert x > 0.5 and x > abs(y), f"ended at x={x:.3f} m, y={y:.3f} m"
    odom = live.probe["odom"]
    assert len(odom) >= 10 * LIVE_SECONDS, f"only {len(odom)} odometry messages"
    assert {(o[1], o[2]) for o in odom} == {("world", "base_link")}
    speed = max(abs(data["u"]))
    assert odom[-1][3] == pytest.approx(x, abs=0.05 + speed * 0.1)  # the last state sent
    assert max(o[6] for o in odom) > 0.1  # body-frame surge speed in the twist
    if live.probe["has_tf"]:
        assert live.probe["tf"] >= 10 * LIVE_SECONDS


def test_recorded_joystick_bag_replays_like_the_live_run(live):
    ran(live.run, "urblc run --control")
    assert live.bag.exists(), "rosbag record left no joy.bag"
    replay = subprocess.run(
        [*URBLC, "replay", str(live.bag), "--topic", "/joy", "-o", "replay.csv"],
        cwd=live.folder,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    ran(replay, "urblc replay")
    a = read_csv(live.folder / "out.csv")
    b = read_csv(live.folder / "replay.csv")
    t_a, t_b = onset(a), onset(b)
    window = min(a["time"][-1] - t_a, b["time"][-1] - t_b)
    assert window > 0.5 * LIVE_SECONDS, f"only {window:.2f} s of commanded time to compare"

    def travel(d, t0):
        return np.interp(t0 + window, d["time"], d["x"]) - np.interp(t0, d["time"], d["x"])

    dx_a, dx_b = travel(a, t_a), travel(b, t_b)
    assert dx_a > 0.5 and dx_b > 0.5
    assert abs(np.interp(t_b + window, b["time"], b["y"])) < dx_b  # forward, not sideways
    # The stick is constant, so the two runs differ only in when the command took hold
    # relative to each CSV's onset row. Each onset is seen to within one output period
    # (a row) and sampled to within a control period; the live link adds its own timing
    # jitter, which shows in the spread of the state frames' arrival times over the link
    # (the largest gap beyond one control period). Distance error = speed x time error.
    period = float(np.median(np.diff(a["time"])))
    control = 0.02  # [s] the bundled BlueROV2's control period
    arrivals = np.array([o[0] for o in live.probe["odom"]])
    jitter = max(0.0, float(np.max(np.diff(arrivals))) - control)
    speed = max(abs(a["u"]).max(), abs(b["u"]).max())
    tolerance = speed * (2 * period + 2 * control + jitter) + 0.02
    assert abs(dx_a - dx_b) <= tolerance, (
        f"live {dx_a:.3f} m vs replay {dx_b:.3f} m in {window:.2f} s "
        f"(tolerance {tolerance:.3f} m from jitter {jitter * 1000:.0f} ms)"
    )


@pytest.mark.parametrize(
    ("topic", "kind", "message", "axis", "sign"),
    [
        ("/demand", "geometry_msgs/Twist", "{linear: {x: -0.5}}", "x", -1),
        (
            "/thruster_commands",
            "std_msgs/Float64MultiArray",
            "{data: [0.0, 0.0, 0.0, 0.0, -0.5, -0.5]}",  # the vertical pair, down
            "z",
            -1,
        ),
    ],
    ids=["demand", "thrusters"],
)
def test_demand_and_thruster_commands_fly_and_publish_odometry(
    ros, topic, kind, message, axis, sign
):
    folder = ros.folder / topic.strip("/")
    folder.mkdir()
    probe = ros.probe(f"{topic.strip('/')}-probe", folder / "odom.json")
    pub, _ = ros.start(
        f"{topic.strip('/')}-pub", ["rostopic", "pub", "-r", "20", topic, kind, message]
    )
    try:
        ros.flowing(topic)  # the bridge now holds this, not an earlier test's command
        time.sleep(0.2)
        run = ros.fly(folder, 2.0)
    finally:
        ros.procs.stop(pub)
    result = ros.read_probe(probe, folder / "odom.json")
    ran(run, "urblc run --control")
    data = read_csv(folder / "out.csv")
    end = {key: data[key][-1] - data[key][0] for key in ("x", "y", "z")}
    others = max(abs(v) for key, v in end.items() if key != axis)
    assert sign * end[axis] > 0.3 and abs(end[axis]) > others, f"ended at {end} m"
    odom = result["odom"]
    assert len(odom) >= 30, f"only {len(odom)} odometry messages"
    column = {"x": 3, "y": 4, "z": 5}[axis]
    assert sign * (odom[-1][column] - odom[0][column]) > 0.2
