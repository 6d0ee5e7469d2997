"""The sea floor's wrench and Jacobian (``urblc.models.seabed``) compiled, without allocation.

One loop over the contact points. ``p`` is ``urblc.models.seabed.Params`` after
``urblc.models.compiled.prepare``. Out of the floor's reach (the root higher than ``reach``
above it) both return False at once.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# urblc.models.seabed's constants, written out: numba freezes globals into its on-disk
# cache, which only a change of this file invalidates (a test checks that they agree)
FRICTION = 0.5
SLIP = 1e-3
ENGAGE = 1e-3


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def wrench(p, q, nu, rel, up, flow, out: np.ndarray) -> bool:
    """The bed's wrench at the root (body axes), ``nu`` over ground; False off the floor.

    The test of reach alone, small enough to be inlined into the caller: out of the
    floor's reach the call costs a compare.
    """
    if q[2] - p.reach >= p.level:  # out of the floor's reach: nothing
        return False
    return _wrench_near(p, q[2], nu, up, out)


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _wrench_near(p, height, nu, up, out: np.ndarray) -> bool:
    """The wrench of the root at ``height`` within the floor's reach."""
    level = p.level
    points = p.points
    k, c = p.stiffness, p.damping
    ex, ey, ez = up[0], up[1], up[2]
    vx, vy, vz, wx, wy, wz = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    fx = fy = fz = mx = my = mz = 0.0
    touched = False
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        d = level - (height + (x * ex + y * ey + z * ez))
        if not d > 0.0:
            continue
        touched = True
        ux = vx + (wy * z - wz * y)  # the point's velocity v + ω × p
        uy = vy + (wz * x - wx * z)
        uz = vz + (wx * y - wy * x)
        speed = ux * ex + uy * ey + uz * ez
        normal = k * d - c * min(d / ENGAGE, 1.0) * speed
        if normal < 0.0:
            normal = 0.0
        sx, sy, sz = ux - speed * ex, uy - speed * ey, uz - speed * ez
        slip = FRICTION * normal / math.sqrt((sx * sx + sy * sy + sz * sz) + SLIP * SLIP)
        gx, gy, gz = normal * ex - slip * sx, normal * ey - slip * sy, normal * ez - slip * sz
        fx += gx
        fy += gy
        fz += gz
        mx += y * gz - z * gy
        my += z * gx - x * gz
        mz += x * gy - y * gx
    if not touched:
        return False
    out[0], out[1], out[2] = fx, fy, fz
    out[3], out[4], out[5] = mx, my, mz
    return True


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def jacobian(p, q, nu, rel, up, out: np.ndarray) -> bool:
    """−Σ Hᵀ C H over the touching points into ``out``; False off the floor.

    C = s I + t e eᵀ (s the friction's μ f_n / √(|v_t|² + v_s²), t = c_d − s with c_d the
    damper), so Hᵀ C H = s HᵀH + t u uᵀ with u = Hᵀ e = [e; p × e] and
    HᵀH = [[I, −[p]×], [[p]×, −[p]×²]]: the sum needs Σ s, Σ s p, Σ s p pᵀ, Σ t, Σ t (p × e)
    and Σ t (p × e)(p × e)ᵀ, twenty numbers summed in registers, written out once.
    """
    if q[2] - p.reach >= p.level:
        return False
    return _jacobian_near(p, q[2], nu, up, out)


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _jacobian_near(p, height, nu, up, out: np.ndarray) -> bool:
    """The Jacobian of the root at ``height`` within the floor's reach."""
    level = p.level
    points = p.points
    k, c = p.stiffness, p.damping
    ex, ey, ez = up[0], up[1], up[2]
    vx, vy, vz, wx, wy, wz = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    touched = False
    s0 = sx_ = sy_ = sz_ = sxx = syy = szz = sxy = sxz = syz = 0.0
    t0 = tx = ty = tz = txx = tyy = tzz = txy = txz = tyz = 0.0
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        d = level - (height + (x * ex + y * ey + z * ez))
        if not d > 0.0:
            continue
        touched = True
        ux = vx + (wy * z - wz * y)
        uy = vy + (wz * x - wx * z)
        uz = vz + (wx * y - wy * x)
        speed = ux * ex + uy * ey + uz * ez
        damper = c * min(d / ENGAGE, 1.0)
        normal = k * d - damper * speed
        if not normal > 0.0:  # lifting: neither damper nor friction
            continue
        gx, gy, gz = ux - speed * ex, uy - speed * ey, uz - speed * ez
        s = FRICTION * normal / math.sqrt((gx * gx + gy * gy + gz * gz) + SLIP * SLIP)
        t = damper - s
        s0 += s
        sx_ += s * x
        sy_ += s * y
        sz_ += s * z
        sxx += s * x * x
        syy += s * y * y
        szz += s * z * z
        sxy += s * x * y
        sxz += s * x * z
        syz += s * y * z
        ax, ay, az = y * ez - z * ey, z * ex - x * ez, x * ey - y * ex  # p × e
        t0 += t
        tx += t * ax
        ty += t * ay
        tz += t * az
        txx += t * ax * ax
        tyy += t * ay * ay
        tzz += t * az * az
        txy += t * ax * ay
        txz += t * ax * az
        tyz += t * ay * az
    if not touched:
        return False
    # the velocity block: Σ s I + Σ t e eᵀ
    out[0, 0] = -(s0 + t0 * ex * ex)
    out[1, 1] = -(s0 + t0 * ey * ey)
    out[2, 2] = -(s0 + t0 * ez * ez)
    out[0, 1] = out[1, 0] = -(t0 * ex * ey)
    out[0, 2] = out[2, 0] = -(t0 * ex * ez)
    out[1, 2] = out[2, 1] = -(t0 * ey * ez)
    # velocity × ω: Σ s (−[p]×) + e (Σ t (p × e))ᵀ, −[p]× = [[0, z, −y], [−z, 0, x], [y, −x, 0]]
    out[0, 3] = out[3, 0] = -(ex * tx)
    out[0, 4] = out[4, 0] = -(sz_ + ex * ty)
    out[0, 5] = out[5, 0] = -(-sy_ + ex * tz)
    out[1, 3] = out[3, 1] = -(-sz_ + ey * tx)
    out[1, 4] = out[4, 1] = -(ey * ty)
    out[1, 5] = out[5, 1] = -(sx_ + ey * tz)
    out[2, 3] = out[3, 2] = -(sy_ + ez * tx)
    out[2, 4] = out[4, 2] = -(-sx_ + ez * ty)
    out[2, 5] = out[5, 2] = -(ez * tz)
    # the ω block: Σ s (−[p]×²) + Σ t (p × e)(p × e)ᵀ, −[p]×² = |p|² I − p pᵀ
    out[3, 3] = -((syy + szz) + txx)
    out[4, 4] = -((sxx + szz) + tyy)
    out[5, 5] = -((sxx + syy) + tzz)
    out[3, 4] = out[4, 3] = -(-sxy + txy)
    out[3, 5] = out[5, 3] = -(-sxz + txz)
    out[4, 5] = out[5, 4] = -(-syz + tyz)
    return True
