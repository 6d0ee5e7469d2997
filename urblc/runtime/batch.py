"""Many runs at once: N vehicles (or variants of one), each with its own command source.

``simulate_batch`` flies every run exactly as ``urblc.runtime.simulate.simulate`` would fly
it alone (same steps, same rows), so batching is a pure speed-up: a run's rows do not
depend on which other runs share its batch. A run that diverges is a status and a time,
its rows from then on NaN; it never stops the others.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import SimulationError, UrblcError
from urblc.models.propeller import kernels
from urblc.runtime.commands import CommandSource
from urblc.runtime.dynamics import System
from urblc.runtime.simulate import Plan, Timing, Trajectory, compiled_kit, plan, simulate


@dataclass(frozen=True)
class BatchResult:
    """The rows of N runs on one output grid."""

    time: np.ndarray  # (rows,) [s]
    q: np.ndarray  # (N, rows, nq) Pinocchio q
    y: np.ndarray  # (N, rows, ny) [v, motor currents, lagged voltages]
    command: np.ndarray  # (N, rows, n) per-thruster u held from each row on
    status: np.ndarray  # (N,) "ok" or "diverged"
    diverged_at: np.ndarray  # (N,) [s] the interval where it diverged; NaN where ok
    steps: np.ndarray  # (N,) integrator steps
    vehicles: tuple[CompiledVehicle, ...]  # run i flew vehicles[i]

    def __len__(self) -> int:
        return len(self.status)

    def trajectory(self, i: int) -> Trajectory:
        """Run i as ``simulate`` returns a run."""
        return Trajectory(self.time, self.q[i], self.y[i], self.command[i], int(self.steps[i]))

    def columns(self, i: int) -> tuple[list[str], np.ndarray]:
        """Run i's header names and table, as its CSV has them (``urblc.record.csv``)."""
        from urblc.record.csv import columns

        return columns(self.vehicles[i], self.trajectory(i))


def _per_run(name: str, value, count: int | None) -> list | None:
    """A sequence as a list (its length checked against ``count``), else None (one for all)."""
    if isinstance(value, (list, tuple)):
        if count is not None and len(value) != count:
            raise UrblcError(f"simulate_batch: {len(value)} {name} for {count} runs")
        return list(value)
    return None


def simulate_batch(
    vehicles: CompiledVehicle | Sequence[CompiledVehicle],
    sources: CommandSource | Sequence[CommandSource],
    duration: float,
    *,
    timing: Timing | None = None,
    positions: np.ndarray | None = None,
    rpys: np.ndarray | None = None,
    workers: int | None = None,
    engine: str | None = None,
) -> BatchResult:
    """Fly N runs for ``duration`` seconds; N is the length of the sequences given.

    ``vehicles`` and ``sources`` are one for all runs or one per run; ``positions`` and
    ``rpys`` (N × 3, [m] and [rad]) start each run elsewhere than its vehicle's initial
    pose. Every run shares ``timing`` (default: the first vehicle's). ``workers``: threads
    stepping runs in parallel (None: every core). ``engine``: "compiled" (numba: runs
    stepped in parallel threads), "numpy" (one after the other), None: compiled where
    every vehicle can fly it (``urblc.runtime.simulate.make_integrator``).
    """
    vehicle_list = _per_run("vehicles", vehicles, None)
    count = len(vehicle_list) if vehicle_list is not None else None
    source_list = _per_run("sources", sources, count)
    if count is None and source_list is not None:
        count = len(source_list)
    for name, array in (("positions", positions), ("rpys", rpys)):
        if array is not None:
            shape = np.shape(array)
            if len(shape) != 2 or shape[1] != 3 or (count is not None and shape[0] != count):
                raise UrblcError(f"simulate_batch: {name} must be N × 3, got shape {shape}")
            count = shape[0] if count is None else count
    count = 1 if count is None else count
    if count == 0:
        raise UrblcError("simulate_batch: no runs (N = 0)")
    runs = [vehicle_list[i] if vehicle_list else vehicles for i in range(count)]
    feeds = [source_list[i] if source_list else sources for i in range(count)]
    for i, source in enumerate(feeds):
        if not hasattr(source, "held_until"):
            raise UrblcError(
                f"simulate_batch: run {i}'s source is live (no held_until); a batch flies "
                "sources known in advance (profiles, bags, constant commands)"
            )
    first: CompiledVehicle = runs[0]  # type: ignore[assignment]
    timing = timing or Timing.for_vehicle(first)
    cut = plan(duration, timing)
    if len({len(v.thruster_names) for v in runs}) != 1:  # type: ignore[union-attr]
        raise UrblcError("simulate_batch: the vehicles of one batch must have as many thrusters")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise UrblcError(f"simulate_batch: workers must be a positive integer, got {workers!r}")
    if engine not in (None, "compiled", "numpy"):
        raise UrblcError(f"simulate_batch: engine must be compiled or numpy, got {engine!r}")
    kits = None if engine == "numpy" else _kits(runs, timing, engine)
    if kits is not None:
        return _compiled(runs, feeds, cut, timing, kits, positions, rpys, workers)[0]
    return _one_by_one(runs, feeds, duration, cut, timing, positions, rpys)


def _times(cut: Plan) -> np.ndarray:
    """The rows' times [s], as ``simulate`` has them."""
    return np.minimum(np.arange(cut.rows) * cut.per_output, cut.periods) * cut.period


def _kits(runs, timing: Timing, engine: str | None):
    """Each run's system and compiled kit (shared by the runs of one vehicle).

    None: fly them all with numpy (``simulate.compiled_kit`` chooses, vehicle by vehicle).
    """
    made: dict[int, tuple] = {}
    kits = []
    for vehicle in runs:
        if id(vehicle) not in made:
            system = System(vehicle)
            kit = compiled_kit(system, timing, None, engine)
            if kit is None:
                return None
            made[id(vehicle)] = (system, kit)
        kits.append(made[id(vehicle)])
    return kits


def _intervals(system: System, source, cut: Plan):
    """The run's intervals as ``fly`` cuts them.

    Their start periods (and the end), commands, the lag's voltage targets and the water's
    flow (world) in each.
    """
    period, periods = cut.period, cut.periods
    starts, commands, flows = [], [], []
    k = 0
    while k < periods:
        commands.append(np.array(source.command(k * period), dtype=float))
        system.set_time(k * period)
        flows.append(system.flow.copy())
        starts.append(k)
        end = k + 1
        if not system.time_varying:
            end = max(min(periods, source.held_until(k, period)), k + 1)
        k = end
    starts.append(periods)
    system.set_time(0.0)
    u = np.array(commands)
    targets = np.ascontiguousarray(kernels.target(system.prop, u), dtype=float)
    return np.array(starts, dtype=np.int64), u, targets, np.array(flows, dtype=float)


def fly_alone(vehicle, source, cut: Plan, timing: Timing, system, kit, position, rpy):
    """One run of the compiled engine flown whole, as ``simulate`` returns it.

    The fast path of ``simulate`` (no pacing, a source known in advance): the rows come
    straight from ``fly_run``, bit for bit those ``fly`` gives with the compiled engine; a
    run that diverges raises the ``SimulationError`` that ``fly`` raises.
    """
    from urblc.runtime.compiled.core import MIN_STEP

    positions = None if position is None else np.asarray(position, dtype=float)[None]
    rpys = None if rpy is None else np.asarray(rpy, dtype=float)[None]
    result, ctrls = _compiled(
        [vehicle], [source], cut, timing, [(system, kit)], positions, rpys, workers=1
    )
    if result.status[0] != "ok":
        t = ctrls[0, 5]
        if ctrls[0, 7]:
            raise SimulationError(
                f"the simulation diverged at t = {t:.6f} s (step below {MIN_STEP} s); "
                "check the vehicle's parameters"
            )
        raise SimulationError(f"the simulation diverged before t = {t:.3f} s; try a smaller step")
    return result.trajectory(0)


def _compiled(runs, feeds, cut: Plan, timing: Timing, kits, positions, rpys, workers):
    """Every run through the compiled ``fly_run``, in parallel threads (numba frees the GIL).

    Returns the batch and each run's controller state (``core.advance``'s ``ctrl``).
    """
    count = len(runs)
    system0 = kits[0][0]
    nq, ny, n = system0.nq, system0.ny, system0.n
    qs = np.zeros((count, cut.rows, nq))
    ys = np.zeros((count, cut.rows, ny))
    us = np.zeros((count, cut.rows, n))
    ctrls = np.zeros((count, 8))
    codes = np.zeros(count, dtype=np.int64)
    periods_of_rows = np.minimum(np.arange(cut.rows) * cut.per_output, cut.periods - 1)
    adaptive = timing.tolerance > 0
    from urblc.runtime.compiled.build import first_step

    h0 = first_step(timing.step, adaptive)
    shared: dict[tuple[int, int], tuple] = {}
    jobs = []
    for i in range(count):
        system, kit = kits[i]
        key = (id(system), id(feeds[i]))
        if key not in shared:
            shared[key] = _intervals(system, feeds[i], cut)
        starts, commands, targets, flows = shared[key]
        index = np.searchsorted(starts[:-1], periods_of_rows, side="right") - 1
        us[i] = commands[index]
        vehicle = runs[i]
        q, y = system.initial_state(
            vehicle.run.initial_position if positions is None else np.asarray(positions[i]),
            vehicle.run.initial_rpy if rpys is None else np.asarray(rpys[i]),
        )
        ctrls[i] = [h0, timing.step, float(adaptive), 0, 0, np.nan, 0, 0]
        has_flow = bool(np.any(flows != 0.0))
        jobs.append((kit, q, y, starts, targets, flows, has_flow))

    def fly_one(i: int) -> None:
        kit, q, y, starts, targets, flows, has_flow = jobs[i]
        codes[i] = kit.module.fly_run(
            kit.problem, kit.models, q, y, starts, targets, flows, has_flow, ctrls[i],
            cut.per_output, cut.periods, cut.period, qs[i], ys[i],
        )  # fmt: skip

    threads = min(count, workers or os.cpu_count() or 1)
    if threads > 1:
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(fly_one, range(count)))
    else:
        for i in range(count):
            fly_one(i)
    diverged = codes != 0
    result = BatchResult(
        time=_times(cut),
        q=qs,
        y=ys,
        command=us,
        status=np.where(diverged, "diverged", "ok"),
        diverged_at=np.where(diverged, ctrls[:, 5], np.nan),
        steps=ctrls[:, 3].astype(np.int64),
        vehicles=tuple(runs),
    )
    return result, ctrls


def _one_by_one(runs, feeds, duration: float, cut: Plan, timing: Timing, positions, rpys):
    """Every run through ``simulate`` with the numpy engine, one after the other."""
    count = len(runs)
    times = _times(cut)
    qs, ys, us, status, when, steps = [], [], [], [], [], []
    for i in range(count):
        vehicle: CompiledVehicle = runs[i]
        n = len(vehicle.thruster_names)
        position = None if positions is None else np.asarray(positions[i], dtype=float)
        rpy = None if rpys is None else np.asarray(rpys[i], dtype=float)
        try:
            traj = simulate(
                vehicle, feeds[i], duration, timing, position=position, rpy=rpy, engine="numpy"
            )
        except SimulationError as err:
            nq, ny = 7 + n, 6 + 3 * n
            qs.append(np.full((cut.rows, nq), np.nan))
            ys.append(np.full((cut.rows, ny), np.nan))
            us.append(np.full((cut.rows, n), np.nan))
            status.append("diverged")
            when.append(getattr(err, "time", np.nan))
            steps.append(0)
            continue
        qs.append(traj.q)
        ys.append(traj.y)
        us.append(traj.command)
        status.append("ok")
        when.append(np.nan)
        steps.append(traj.steps)
    return BatchResult(
        time=times,
        q=np.stack(qs),
        y=np.stack(ys),
        command=np.stack(us),
        status=np.array(status),
        diverged_at=np.array(when, dtype=float),
        steps=np.array(steps, dtype=np.int64),
        vehicles=tuple(runs),
    )
