"""Fossen's hydrodynamic matrices resolved onto the root: frame and reference point.

Fossen, "Handbook of Marine Craft Hydrodynamics and Motion Control", 2011, ch. 6–7.

The overlay gives M_A, D_l (6×6) and the quadratic coefficients d_q (per axis) at a point
p of the root link, in FLU or FRD axes. A twist at the root origin ν = [v; ω] is, at p,
ν_p = H ν with H = [[I, −S(p)], [0, I]] (v_p = v + ω × p); kinetic energy and dissipation
are invariant, so at the root M_A ← Hᵀ M_A H and D_l ← Hᵀ D_l H. The quadratic term is
evaluated at p (it is not linear) and its wrench moved back with Hᵀ.

FRD (x forward, y starboard, z down: Fossen's and SNAME's) and our FLU axes differ by
T = diag(1, −1, −1, 1, −1, −1) (ν_frd = T ν_flu, T = Tᵀ = T⁻¹), so M_flu = T M_frd T;
a diagonal matrix is unchanged, couplings between a flipped and a kept axis change sign.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from urblc.compile.hydro import skew

if TYPE_CHECKING:
    from urblc.schema.vehicle import Fossen

FRD_TO_FLU = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def twist_transform(point: np.ndarray) -> np.ndarray:
    """H (6×6) such that the twist at ``point`` is H ν for the twist ν at the origin."""
    H = np.eye(6)
    H[:3, 3:] = -skew(np.asarray(point, dtype=float))
    return H


@dataclass(frozen=True)
class FossenTerms:
    """Fossen's terms of one vehicle, at the root origin in body (FLU) axes."""

    added_mass: np.ndarray  # 6×6 M_A at the root origin [kg, kg·m, kg·m²]
    linear_damping: np.ndarray  # 6×6 D_l at the root origin: wrench −D_l ν_r
    quadratic_damping: np.ndarray  # (6,) d_q at ``point``: wrench at p −d_q |ν_p| ν_p
    point: np.ndarray  # (3,) [m] where d_q applies, root frame
    coriolis: bool = True  # C_A(ν_r) ν_r included

    @property
    def twist_at_point(self) -> np.ndarray:
        """H of ``twist_transform(point)``."""
        return twist_transform(self.point)


def fossen_terms(spec: Fossen) -> FossenTerms:
    """Resolve the overlay's ``fossen`` section onto the root."""
    T = FRD_TO_FLU if spec.frame == "frd" else np.eye(6)
    H = twist_transform(np.array(spec.point))
    added = H.T @ (T @ np.array(spec.added_mass, dtype=float) @ T) @ H
    linear = H.T @ (T @ np.array(spec.linear_damping, dtype=float) @ T) @ H
    return FossenTerms(
        added_mass=0.5 * (added + added.T),
        linear_damping=linear,
        quadratic_damping=np.array(spec.quadratic_damping, dtype=float),
        point=np.array(spec.point, dtype=float),
        coriolis=spec.coriolis,
    )
