"""The run loop: command source -> fixed-step ROS2 integration -> sampled trajectory."""

from __future__ import annotations

import math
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
    """The three periods of a run [s]; each divides the next."""

    step: float
    control_period: float
    output_period: float

    @classmethod
    def for_vehicle(
        cls,
        vehicle: CompiledVehicle,
        step: float | None = None,
        control_period: float | None = None,
        output_period: float | None = None,
    ) -> Timing:
        """Vehicle defaults overridden by what is given; checked for divisibility."""
        timing = cls(
            step if step is not None else vehicle.step,
            control_period if control_period is not None else vehicle.control_period,
            output_period if output_period is not None else vehicle.output_period,
        )
        for name, value in (
            ("step", timing.step),
            ("control period", timing.control_period),
            ("output period", timing.output_period),
        ):
            if not (value > 0 and math.isfinite(value)):
                raise SimulationError(f"{name} must be a positive number of seconds, got {value}")
        if _ratio(timing.control_period, timing.step) is None:
            raise SimulationError(
                f"step {timing.step} s must divide the control period {timing.control_period} s"
            )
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


def simulate(
    vehicle: CompiledVehicle,
    source: CommandSource,
    duration: float,
    timing: Timing | None = None,
    system: System | None = None,
    position: np.ndarray | None = None,
    rpy: np.ndarray | None = None,
) -> Trajectory:
    """Fly ``vehicle`` for ``duration`` seconds from rest at its initial pose."""
    timing = timing or Timing.for_vehicle(vehicle)
    if not (duration > 0 and math.isfinite(duration)):
        raise SimulationError(f"duration must be a positive number of seconds, got {duration}")
    system = system or System(vehicle)
    q, y = system.initial_state(
        vehicle.initial_position if position is None else position,
        vehicle.initial_rpy if rpy is None else rpy,
    )
    substeps = _ratio(timing.control_period, timing.step) or 1
    per_output = _ratio(timing.output_period, timing.control_period) or 1
    periods = max(1, math.ceil(duration / timing.control_period - 1e-9))
    rows = periods // per_output + 1
    times = np.empty(rows)
    qs = np.empty((rows, system.nq))
    ys = np.empty((rows, system.ny))
    us = np.zeros((rows, system.n))
    stepper = Stepper(system, timing.step)
    row = 0
    u = np.zeros(system.n)
    for k in range(periods + 1):
        t = k * timing.control_period
        if k < periods:  # the last row shows the command that led to it
            u = source.command(t)
        if k % per_output == 0 and row < rows:
            times[row], qs[row], ys[row], us[row] = t, q, y, u
            row += 1
        if k == periods:
            break
        for _ in range(substeps):
            q, y = stepper.step(q, y, u)
        if not (np.isfinite(y[0]) and np.all(np.isfinite(y))):
            raise SimulationError(
                f"the simulation diverged at t = {t:.3f} s; try a smaller --step"
            )
    return Trajectory(times[:row], qs[:row], ys[:row], us[:row], periods * substeps)
