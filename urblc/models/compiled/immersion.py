"""Submerged volume and first moment of one box triangle, cylinder or sphere, compiled.

The numba ports of ``urblc.models.immersion`` (its module doc has the derivations), one
shape per call, returning (V, M_x, M_y, M_z) in registers: nothing is allocated. The
conventions are those of the numpy module: ``ux, uy, uz`` world +z in the body frame and
``ell`` the water plane's height above the body origin along it (x is under water where
up·x <= ell). Cylinders integrate the partial part with the same Gauss–Legendre nodes,
normalising the weights once at the end (equal to round-off).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# urblc.models.immersion.N_GAUSS, written out: numba freezes globals into its on-disk cache,
# which only a change of this file invalidates (a test checks that they agree)
N_GAUSS = 16
GL_T, GL_W = np.polynomial.legendre.leggauss(N_GAUSS)
GL_UP, GL_DOWN = 0.5 * (1.0 + GL_T), 0.5 * (1.0 - GL_T)


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def triangle_below(tri, t, ux, uy, uz, ell):
    """Triangle ``tri[t]``'s part of its closed surface's submerged (V, M_x, M_y, M_z).

    Its piece under up·x <= ell as a signed cone from O = ell·up (``triangles_below``).
    """
    ox, oy, oz = ell * ux, ell * uy, ell * uz
    ax, ay, az = tri[t, 0, 0] - ox, tri[t, 0, 1] - oy, tri[t, 0, 2] - oz
    bx, by, bz = tri[t, 1, 0] - ox, tri[t, 1, 1] - oy, tri[t, 1, 2] - oz
    cx, cy, cz = tri[t, 2, 0] - ox, tri[t, 2, 1] - oy, tri[t, 2, 2] - oz
    da = ax * ux + ay * uy + az * uz  # heights above the water plane
    db = bx * ux + by * uy + bz * uz
    dc = cx * ux + cy * uy + cz * uz
    below_a, below_b, below_c = da <= 0.0, db <= 0.0, dc <= 0.0
    count = int(below_a) + int(below_b) + int(below_c)
    if count == 0:  # all above water: nothing (as the numpy kernel's zero weights give)
        return 0.0, 0.0, 0.0, 0.0
    full = (ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)) / 6.0
    count = int(below_a) + int(below_b) + int(below_c)
    whole = full if count >= 2 else 0.0
    wa = wb = wc = whole
    corner = 0.0
    if count == 1 or count == 2:
        # the lonely vertex k and its next j = k+1, l = k+2 (weights: on k, j, l)
        if below_a != below_b and below_a != below_c:
            dk, dj, dl, below = da, db, dc, below_a
            lonely = 0
        elif below_b != below_c and below_b != below_a:
            dk, dj, dl, below = db, dc, da, below_b
            lonely = 1
        else:
            dk, dj, dl, below = dc, da, db, below_c
            lonely = 2
        t_next = dk / (dk - dj)
        t_prev = dk / (dk - dl)
        corner = (1.0 if below else -1.0) * t_next * t_prev * full
        to_next, to_prev = corner * t_next, corner * t_prev
        on_k = whole + 3.0 * corner - to_next - to_prev
        on_j = whole + to_next
        on_l = whole + to_prev
        if lonely == 0:
            wa, wb, wc = on_k, on_j, on_l
        elif lonely == 1:
            wb, wc, wa = on_k, on_j, on_l
        else:
            wc, wa, wb = on_k, on_j, on_l
    vol = whole + corner
    mx = vol * ox + (wa * ax + wb * bx + wc * cx) / 4.0
    my = vol * oy + (wa * ay + wb * by + wc * cy) / 4.0
    mz = vol * oz + (wa * az + wb * bz + wc * cz) / 4.0
    return vol, mx, my, mz


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _crossing(e, inside, reach, slope, half):
    """σ = e/|c_a| where h crosses a level inside the axis, else the end it lies beyond."""
    if inside:
        return min(max(e, -reach), reach) / slope
    return half if e >= 0.0 else -half


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def cylinder_below(centre, axis, size, i, ux, uy, uz, ell):
    """Cylinder i's submerged (V, M_x, M_y, M_z) (``cylinders_below``).

    ``centre`` and unit ``axis`` (C, 3), ``size`` (C, 2) radius and length.
    """
    cx, cy, cz = centre[i, 0], centre[i, 1], centre[i, 2]
    ax, ay, az = axis[i, 0], axis[i, 1], axis[i, 2]
    r, half = size[i, 0], 0.5 * size[i, 1]
    ca = ax * ux + ay * uy + az * uz
    px, py, pz = ux - ca * ax, uy - ca * ay, uz - ca * az
    stheta = math.sqrt(px * px + py * py + pz * pz)
    norm = stheta if stheta > 0.0 else 1.0
    mx, my, mz = px / norm, py / norm, pz / norm
    sign = -1.0 if ca < 0.0 else 1.0
    slope = abs(ca)
    reach = slope * half
    h0 = ell - (cx * ux + cy * uy + cz * uz)
    q = r * stheta
    # the crossings of h = +q (σ1) and h = −q (σ2), clipped to the axis
    e1, e2 = h0 - q, h0 + q
    inside1, inside2 = abs(e1) < reach, abs(e2) < reach
    sigma1 = _crossing(e1, inside1, reach, slope, half)
    sigma2 = _crossing(e2, inside2, reach, slope, half)
    area = math.pi * r * r
    wet_len = sigma1 + half
    vol = area * wet_len
    axial = area * sign * wet_len * (sigma1 - half) / 2.0
    part_len = sigma2 - sigma1
    if part_len == 0.0:  # all wet or all dry: the partial part adds exactly nothing
        return vol, vol * cx + axial * ax, vol * cy + axial * ay, vol * cz + axial * az
    # the partial part: ψ from ψ_A (at σ1) down to ψ_B (at σ2)
    qn = q if q > 0.0 else 1.0
    h_a = (q if inside1 else min(max(h0 + reach, -q), q)) / qn
    h_b = (-q if inside2 else min(max(h0 - reach, -q), q)) / qn
    psi_a = math.asin(min(max(h_a, -1.0), 1.0))
    psi_b = math.asin(min(max(h_b, -1.0), 1.0))
    psi_m, psi_h = 0.5 * (psi_a + psi_b), 0.5 * (psi_a - psi_b)
    den = math.cos(psi_m) * math.sin(psi_h)
    r2, r3 = r * r, r * r * r
    wsum = a_sum = g_sum = p_sum = 0.0
    for n in range(N_GAUSS):
        psi = psi_m + psi_h * GL_T[n]
        sin, cos = math.sin(psi), abs(math.cos(psi))
        if den != 0.0:
            g = math.cos(psi_m + psi_h * GL_UP[n]) * math.sin(psi_h * GL_DOWN[n]) / den
        else:
            g = GL_DOWN[n]
        w = GL_W[n] * cos
        seg = w * r2 * max(psi + 0.5 * math.pi + sin * cos, 0.0)
        wsum += w
        a_sum += seg
        g_sum += seg * g
        p_sum += w * (cos * cos * cos)
    a_mean, g_mean = a_sum / wsum, g_sum / wsum
    vol = vol + part_len * a_mean
    axial = axial + sign * part_len * (sigma1 * a_mean + part_len * g_mean)
    across = part_len * ((-2.0 / 3.0) * r3) * (p_sum / wsum)
    return (
        vol,
        vol * cx + axial * ax + across * mx,
        vol * cy + axial * ay + across * my,
        vol * cz + axial * az + across * mz,
    )


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def sphere_below(centre, radius, i, ux, uy, uz, ell):
    """Sphere i's submerged (V, M_x, M_y, M_z): the spherical cap (``spheres_below``)."""
    cx, cy, cz = centre[i, 0], centre[i, 1], centre[i, 2]
    r = radius[i]
    h = min(max(ell - (cx * ux + cy * uy + cz * uz), -r), r)
    vol = math.pi * (r + h) ** 2 * (2.0 * r - h) / 3.0
    lift = 0.25 * math.pi * ((r - h) * (r + h)) ** 2
    return vol, vol * cx - lift * ux, vol * cy - lift * uy, vol * cz - lift * uz
