"""The run loop: command source -> Rosenbrock-W integration -> sampled trajectory."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import SimulationError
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

    def advance(self, q, y, u, t0: float, t1: float, outputs: list[float], emit):
        """Integrate from t0 to t1 with u held; call ``emit(t, q, y)`` at each output time."""
        step = self.stepper.step_with_error
        integrate = self.system.integrate
        t = t0
        pending = list(outputs)
        while t1 - t > 1e-12 * max(1.0, t1):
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
            while pending and pending[0] <= t_next + 1e-9 * h:
                tau = pending.pop(0)
                if abs(tau - t_next) <= 1e-9 * h:
                    emit(tau, q1, y1)
                else:
                    theta = (tau - t) / h
                    emit(tau, integrate(q, theta * tangent), y + theta * (y1 - y))
            q, y, t = q1, y1, t_next
            self.steps += 1
            if self.adaptive and err < 0.2 and not last and self.h * 2 <= self.h_max * (1 + 1e-9):
                self.h *= 2  # the estimate scales with h²: doubling keeps it below 0.8
        return q, y


def simulate(
    vehicle: CompiledVehicle,
    source: CommandSource,
    duration: float,
    timing: Timing | None = None,
    system: System | None = None,
    position: np.ndarray | None = None,
    rpy: np.ndarray | None = None,
    realtime: float | None = None,
) -> Trajectory:
    """Fly ``vehicle`` for ``duration`` seconds from rest at its initial pose.

    ``realtime``: pace the run to the wall clock, ``realtime`` simulated seconds per wall
    second (1.0 = real time), as a live controller needs.
    """
    timing = timing or Timing.for_vehicle(vehicle)
    if not (duration > 0 and math.isfinite(duration)):
        raise SimulationError(f"duration must be a positive number of seconds, got {duration}")
    system = system or System(vehicle)
    q, y = system.initial_state(
        vehicle.run.initial_position if position is None else position,
        vehicle.run.initial_rpy if rpy is None else rpy,
    )
    period = timing.control_period
    per_output = _ratio(timing.output_period, period) or 1
    periods = max(1, math.ceil(duration / period - 1e-9))
    row_periods = [*range(0, periods, per_output), periods]
    rows = len(row_periods)
    times = np.array(row_periods, dtype=float) * period
    qs = np.empty((rows, system.nq))
    ys = np.empty((rows, system.ny))
    us = np.zeros((rows, system.n))
    integrator = _Integrator(system, timing)
    held = getattr(source, "held_until", None)
    observe = getattr(source, "observe", None)
    if realtime is not None and not (realtime > 0 and math.isfinite(realtime)):
        raise SimulationError(f"the real-time factor must be a positive number, got {realtime}")
    wall_start = time.monotonic()
    qs[0], ys[0] = q, y
    row, k = 1, 0
    u = source.command(0.0)
    us[0] = u

    def emit(t: float, q_row: np.ndarray, y_row: np.ndarray) -> None:
        nonlocal row
        qs[row], ys[row], us[row] = q_row, y_row, u
        row += 1

    upcoming: np.ndarray | None = None  # the next period's command, if already read
    while k < periods:
        u = upcoming if upcoming is not None else source.command(k * period)
        upcoming = None
        system.set_time(k * period)  # a current time series is sampled like the commands
        end = k + 1
        if held is not None and not system.time_varying:
            end = max(min(periods, held(k, period)), k + 1)
        due = [times[r] for r in range(row, rows) if row_periods[r] <= end]
        q, y = integrator.advance(q, y, u, k * period, end * period, due, emit)
        if not np.all(np.isfinite(y)):
            raise SimulationError(
                f"the simulation diverged before t = {end * period:.3f} s; try a smaller step"
            )
        if observe is not None:
            observe(end * period, q, y, system.thruster_outputs(q, y)["thrust"])
        if realtime is not None:
            lag = wall_start + end * period / realtime - time.monotonic()
            if lag > 0:
                time.sleep(lag)
        if end < periods and row_periods[row - 1] == end:
            # a row shows the command from then on; read it once (a live source may change)
            upcoming = source.command(end * period)
            us[row - 1] = upcoming
        k = end
    return Trajectory(times, qs, ys, us, integrator.steps)
