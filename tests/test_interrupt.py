"""Ctrl-C and SIGTERM keep the flight flown so far: real processes paced to the wall clock
(a profile and a live controller), and the second signal that aborts, in-process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from urblc.cli import main
from urblc.record.meta import interrupted_line, read_meta

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "link"))
from linkfakes import Controller  # noqa: E402

META = 4  # metadata lines before the header row
STOP_SECONDS = 1.0  # a signalled run is over within this (a process may take longer to exit)


def start(folder: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "urblc.cli", *args],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_rows(proc: subprocess.Popen, target: Path, rows: int, timeout: float = 60) -> None:
    """Poll the streamed temp file until ``rows`` rows are in (never a fixed sleep)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, proc.communicate()
        for temp in target.parent.glob(f".{target.name}.*.tmp"):
            try:
                if temp.read_text().count("\n") >= META + 1 + rows:
                    return
            except FileNotFoundError:
                pass
        time.sleep(0.02)
    proc.kill()
    raise AssertionError(f"no {rows} rows in {timeout} s: {proc.communicate()}")


def stop(proc: subprocess.Popen, signum: int) -> tuple[float, str, str]:
    """Send ``signum``; the seconds until the process ended, its stdout and stderr."""
    sent = time.monotonic()
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=30)
    return time.monotonic() - sent, out, err


def check_partial(target: Path, err: str, signame: str) -> tuple[list[str], float]:
    """The one line naming the file, and the file: metadata, header, rows, the end line."""
    assert "Traceback" not in err, err
    head = f"urblc: stopped by {signame} at t = "
    said = [line for line in err.splitlines() if line.startswith(head)]
    assert len(said) == 1, err
    last = said[0]
    assert last.split(" rows flown so far are in ")[1] in (target.name, str(target)), last
    t_text, rows_text = last[len(head) :].split(" s; the ")
    rows = int(rows_text.split()[0])
    lines = target.read_text().splitlines()
    assert read_meta(target)["vehicle"] == "bluerov2"
    assert lines[META].startswith("time [s],x [m]")
    stopped = float(lines[-1].split()[2])
    assert lines[-1] == interrupted_line(stopped) and f"{stopped:.2f}" == t_text
    data = lines[META + 1 : -1]
    assert len(data) == rows and rows >= 3
    last_row = float(data[-1].split(",")[0])
    assert last_row <= stopped < last_row + 0.1  # every row flown is there
    assert not list(target.parent.glob(".*.tmp"))
    return data, stopped


@pytest.fixture(scope="module")
def forward_rows(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The forward profile's rows, flown in full and not paced."""
    folder = tmp_path_factory.mktemp("full")
    result = CliRunner().invoke(main, ["run", "--profile", "forward", "-o", str(folder / "f.csv")])
    assert result.exit_code == 0, result.output
    return (folder / "f.csv").read_text().splitlines()[META + 1 :]


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_keeps_the_profile_flown_so_far(
    tmp_path: Path, forward_rows: list[str], signum: int, status: int
) -> None:
    target = tmp_path / "forward.csv"
    proc = start(tmp_path, "run", "--profile", "forward", "--realtime", "1", "-o", target.name)
    wait_for_rows(proc, target, 3)
    seconds, out, err = stop(proc, signum)
    assert proc.returncode == status, err
    assert out == ""
    assert err.count("\n") == 1, err  # just the one line
    data, stopped = check_partial(target, err, signal.Signals(signum).name)
    assert stopped < 30  # it did stop: the profile is 60 s long, paced to the wall clock
    assert data == forward_rows[: len(data)]  # the very rows of the run not stopped
    assert seconds < 10, seconds  # the process is gone soon (the run itself: STOP_SECONDS)


class SurgeController(threading.Thread):
    """A controller urblc connects to: hello, one surge demand, then it listens."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.server = Controller()
        self.port = self.server.port
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            peer = self.server.accept(timeout=60)
            peer.hello(name="surge")
            peer.send({"cmd": "demand", "demand": [0.6, 0, 0, 0, 0, 0], "seq": 1})
            peer.sock.settimeout(60)
            while peer.sock.recv(65536):  # the state frames, until urblc hangs up
                pass
        except OSError:
            pass
        except BaseException as err:  # pragma: no cover - shown by the test
            self.error = err
        finally:
            self.server.close()


def test_ctrl_c_keeps_a_live_flight(tmp_path: Path) -> None:
    controller = SurgeController()
    controller.start()
    target = tmp_path / "live.csv"
    url = f"tcp://127.0.0.1:{controller.port}"
    proc = start(tmp_path, "run", "--control", url, "--duration", "60", "-o", target.name)
    wait_for_rows(proc, target, 15)
    seconds, out, err = stop(proc, signal.SIGINT)
    assert proc.returncode == 130, err
    assert out == ""
    data, stopped = check_partial(target, err, "SIGINT")
    assert 1.4 <= stopped < 30
    command = np.array([float(v) for v in data[-1].split(",")[17::5]])  # t1 ... t6
    assert np.any(command != 0)  # the controller's demand was flown
    assert seconds < 10, seconds
    controller.join(timeout=10)
    assert controller.error is None


# --- in-process: the signal arrives at a chosen row -------------------------------------------


@pytest.fixture
def signal_at_row(monkeypatch: pytest.MonkeyPatch) -> Iterator[list]:
    """``plan.extend([row, signum, ...])``: at that row the process sends itself the signals;
    ``plan`` then ends with the seconds the run took to end after them."""
    import urblc.runtime.simulate as runtime

    plan: list = []
    fly = runtime.fly

    def fly_signalled(*args, sink, **kwargs):
        given = [0]
        sent: list[float] = []

        def rows(t, q, y, u):
            sink(t, q, y, u)
            given[0] += 1
            if plan and given[0] == plan[0]:
                sent.append(time.monotonic())
                for signum in plan[1:]:
                    os.kill(os.getpid(), signum)

        try:
            return fly(*args, sink=rows, **kwargs)
        finally:
            plan.append(time.monotonic() - sent[0])

    monkeypatch.setattr(runtime, "fly", fly_signalled)
    yield plan


def test_one_signal_stops_within_a_step(tmp_path: Path, signal_at_row: list) -> None:
    signal_at_row.extend([5, signal.SIGINT])
    target = tmp_path / "yaw.csv"
    result = CliRunner().invoke(main, ["run", "--profile", "yaw", "-o", str(target)])
    assert signal_at_row[-1] < STOP_SECONDS  # the run ended this long after the signal
    assert result.exit_code == 130, result.output
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1
    data, stopped = check_partial(target, result.stderr, "SIGINT")
    assert len(data) >= 6 and stopped < 2  # the rows of the step in hand, then no more
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_second_signal_aborts_and_leaves_nothing(
    tmp_path: Path, signal_at_row: list, signum: int, status: int
) -> None:
    signal_at_row.extend([5, signal.SIGINT, signum])
    target = tmp_path / "yaw.csv"
    result = CliRunner().invoke(main, ["run", "--profile", "yaw", "-o", str(target)])
    assert result.exit_code == status, result.output
    assert result.stderr == f"urblc: aborted; nothing written to {target}\n"
    assert list(tmp_path.iterdir()) == []  # no CSV, no temp file
