"""Replaceable force models acting on the vehicle body.

A force model has a ``name`` and returns the wrench it applies at the root joint origin,
in body axes (Pinocchio's free-flyer convention), from the body twist relative to the
water, ν = [v − Rᵀv_current; ω], and the world "up" direction e seen in the body frame.
It also declares the part of that wrench that is linear in ν (``damping``: wrench =
−D ν + ...) so that the integrator can treat stiff damping implicitly. The paper's field
model (buoyancy, linear and rotational drag) is the first; added mass and a free
surface would be others.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class ForceModel(Protocol):
    """What the simulator asks of a force model."""

    name: str
    damping: np.ndarray  # 6×6, wrench = −damping @ ν + (the rest)

    def wrench(self, nu: np.ndarray, up: np.ndarray, t: float) -> np.ndarray:
        """Wrench [N; N·m] at the root origin, body axes."""
        ...


class FieldModel:
    """The URBL water field (paper eq. 1-3, Appendix B), aggregated over all links.

    Exact for the paper's model: buoyancy and linear drag are linear in e and ν, so the
    per-link forces moved to the root sum into ``K e − D ν`` (see ``urblc.compile.hydro``).
    """

    name = "field"

    def __init__(self, damping: np.ndarray, buoyancy: np.ndarray) -> None:
        self.damping = np.asarray(damping, dtype=float)
        self.buoyancy = np.asarray(buoyancy, dtype=float)
        self._stacked = np.hstack([-self.damping, self.buoyancy])  # acts on [ν; e]

    def wrench(self, nu: np.ndarray, up: np.ndarray, t: float) -> np.ndarray:
        """Buoyancy at the centres of buoyancy plus drag at the centres of mass."""
        return self._stacked @ np.concatenate((nu, up))
