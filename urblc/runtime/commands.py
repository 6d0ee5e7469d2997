"""Command sources: what the thrusters are told, sampled once per control period.

A source returns per-thruster commands u ∈ [−1, 1] for a time t. A 6-DOF demand goes
through the vehicle's allocation inverse (``Allocation.demand_to_command``), so profiles,
joysticks and controllers share one path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from urblc.compile.vehicle import CompiledVehicle
from urblc.errors import UrblcError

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


class ChangePointSource:
    """Commands known in advance as change points on the control-period grid of a run.

    ``starts[i]`` is the first control period where ``values[i]`` holds (``starts[0]`` = 0,
    increasing, consecutive values differ); there are ``count`` periods (0 … count − 1).
    Memory and time depend on the number of changes, not on the run's length. Subclasses
    fill ``period`` and ``count`` and call ``_set_changes``.
    """

    period: float
    count: int
    starts: np.ndarray  # int64
    values: np.ndarray  # (changes, n)

    def _set_changes(self, starts: np.ndarray, values: np.ndarray) -> None:
        """Keep only the periods where the command really changes."""
        keep = np.ones(len(starts), dtype=bool)
        keep[1:] = np.any(values[1:] != values[:-1], axis=1)
        self.starts = np.asarray(starts, dtype=np.int64)[keep]
        self.values = values[keep]

    def command(self, t: float) -> np.ndarray:
        """Commands held over the control period that contains t."""
        k = min(round(t / self.period), self.count - 1)
        return self.values[int(np.searchsorted(self.starts, k, side="right")) - 1]

    def held_until(self, k: int, period: float) -> int:
        """First control period after k whose command differs (lets the integrator stride)."""
        i = int(np.searchsorted(self.starts, k, side="right"))
        return int(self.starts[i]) if i < len(self.starts) else self.count

    @property
    def commands(self) -> np.ndarray:
        """Every period's command, one row each (to inspect a short run: ``count`` rows)."""
        if self.count > MAX_LISTED:
            raise UrblcError(
                f"{self.count:,} control periods are too many to list (at most "
                f"{MAX_LISTED:,}); use command(t) and held_until(k)"
            )
        lengths = np.diff(np.append(self.starts, self.count))
        return np.repeat(self.values, lengths, axis=0)


MAX_LISTED = 10**7  # rows ``ChangePointSource.commands`` lists


class ProfileSource:
    """A command profile, sampled on the control-period grid of a run, a block at a time.

    Period k's command is the profile's at t = k·period (``LoadedProfile.sample``), exactly
    as if every period were sampled at once, but only two blocks of ``BLOCK`` periods are
    in memory: a run of any length costs the same memory.
    """

    BLOCK = 4096  # control periods sampled at once

    def __init__(
        self,
        profile: LoadedProfile,
        vehicle: CompiledVehicle,
        control_period: float,
        duration: float,
    ) -> None:
        self.profile = profile
        self.vehicle = vehicle
        self.period = control_period
        self.count = round(duration / control_period) + 1
        profile.check_thrusters(vehicle.thruster_names)
        end = 0.0
        for seg in profile.spec.segments:  # added up as LoadedProfile.sample does
            end = end + seg.duration
        self._segments_end = end  # [s] from here on, every period has the same command
        self._blocks: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def _block(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """Commands of block b, and the periods in it whose command differs from the last."""
        if b not in self._blocks:
            k0 = b * self.BLOCK
            k1 = min(self.count, k0 + self.BLOCK)
            first = max(k0 - 1, 0)  # the period before too, to see a change at k0
            times = np.arange(first, k1) * self.period
            demand, direct = self.profile.sample(times, self.vehicle.thruster_names)
            rows = np.clip(direct + commands_for_demands(self.vehicle, demand), -1.0, 1.0)
            changed = np.flatnonzero(np.any(rows[1:] != rows[:-1], axis=1)) + first + 1
            if len(self._blocks) >= 2:  # keep the block in use and the one looked ahead
                self._blocks.pop(next(iter(self._blocks)))
            self._blocks[b] = (rows[k0 - first :], changed)
        return self._blocks[b]

    def command(self, t: float) -> np.ndarray:
        """Commands held over the control period that contains t."""
        k = min(round(t / self.period), self.count - 1)
        return self._block(k // self.BLOCK)[0][k % self.BLOCK]

    def held_until(self, k: int, period: float) -> int:
        """First control period after k whose command differs (lets the integrator stride)."""
        b = (k + 1) // self.BLOCK
        while b * self.BLOCK < self.count:
            changed = self._block(b)[1]
            later = changed[changed > k]
            if len(later):
                return int(later[0])
            if b * self.BLOCK * self.period >= self._segments_end:
                break  # past the segments: nothing changes any more
            b += 1
        return self.count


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
    from urblc.runtime.joystick import JOY_FAULTS, JoystickMap

    joystick = JoystickMap.for_vehicle(vehicle)
    alloc = vehicle.allocation
    need_axes, need_buttons = joystick.joy_needs()

    def to_command(cmd) -> np.ndarray:
        if cmd.kind == "thrusters":
            return np.clip(np.array(cmd.values, dtype=float), -1.0, 1.0)
        if cmd.kind == "demand":
            return alloc.demand_to_command(np.array(cmd.values, dtype=float))
        # a Joy message the mapping cannot read (too few axes or buttons, a NaN axis) is
        # refused, as a replayed log refuses it: a link counts it as a rejected frame
        fault = int(joystick.joy_faults([cmd.values], [cmd.buttons])[0])
        if fault:
            reason = JOY_FAULTS[fault].format(axes=need_axes, buttons=need_buttons)
            raise UrblcError(f"the joystick mapping cannot read it ({reason})")
        return alloc.demand_to_command(joystick.demand_from_joy(cmd.values, cmd.buttons))

    return to_command
