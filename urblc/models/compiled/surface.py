"""The free surface's wrench (``urblc.models.surface``) compiled, without allocation.

``p`` is ``urblc.models.surface.Params`` after ``urblc.models.compiled.prepare``. Out of the
surface's reach (the root deeper than ``reach`` under it) it returns False at once;
otherwise it sums the lift of the submerged parts of the shapes, one shape at a time
(``urblc.models.compiled.immersion``).
"""

from __future__ import annotations

import numba
import numpy as np

from urblc.models.compiled.immersion import cylinder_below, sphere_below, triangle_below


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def wrench(p, q, nu, rel, up, flow, out: np.ndarray) -> bool:
    """The buoyancy lost above water, at the root origin in body axes; False: all under.

    The test of reach alone, small enough to be inlined into the caller: the deep-water
    case costs a compare (the call below copies ``p``'s fifteen arrays, 1 kB).
    """
    if q[2] + p.reach <= p.level:
        return False
    return _near_the_surface(p, q[2], up, out)


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _near_the_surface(p, height, up, out: np.ndarray) -> bool:
    """The wrench of the root at ``height`` within the surface's reach."""
    level = p.level
    ell = level - height  # body points x with up·x <= ell are under water
    ex, ey, ez = up[0], up[1], up[2]
    lift = mx = my = mz = 0.0
    triangles, weights = p.triangles, p.triangle_lift
    if weights.shape[0]:
        f = fx = fy = fz = 0.0
        for t in range(weights.shape[0]):
            v, vx, vy, vz = triangle_below(triangles, t, ex, ey, ez, ell)
            w = weights[t]
            f += w * v
            fx += w * vx
            fy += w * vy
            fz += w * vz
        lift += f
        mx, my, mz = mx + fx, my + fy, mz + fz
    weights = p.cylinder_lift
    if weights.shape[0]:
        centre, axis, size = p.cylinder_centre, p.cylinder_axis, p.cylinder_size
        f = fx = fy = fz = 0.0
        for i in range(weights.shape[0]):
            v, vx, vy, vz = cylinder_below(centre, axis, size, i, ex, ey, ez, ell)
            w = weights[i]
            f += w * v
            fx += w * vx
            fy += w * vy
            fz += w * vz
        lift += f
        mx, my, mz = mx + fx, my + fy, mz + fz
    weights = p.sphere_lift
    if weights.shape[0]:
        centre, radius = p.sphere_centre, p.sphere_radius
        f = fx = fy = fz = 0.0
        for i in range(weights.shape[0]):
            v, vx, vy, vz = sphere_below(centre, radius, i, ex, ey, ez, ell)
            w = weights[i]
            f += w * v
            fx += w * vx
            fy += w * vy
            fz += w * vz
        lift += f
        mx, my, mz = mx + fx, my + fy, mz + fz
    weights = p.cube_lift
    if weights.shape[0]:  # links without primitives: cubes level with the water
        centre, side = p.cube_centre, p.cube_side
        f = fx = fy = fz = 0.0
        for i in range(weights.shape[0]):
            cx, cy, cz = centre[i, 0], centre[i, 1], centre[i, 2]
            z = height + (cx * ex + cy * ey + cz * ez)
            fraction = min(max((level - z) / side[i] + 0.5, 0.0), 1.0)
            w = weights[i] * fraction
            f += w
            fx += w * cx
            fy += w * cy
            fz += w * cz
        lift += f
        mx, my, mz = mx + fx, my + fy, mz + fz
    full = p.full
    total = lift - full[0]  # <= 0
    mx, my, mz = mx - full[1], my - full[2], mz - full[3]  # Σ f_i b_i: the torque is m × e
    out[0] = total * ex
    out[1] = total * ey
    out[2] = total * ez
    out[3] = my * ez - mz * ey
    out[4] = mz * ex - mx * ez
    out[5] = mx * ey - my * ex
    return True
