"""The force models and their registry: the one list the rest of urblc iterates over.

Order matters only where floating point does: wrenches are added in this order, so a
model's place here is part of the byte-identical behaviour of every run.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from urblc.models import current, field, fossen, seabed, surface
from urblc.models.base import CompiledModel, ForceModel

_REGISTRY: list[ForceModel] = [
    field.MODEL,
    surface.MODEL,
    seabed.MODEL,
    current.MODEL,
    fossen.MODEL,
]


def registered() -> tuple[ForceModel, ...]:
    """Every force model this urblc knows, in the order their wrenches add up."""
    return tuple(_REGISTRY)


def register(model: ForceModel) -> None:
    """Add a force model (its name must be new); it then takes part in every build."""
    if any(m.name == model.name for m in _REGISTRY):
        raise ValueError(f"a force model named {model.name!r} is already registered")
    _REGISTRY.append(model)


def unregister(name: str) -> None:
    """Remove a registered force model (tests that add a toy model take it out again)."""
    _REGISTRY[:] = [m for m in _REGISTRY if m.name != name]


def by_name(name: str) -> ForceModel:
    """The registered model of that name; KeyError naming the known ones otherwise."""
    for model in _REGISTRY:
        if model.name == name:
            return model
    known = ", ".join(m.name for m in _REGISTRY)
    raise KeyError(f"unknown force model {name!r} (this urblc knows: {known})")


def water_velocity(models: Iterable[CompiledModel], t: Any) -> np.ndarray:
    """The water's velocity in the world at time(s) t [m/s]: (3,) or (len(t), 3)."""
    total = None
    for m in models:
        if m.model.flow is not None:
            flow = m.model.flow(m.params, t)
            total = flow if total is None else total + flow
    if total is None:
        return np.zeros((*np.shape(t), 3))
    return total


def time_varying(models: Iterable[CompiledModel]) -> bool:
    """Whether any model's input changes with time (its flow), so runs sample it."""
    return any(m.model.in_time is not None and m.model.in_time(m.params) for m in models)


def linear_terms(models: Iterable[CompiledModel]) -> tuple[np.ndarray, np.ndarray]:
    """The summed constant damping D (6×6, wrench −D ν_r) and buoyancy K (6×3, wrench K e)."""
    D, K = np.zeros((6, 6)), np.zeros((6, 3))
    for m in models:
        if m.model.damping is not None:
            D = D + m.model.damping(m.params)
        if m.model.buoyancy is not None:
            K = K + m.model.buoyancy(m.params)
    return D, K
