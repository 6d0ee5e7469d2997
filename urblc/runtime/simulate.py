"""The run loop: command source -> Rosenbrock-W integration -> rows (streamed or held)."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import SimulationError
from urblc.limits import MAX_PERIOD, MIN_PERIOD
from urblc.runtime.commands import CommandSource
from urblc.runtime.dynamics import System
from urblc.runtime.integrator import Stepper


@dataclass(frozen=True)
class Trajectory:
    """States sampled every output period (row k at time[k])."""

    time: np.ndarray  # [s]
    q: np.ndarray  # rows of Pinocchio q
    y: np.ndarray  # rows of [v, motor currents, lagged voltages]
    command: np.ndarray  # per-thruster u held from time[k] on (the last row: up to it)
    steps: int  # integrator steps taken


@dataclass(frozen=True)
class Timing:
    """How a run is sampled [s] and how accurately it is integrated.

    Commands are sampled and held for ``control_period``; a CSV row is written every
    ``output_period`` (a multiple of it). The integrator takes steps of at most ``step``,
    shortened where the command changes or a row is due. With ``tolerance`` > 0 the step
    adapts (halving / doubling) so that each step's error estimate stays below
    ``tolerance`` (metres, radians, m/s and rad/s; the lagged voltage in units of the
    supply); with ``tolerance`` = 0 every step is exactly ``step``.
    """

    step: float
    control_period: float
    output_period: float
    tolerance: float = 0.0

    @classmethod
    def for_vehicle(
        cls,
        vehicle: CompiledVehicle,
        step: float | None = None,
        control_period: float | None = None,
        output_period: float | None = None,
        tolerance: float | None = None,
    ) -> Timing:
        """Vehicle defaults overridden by what is given; checked."""
        if tolerance == 0 and step is None:
            raise SimulationError(
                "fixed steps (tolerance 0) need an explicit step; the vehicle's "
                f"{vehicle.run.step} s is its largest adaptive step"
            )
        timing = cls(
            step if step is not None else vehicle.run.step,
            control_period if control_period is not None else vehicle.run.control_period,
            output_period if output_period is not None else vehicle.run.output_period,
            tolerance if tolerance is not None else vehicle.run.tolerance,
        )
        for name, value in (
            ("step", timing.step),
            ("control period", timing.control_period),
            ("output period", timing.output_period),
        ):
            if not (value > 0 and math.isfinite(value)):
                raise SimulationError(f"{name} must be a positive number of seconds, got {value}")
            if not MIN_PERIOD <= value <= MAX_PERIOD:  # as the overlay's simulation keys
                raise SimulationError(
                    f"{name} must be between {MIN_PERIOD:g} and {MAX_PERIOD:g} s, got {value:g}"
                )
        if not (timing.tolerance >= 0 and math.isfinite(timing.tolerance)):
            raise SimulationError(f"tolerance must be 0 or positive, got {timing.tolerance}")
        if _ratio(timing.output_period, timing.control_period) is None:
            raise SimulationError(
                f"output period {timing.output_period} s must be a multiple of the control "
                f"period {timing.control_period} s"
            )
        return timing


def _ratio(big: float, small: float) -> int | None:
    r = big / small
    k = round(r)
    return k if k >= 1 and abs(r - k) <= 1e-9 * r else None


MAX_PERIODS = 10**8  # control periods a run may have
MAX_ROWS_IN_MEMORY = 10**7  # rows ``simulate`` holds (a streamed run writes them instead)


@dataclass(frozen=True)
class Plan:
    """How a run is cut, computed without allocating: control periods and output rows.

    Row r is at control period ``min(r · per_output, periods)``: every output period from
    0, then the end.
    """

    periods: int
    per_output: int
    period: float  # [s] the control period

    @property
    def rows(self) -> int:
        """Output rows, both ends included."""
        return -(-self.periods // self.per_output) + 1

    def row_period(self, r: int) -> int:
        """The control period row r is at."""
        return min(r * self.per_output, self.periods)

    def rows_until(self, k: int) -> int:
        """How many rows are at or before control period k."""
        return self.rows if k >= self.periods else k // self.per_output + 1


def control_periods(duration: float, period: float) -> int:
    """Control periods of a run of ``duration`` [s], the last maybe partial; at most MAX_PERIODS.

    Computed without allocating: a run too long for the budget is refused up front.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise SimulationError(f"duration must be a positive number of seconds, got {duration}")
    ratio = duration / period - 1e-9
    if not ratio < MAX_PERIODS:  # also an infinite ratio (a period of 1e-320 s)
        raise SimulationError(
            f"{duration:g} s at a control period of {period:g} s is {ratio:.3g} control "
            f"periods; a run has at most {MAX_PERIODS:,} ({MAX_PERIODS * period:g} s at "
            "this period): shorten it or lengthen the control period"
        )
    return max(1, math.ceil(ratio))


def plan(duration: float, timing: Timing) -> Plan:
    """The run's control periods and rows (``control_periods`` checks its length)."""
    period = timing.control_period
    periods = control_periods(duration, period)
    return Plan(periods, _ratio(timing.output_period, period) or 1, period)


class _Integrator:
    """Advances a state over intervals with a held command: fixed or adaptive steps.

    Rows due inside a step are interpolated (dense output): the configuration along the
    step's own path, ``integrate(q_n, θ·tangent)`` (a constant twist: exact for a steady
    screw motion, and unambiguous however far the step turns), the rest linearly. The
    step controller bounds the interpolation error with the step's own (its estimate is
    the first-order solution's error, of the same order as the linear interpolant's).
    """

    MIN_STEP = 1e-7  # [s] below this the run is declared diverged

    def __init__(self, system: System, timing: Timing) -> None:
        self.system = system
        self.stepper = Stepper(system, timing.step, timing.tolerance or 1.0)
        self.h_max = timing.step
        self.adaptive = timing.tolerance > 0
        # adaptive: start small, at a power-of-two fraction of the largest step, so that
        # doubling reaches it exactly
        self.h = timing.step / 2 ** max(0, math.ceil(math.log2(timing.step / 1e-3)))
        if not self.adaptive:
            self.h = timing.step
        self.steps = 0
        self.rejected = 0
        self.stopped_at: float | None = None

    def advance(self, q, y, u, t0: float, t1: float, due: range, row_time, emit, stop=None):
        """Integrate from t0 to t1 with u held; ``emit(r, t, q, y)`` for each row r in ``due``.

        Row r is at time ``row_time(r)`` (within [t0, t1]). With ``stop`` (a function),
        it is asked before every step; when it says yes, integration ends where it is and
        ``stopped_at`` holds that time.
        """
        step = self.stepper.step_with_error
        integrate = self.system.integrate
        t = t0
        r, r_end = due.start, due.stop
        tau = row_time(r) if r < r_end else math.inf
        while t1 - t > 1e-12 * max(1.0, t1):
            if stop is not None and stop():
                self.stopped_at = t
                return q, y
            last = t1 - t <= self.h * (1 + 1e-9)
            h = t1 - t if last else self.h
            q1, y1, err, tangent = step(q, y, u, h, self.adaptive)
            if self.adaptive and not err <= 1.0:  # also catches NaN
                self.rejected += 1
                self.h = min(self.h, h) / 2
                if self.h < self.MIN_STEP:
                    raise SimulationError(
                        f"the simulation diverged at t = {t:.6f} s (step below "
                        f"{self.MIN_STEP} s); check the vehicle's parameters"
                    )
                continue
            t_next = t1 if last else t + h
            while tau <= t_next + 1e-9 * h:
                if abs(tau - t_next) <= 1e-9 * h:
                    emit(r, tau, q1, y1)
                else:
                    theta = (tau - t) / h
                    emit(r, tau, integrate(q, theta * tangent), y + theta * (y1 - y))
                r += 1
                tau = row_time(r) if r < r_end else math.inf
            q, y, t = q1, y1, t_next
            self.steps += 1
            if self.adaptive and err < 0.2 and not last and self.h * 2 <= self.h_max * (1 + 1e-9):
                self.h *= 2  # the estimate scales with h²: doubling keeps it below 0.8
        return q, y


ENGINES = ("compiled", "numpy")
# Where the compiled engine pays: starting it costs about 0.5 s once per process (importing
# numba and loading the cached machine code), a numpy step 0.15 to 0.7 ms (near the surface)
# and a compiled one about 1 µs, so from a few thousand steps on. The error control keeps
# steps well below the largest (600 s of the default BlueROV2, largest step 1 s, take 8474:
# numpy 6 s, compiled 0.8 s with its start), so a run of at least 300 largest steps, or at
# once when numba is already loaded (a batch, a sweep, a script that flies many runs).
COMPILED_FROM_STEPS = 300


def worth_compiling(timing: Timing, cut: Plan) -> bool:
    """Whether the compiled engine is likely the faster one for a run of this plan."""
    if "numba" in sys.modules:
        return True
    return cut.periods * cut.period / timing.step >= COMPILED_FROM_STEPS


def compiled_kit(system: System, timing: Timing, cut: Plan | None, engine: str | None):
    """The compiled engine's kit for a run of this system, or None: fly it with numpy.

    ``engine`` "numpy" or "compiled" asks for one; None takes the compiled one where it
    can fly this system and is worth starting (``worth_compiling``; a batch, ``cut`` None,
    always is), unless the environment's URBLC_ENGINE says "numpy".
    """
    if engine is not None and engine not in ENGINES:
        raise SimulationError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "numpy":
        return None
    from urblc.runtime.compiled import build

    if engine is None and not (build.wanted() and (cut is None or worth_compiling(timing, cut))):
        return None
    if not build.numba_available():
        if engine is None:
            return None
        raise SimulationError("the compiled engine needs numba (pip install numba)")
    kit = build.kit(system, timing.tolerance or 1.0)
    if kit is None and engine == "compiled":
        raise SimulationError(
            f"the compiled engine cannot fly {system.vehicle.name}: one of its force models "
            "has no compiled kernels (ForceModel.compiled)"
        )
    return kit


def make_integrator(system: System, timing: Timing, cut: Plan, engine: str | None = None):
    """The integrator for a run: compiled or numpy, as ``compiled_kit`` chooses."""
    kit = compiled_kit(system, timing, cut, engine)
    if kit is not None:
        from urblc.runtime.compiled.integrator import CompiledIntegrator

        return CompiledIntegrator(system, timing, cut, kit)
    return _Integrator(system, timing)


_PACE_SLICE = 0.05  # [s] a paced run that may be stopped sleeps at most this long at once

RowSink = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]
"""Receives the rows of a run in order: ``sink(t, q, y, u)`` (copies it may keep)."""


@dataclass(frozen=True)
class Flight:
    """What a run streamed to its sink did."""

    rows: int  # rows given to the sink
    steps: int  # integrator steps taken
    time: float  # [s] the last row's time
    q: np.ndarray  # Pinocchio q of the last row
    stopped_at: float | None = None  # [s] simulated time where ``stop`` ended the run


def fly(
    vehicle: CompiledVehicle,
    source: CommandSource,
    duration: float,
    timing: Timing | None = None,
    system: System | None = None,
    position: np.ndarray | None = None,
    rpy: np.ndarray | None = None,
    realtime: float | None = None,
    *,
    sink: RowSink,
    stop: Callable[[], bool] | None = None,
    engine: str | None = None,
) -> Flight:
    """Fly ``vehicle`` as ``simulate`` does, giving each row to ``sink`` as soon as it is final.

    Memory does not grow with ``duration``. ``stop``: asked before every integrator step
    and while pacing; when it answers true, the run ends there (the rows flown so far have
    all reached the sink) and ``Flight.stopped_at`` says when (the compiled engine asks
    it every ``urblc.runtime.compiled.integrator.STRIDE`` steps). ``engine``: see
    ``make_integrator``.
    """
    timing = timing or Timing.for_vehicle(vehicle)
    cut = plan(duration, timing)
    if realtime is not None and not (realtime > 0 and math.isfinite(realtime)):
        raise SimulationError(f"the real-time factor must be a positive number, got {realtime}")
    system = system or System(vehicle)
    q, y = system.initial_state(
        vehicle.run.initial_position if position is None else position,
        vehicle.run.initial_rpy if rpy is None else rpy,
    )
    period = timing.control_period
    periods, rows = cut.periods, cut.rows

    def row_time(r: int) -> float:
        return cut.row_period(r) * period

    integrator = make_integrator(system, timing, cut, engine)
    held = getattr(source, "held_until", None)
    observe = getattr(source, "observe", None)
    wall_start = time.monotonic()

    def pace(t: float) -> None:
        """Wait until the wall clock reaches simulated time t (asking ``stop`` meanwhile)."""
        assert realtime is not None
        while True:
            lag = wall_start + t / realtime - time.monotonic()
            if lag <= 0 or (stop is not None and stop()):
                return
            time.sleep(min(lag, _PACE_SLICE) if stop is not None else lag)

    # the last row given: its command may still change (the command read at its time)
    last: list = [0.0, q.copy(), y.copy(), None]
    given = 0

    def emit(r: int, t: float, q_row: np.ndarray, y_row: np.ndarray) -> None:
        nonlocal given
        if realtime is not None and t < t_interval_end:
            pace(t)  # rows inside a stride over unchanged commands: one at a time
        sink(*last)
        given += 1
        last[:] = [t, q_row.copy(), y_row.copy(), np.array(u, dtype=float)]

    u = source.command(0.0)
    last[3] = np.array(u, dtype=float)
    row, k = 1, 0
    t_interval_end = 0.0
    upcoming: np.ndarray | None = None  # the next period's command, if already read
    while k < periods:
        u = upcoming if upcoming is not None else source.command(k * period)
        upcoming = None
        system.set_time(k * period)  # a current time series is sampled like the commands
        end = k + 1
        if held is not None and not system.time_varying:
            end = max(min(periods, held(k, period)), k + 1)
        due = range(row, cut.rows_until(end))
        t_interval_end = end * period
        q, y = integrator.advance(q, y, u, k * period, end * period, due, row_time, emit, stop)
        row = given + 1  # rows so far, the last one included
        if integrator.stopped_at is not None:
            break
        if not np.all(np.isfinite(y)):
            raise SimulationError(
                f"the simulation diverged before t = {end * period:.3f} s; try a smaller step"
            )
        if observe is not None:
            observe(end * period, q, y, system.thruster_outputs(q, y)["thrust"])
        if realtime is not None:
            pace(end * period)
            if stop is not None and stop():
                integrator.stopped_at = end * period
                break
        if end < periods and cut.row_period(row - 1) == end:
            # a row shows the command from then on; read it once (a live source may change)
            upcoming = source.command(end * period)
            last[3] = np.array(upcoming, dtype=float)
        k = end
    sink(*last)
    given += 1
    assert integrator.stopped_at is not None or given == rows
    return Flight(given, integrator.steps, last[0], last[1], integrator.stopped_at)


def simulate(
    vehicle: CompiledVehicle,
    source: CommandSource,
    duration: float,
    timing: Timing | None = None,
    system: System | None = None,
    position: np.ndarray | None = None,
    rpy: np.ndarray | None = None,
    realtime: float | None = None,
    engine: str | None = None,
) -> Trajectory:
    """Fly ``vehicle`` for ``duration`` seconds from rest at its initial pose.

    ``realtime``: pace the run to the wall clock, ``realtime`` simulated seconds per wall
    second (1.0 = real time), as a live controller needs. The rows are held in memory
    (at most MAX_ROWS_IN_MEMORY; ``fly`` streams them instead).
    """
    timing = timing or Timing.for_vehicle(vehicle)
    cut = plan(duration, timing)
    if cut.rows > MAX_ROWS_IN_MEMORY:
        raise SimulationError(
            f"{duration:g} s at an output period of {timing.output_period:g} s is "
            f"{cut.rows:,} rows; simulate holds at most {MAX_ROWS_IN_MEMORY:,} in memory: "
            "stream them with urblc.runtime.simulate.fly (as urblc run does) or lengthen "
            "the output period"
        )
    system = system or System(vehicle)
    if realtime is None and hasattr(source, "held_until"):  # known in advance: fly it whole
        kit = compiled_kit(system, timing, cut, engine)
        if kit is not None:  # the compiled engine, rows straight from its loop
            from urblc.runtime.batch import fly_alone

            return fly_alone(vehicle, source, cut, timing, system, kit, position, rpy)
    times = np.array([cut.row_period(r) for r in range(cut.rows)], dtype=float) * cut.period
    qs = np.empty((cut.rows, system.nq))
    ys = np.empty((cut.rows, system.ny))
    us = np.zeros((cut.rows, system.n))
    row = 0

    def keep(t: float, q: np.ndarray, y: np.ndarray, u: np.ndarray) -> None:
        nonlocal row
        qs[row], ys[row], us[row] = q, y, u
        row += 1

    flight = fly(
        vehicle, source, duration, timing, system, position, rpy, realtime, sink=keep, engine=engine
    )
    return Trajectory(times, qs, ys, us, flight.steps)
