"""The paper's water field (eq. 1-3, Appendix B) aggregated over all links onto the root.

Per link i (mass m_i, volume V_i, centre of mass c_i, centre of buoyancy b_i, all in the
root frame after Pinocchio merged the fixed joints):

* buoyancy  f = ρ V_i g e, e the world "up" seen in the body frame, acting at b_i;
* linear drag  f = −ν_i A_i (v + ω × c_i), acting at c_i (A_i a number, or the
  tensor R diag(A_x, A_y, A_z) Rᵀ of the link's per-axis areas, paper 5.2.1);
* rotational drag  τ = −k_i ω.

Moved to the root origin (τ += r × f, exactly as Appendix B does) these are linear in the
body twist ν = [v; ω] and in e, so they aggregate exactly into one 6×6 damping matrix D
(wrench = −D ν) and one 6×3 buoyancy matrix K (wrench = K e).

The links' entries in the overlay (``links:``) describe the body itself (their volumes and
centres are also what the free surface and the summary use), so this model has no keys of
its own: it is compiled from them, and the stepper folds D and K into its linear operator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from urblc.models.base import CompileContext, ForceModel, LinkField, expect_shapes
from urblc.rotations import skew


def damping_matrix(links: list[LinkField]) -> np.ndarray:
    """6×6 D such that the field drag wrench at the root origin is −D ν."""
    D = np.zeros((6, 6))
    for link in links:
        S = skew(link.com)
        A = link.drag  # f = −A (v − S ω), τ = S f − k ω
        D[:3, :3] += A
        D[:3, 3:] += -A @ S
        D[3:, :3] += S @ A
        D[3:, 3:] += S.T @ A @ S + link.rotational_drag * np.eye(3)
    return D


def buoyancy_matrix(links: list[LinkField], fluid_density: float, gravity: float) -> np.ndarray:
    """6×3 K such that the buoyancy wrench at the root origin is K e (e = world up, body frame)."""
    K = np.zeros((6, 3))
    for link in links:
        b = fluid_density * link.volume * gravity
        K[:3, :] += b * np.eye(3)
        K[3:, :] += b * skew(link.cob)
    return K


class Params(NamedTuple):
    """The field's arrays."""

    damping: np.ndarray  # 6×6 D: drag wrench at the root = −D ν_r
    buoyancy: np.ndarray  # 6×3 K: buoyancy wrench at the root = K e


def compile_field(ctx: CompileContext) -> Params:
    """D and K of the modelled links."""
    return Params(
        damping=damping_matrix(ctx.links),
        buoyancy=buoyancy_matrix(ctx.links, ctx.fluid_density, ctx.gravity),
    )


def check(p: Params) -> None:
    """Shapes as ``compile_field`` writes them."""
    expect_shapes("field", p, {"damping": (6, 6), "buoyancy": (6, 3)})


MODEL = ForceModel(
    name="field",
    params=Params,
    compile=compile_field,
    check=check,
    damping=lambda p: p.damping,
    buoyancy=lambda p: p.buoyancy,
)
