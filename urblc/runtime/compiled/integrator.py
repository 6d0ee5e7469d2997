"""The compiled twin of ``simulate._Integrator``: the same ``advance``, stepped by numba.

``urblc.runtime.simulate.fly`` takes whichever of the two it is given; this one calls
``core.advance`` a stretch at a time (at most ``STRIDE`` steps, or as many rows as its
buffer holds), hands the rows it made to ``emit`` in order, and asks ``stop`` between
stretches, so a run that may be stopped still stops within a few milliseconds.
"""

from __future__ import annotations

import math

import numpy as np

from urblc.errors import SimulationError
from urblc.models.propeller import kernels
from urblc.runtime.compiled.build import Kit, first_step
from urblc.runtime.compiled.core import MIN_STEP

STRIDE = 64  # steps between two looks at ``stop``
ROOM = 1024  # rows made per call at most (more where one step spans more)


class CompiledIntegrator:
    """Advances a state over intervals with a held command (see ``simulate._Integrator``)."""

    def __init__(self, system, timing, cut, kit: Kit) -> None:
        self.system = system
        self.kit = kit
        self.cut = cut
        adaptive = timing.tolerance > 0
        # [h, h_max, adaptive, steps, rejected, t reached, rows made, diverged]
        self.ctrl = np.array(
            [first_step(timing.step, adaptive), timing.step, float(adaptive), 0, 0, np.nan, 0, 0],
            dtype=float,
        )
        self.work = kit.module.make_work(system.n)
        nq, ny = system.nq, system.ny
        # room for at least one step's rows, however many output periods a step spans
        room = max(ROOM, int(timing.step / timing.output_period) + 3)
        self.rows_q = np.zeros((room, nq))
        self.rows_y = np.zeros((room, ny))
        self.stopped_at: float | None = None

    @property
    def steps(self) -> int:
        """Integrator steps taken."""
        return int(self.ctrl[3])

    @property
    def rejected(self) -> int:
        """Steps rejected by the error control."""
        return int(self.ctrl[4])

    def advance(self, q, y, u, t0: float, t1: float, due: range, row_time, emit, stop=None):
        """Integrate from t0 to t1 with u held; ``emit(r, t, q, y)`` for each row r in ``due``."""
        kit, ctrl, cut, system = self.kit, self.ctrl, self.cut, self.system
        q = np.array(q, dtype=float)
        y = np.array(y, dtype=float)
        target = np.ascontiguousarray(kernels.target(system.prop, u), dtype=float)
        flow = np.ascontiguousarray(system.flow, dtype=float)
        has_flow = bool(system.flowing)
        step_budget = STRIDE if stop is not None else 1 << 62
        r0, r1 = due.start, due.stop
        ctrl[5] = np.nan
        while True:
            if stop is not None and stop():
                self.stopped_at = t0 if math.isnan(ctrl[5]) else float(ctrl[5])
                return q, y
            ctrl[6] = 0.0
            kit.module.advance(
                kit.problem, kit.models, self.work, q, y, target, flow, has_flow, t0, t1, ctrl,
                r0, r1, True, cut.per_output, cut.periods, cut.period, self.rows_q,
                self.rows_y, step_budget,
            )  # fmt: skip
            for i in range(int(ctrl[6])):
                emit(r0 + i, row_time(r0 + i), self.rows_q[i], self.rows_y[i])
            r0 += int(ctrl[6])
            if ctrl[7]:
                raise SimulationError(
                    f"the simulation diverged at t = {ctrl[5]:.6f} s (step below "
                    f"{MIN_STEP} s); check the vehicle's parameters"
                )
            if math.isnan(ctrl[5]):
                return q, y
