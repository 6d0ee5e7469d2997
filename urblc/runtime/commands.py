"""Command sources: what the thrusters are told, sampled once per control period.

A source returns per-thruster commands u ∈ [−1, 1] for a time t. A 6-DOF demand goes
through the vehicle's allocation inverse (``Allocation.demand_to_command``), so profiles,
joysticks and controllers share one path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from urblc.compile.vehicle import CompiledVehicle

if TYPE_CHECKING:  # a profile is read by the schema; flying one needs no pydantic
    from urblc.schema.profile import LoadedProfile


class CommandSource(Protocol):
    """Anything that can say what the thrusters should do at time t [s].

    Optional methods the run loop uses when present:

    - ``held_until(k, period) -> int``: the first control period after period k whose
      command differs; the integrator then strides over periods where nothing changes.
      Without it (a live controller), every control period is a fresh sample.
    - ``observe(t, q, y, thrust)``: called at the end of every sampled interval with the
      state reached at time t (Pinocchio q, the integrator's y, thrust per thruster [N]),
      e.g. to send it back to a live controller.
    """

    def command(self, t: float) -> np.ndarray:
        """Per-thruster commands u ∈ [−1, 1]."""
        ...


def commands_for_demands(vehicle: CompiledVehicle, demands: np.ndarray) -> np.ndarray:
    """Per-thruster commands (m, n) for rows of 6-DOF demands, each distinct row once."""
    unique, inverse = np.unique(demands, axis=0, return_inverse=True)
    mapped = [vehicle.allocation.demand_to_command(d) for d in unique]
    n = len(vehicle.thruster_names)
    return np.array(mapped).reshape(len(unique), n)[inverse.ravel()]


class SampledSource:
    """Commands known in advance, one row per control period (``commands[k]`` at k·period).

    Subclasses fill ``period`` and ``commands`` and call ``_index_changes``.
    """

    period: float
    commands: np.ndarray

    def _index_changes(self) -> None:
        changed = np.any(np.diff(self.commands, axis=0) != 0.0, axis=1)
        self._changes = np.flatnonzero(changed) + 1  # periods whose command differs

    def command(self, t: float) -> np.ndarray:
        """Commands held over the control period that contains t."""
        i = min(round(t / self.period), len(self.commands) - 1)
        return self.commands[i]

    def held_until(self, k: int, period: float) -> int:
        """First control period after k whose command differs (lets the integrator stride)."""
        i = int(np.searchsorted(self._changes, k, side="right"))
        return int(self._changes[i]) if i < len(self._changes) else len(self.commands)


class ProfileSource(SampledSource):
    """A command profile, precomputed on the control-period grid of a run."""

    def __init__(
        self,
        profile: LoadedProfile,
        vehicle: CompiledVehicle,
        control_period: float,
        duration: float,
    ) -> None:
        self.profile = profile
        self.period = control_period
        steps = round(duration / control_period) + 1
        times = np.arange(steps) * control_period
        demand, direct = profile.sample(times, vehicle.thruster_names)
        commands = direct + commands_for_demands(vehicle, demand)
        self.commands = np.clip(commands, -1.0, 1.0)
        self._index_changes()


class ConstantSource:
    """The same commands all the time (tests, quick checks)."""

    def __init__(self, commands: np.ndarray) -> None:
        self.commands = np.clip(np.asarray(commands, dtype=float), -1.0, 1.0)

    def command(self, t: float) -> np.ndarray:
        """The fixed commands."""
        return self.commands

    def held_until(self, k: int, period: float) -> int:
        """Never changes."""
        return 1 << 62


def command_mapper(vehicle: CompiledVehicle):
    """Protocol commands -> per-thruster u: direct, through the allocation, or from a joystick.

    The one path profiles, bags and live controllers share: 6-DOF demands (and joystick
    axes, through the vehicle's joystick map) go through ``Allocation.demand_to_command``.
    """
    from urblc.runtime.joystick import JoystickMap

    joystick = JoystickMap.for_vehicle(vehicle)
    alloc = vehicle.allocation

    def to_command(cmd) -> np.ndarray:
        if cmd.kind == "thrusters":
            return np.clip(np.array(cmd.values, dtype=float), -1.0, 1.0)
        if cmd.kind == "demand":
            return alloc.demand_to_command(np.array(cmd.values, dtype=float))
        return alloc.demand_to_command(joystick.demand_from_joy(cmd.values, cmd.buttons))

    return to_command
