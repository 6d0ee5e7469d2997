"""The paper's water field (eq. 1-3, Appendix B) aggregated over all links onto the root.

Per link: buoyancy ρ V g up at its centre of buoyancy, linear drag −ν A v at its centre of
mass, rotational drag −k ω. Both are linear in the body twist ν and the world "up" e seen
in the body frame, so they sum exactly into one 6×6 damping D (wrench −D ν_r) and one 6×3
buoyancy K (wrench K e) at compile time (``urblc.compile.hydro``). The links' entries in
the overlay (``links:``) describe the body itself (its volume and centres are also what
the free surface and the summary use), so this model has no keys of its own: it is
compiled from them, and the stepper folds D and K into its linear operator.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from urblc.compile.hydro import buoyancy_matrix, damping_matrix
from urblc.models.base import CompileContext, ForceModel, expect_shapes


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
