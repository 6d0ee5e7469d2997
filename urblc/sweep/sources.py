"""A profile's commands for many variants of one vehicle, sampled once.

``ProfileSource`` samples the profile and maps every distinct demand through the vehicle's
allocation, per run (a 60 s run: 3001 control periods, ~8 ms). The runs of a sweep fly the
same profile on the same grid with other allocations, so here the profile is sampled once
(``ProfileSamples``: its change points) and each variant only maps the demands at them:
the same commands, period by period, and the same strides (``held_until``) as
``ProfileSource`` gives, so the same flight.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from urblc.runtime.commands import ChangePointSource, commands_for_demands

MAX_PERIODS = 2_000_000  # longer runs are sampled block by block (ProfileSource) instead


@dataclass(frozen=True)
class ProfileSamples:
    """A profile sampled on a run's control periods, kept at its change points."""

    period: float  # [s]
    count: int  # control periods
    starts: np.ndarray  # first period of each change (int64, starts[0] = 0)
    demand: np.ndarray  # (changes, 6) the demand from then on
    direct: np.ndarray  # (changes, n) the per-thruster commands from then on


def sample_profile(
    profile: Any, names: list[str], period: float, duration: float
) -> ProfileSamples:
    """Sample ``profile`` as ``ProfileSource`` does (period k at t = k · period)."""
    count = round(duration / period) + 1  # as ProfileSource counts
    times = np.arange(count) * period
    demand, direct = profile.sample(times, names)
    rows = np.hstack((demand, direct))
    changed = np.ones(count, dtype=bool)
    changed[1:] = np.any(rows[1:] != rows[:-1], axis=1)
    starts = np.flatnonzero(changed)
    return ProfileSamples(period, count, starts, demand[starts], direct[starts])


class SampledProfile(ChangePointSource):
    """The commands of a sampled profile for one vehicle (its allocation)."""

    def __init__(self, samples: ProfileSamples, vehicle: Any) -> None:
        self.period = samples.period
        self.count = samples.count
        mapped = commands_for_demands(vehicle, samples.demand)
        self._set_changes(samples.starts, np.clip(samples.direct + mapped, -1.0, 1.0))
