"""A free surface: each link's buoyancy scales with the fraction of it under water.

Each link is taken as a cube of its own volume (height h = V^(1/3)) centred on its centre
of buoyancy, level with the water: the submerged fraction of a link whose centre of
buoyancy is at world height z is clip((z_s − z)/h + 1/2, 0, 1). So a buoyant vehicle
surfaces and floats at the waterline where the submerged volume's buoyancy equals its
weight, instead of rising forever. The centre of buoyancy of each link stays where it is
(the paper's point model); drag and propellers are unchanged above the surface.

The field's K keeps the buoyancy of the whole vehicle submerged; this model adds what the
links above water lose, −ρ V_i g (1 − fraction_i) at b_i, and costs nothing while the
vehicle is out of the surface's reach (every link's cube under water).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from urblc.models.base import CompileContext, ForceModel, ModelSummary, Section, expect_shapes

if TYPE_CHECKING:
    from urblc.spec import Frozen


@functools.cache
def keys() -> type[Frozen]:
    """Its keys: a pydantic model, built when an overlay is read (artifacts run without)."""
    from pydantic import Field

    from urblc.spec import Frozen, Number

    class SurfaceSection(Frozen):
        """The free surface (a key of `water`)."""

        surface: Number | None = Field(
            None,
            description="height z of the free surface in the world [m]; buoyancy scales with "
            "each link's submerged fraction; null: deep water, always fully submerged",
        )

    return SurfaceSection


class Params(NamedTuple):
    """The surface's arrays (k links that displace water)."""

    level: np.ndarray  # () [m] world height z_s of the surface
    lift: np.ndarray  # (k,) [N] each link's buoyancy fully submerged, ρ V g
    cob: np.ndarray  # (k, 3) [m] centres of buoyancy, root frame
    height: np.ndarray  # (k,) [m] the side of each link's cube, V^(1/3)
    reach: np.ndarray  # () [m] the root deeper than this under z_s: every cube submerged


def compile_surface(ctx: CompileContext) -> Params | None:
    """The links' cubes under a surface at ``water.surface``; None in deep water."""
    level = ctx.sections["surface"].surface
    if level is None:
        return None
    return surface_params(ctx.links, ctx.fluid_density, ctx.gravity, level)


def surface_params(links, fluid_density: float, gravity: float, level: float) -> Params:
    """The cubes of ``links`` (``LinkField``) under a surface at world height ``level``."""
    links = [link for link in links if link.volume > 0]
    volumes = np.array([link.volume for link in links])
    cob = np.array([link.cob for link in links]).reshape(len(links), 3)
    height = np.cbrt(volumes)
    reach = float(np.max(np.linalg.norm(cob, axis=1) + 0.5 * height, initial=0.0))
    return Params(
        level=np.array(float(level)),
        lift=fluid_density * gravity * volumes,
        cob=cob,
        height=height,
        reach=np.array(reach),
    )


def fractions(p: Params, height: float, up: np.ndarray) -> np.ndarray:
    """Submerged fraction of each link with the root at world height ``height`` [m]."""
    z = height + p.cob @ up  # world height of each centre of buoyancy
    return np.clip((float(p.level) - z) / p.height + 0.5, 0.0, 1.0)


def wrench(p: Params, q, nu, rel, up, flow, out: np.ndarray) -> bool:
    """The buoyancy lost above water, at the root origin in body axes; False: all under."""
    height = float(q[2])
    if height + float(p.reach) <= float(p.level):
        return False
    lift = p.lift * (fractions(p, height, up) - 1.0)  # ≤ 0
    total = float(lift.sum())
    mx, my, mz = (lift @ p.cob).tolist()  # Σ f_i b_i: the torque is m × e
    ex, ey, ez = up.tolist()
    out[0] = total * ex
    out[1] = total * ey
    out[2] = total * ez
    out[3] = my * ez - mz * ey
    out[4] = mz * ex - mx * ez
    out[5] = mx * ey - my * ex
    return True


def check(p: Params) -> None:
    """One cube per link: lift, cob and height agree."""
    k = len(p.lift)
    shapes = {"level": (), "lift": (k,), "cob": (k, 3), "height": (k,), "reach": ()}
    expect_shapes("surface", p, shapes)


def summary(p: Params | None, vehicle: Any) -> ModelSummary:
    """Where the surface is."""
    if p is None:
        return ModelSummary(json={"surface_m": None}, water=["no surface (deep water)"])
    level = float(p.level)
    return ModelSummary(json={"surface_m": level}, water=[f"surface at z = {level:g} m"])


MODEL = ForceModel(
    name="surface",
    params=Params,
    compile=compile_surface,
    section=Section(("water",), keys),
    summary=summary,
    check=check,
    wrench=wrench,
)
