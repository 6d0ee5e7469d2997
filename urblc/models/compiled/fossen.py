"""Fossen's wrench and Jacobian (``urblc.models.fossen``) compiled: loops, no allocation.

``p`` is ``urblc.models.fossen.Params`` after ``urblc.models.compiled.prepare``. The wrench
sums in six scalars and writes ``out`` once (stores to ``out`` could alias the inputs, so
the compiler would reload them after every one). ``_nrt=False`` (the kernels allocate
nothing): numba's reference counting would otherwise count every array taken out of ``p``
up and down, atomically, at each call (14 of them: 150 ns of a 35 ns kernel).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def wrench(p, q, nu, rel, up, flow, out: np.ndarray) -> bool:
    """−C_A(ν_r) ν_r − M_A [ω_r × v_c; 0] − Hᵀ D_q |H ν_r| H ν_r, as the numpy kernel."""
    vx, vy, vz, wx, wy, wz = rel[0], rel[1], rel[2], rel[3], rel[4], rel[5]
    o0 = o1 = o2 = o3 = o4 = o5 = 0.0
    # each array taken out of ``p`` once: every take is a reference count up and down
    switches, M = p.switches, p.added_mass
    H, d = p.twist_at_point, p.quadratic_damping
    use_coriolis, use_quadratic, use_added = switches[0], switches[1], switches[2]
    if use_coriolis != 0.0:  # C_A(ν_r) ν_r = [ω × a_1; ω × a_2 + v × a_1], a = M_A ν_r
        a0 = a1 = a2 = a3 = a4 = a5 = 0.0
        for j in range(6):
            r = rel[j]
            a0 += M[0, j] * r
            a1 += M[1, j] * r
            a2 += M[2, j] * r
            a3 += M[3, j] * r
            a4 += M[4, j] * r
            a5 += M[5, j] * r
        o0 -= wy * a2 - wz * a1
        o1 -= wz * a0 - wx * a2
        o2 -= wx * a1 - wy * a0
        o3 -= (wy * a5 - wz * a4) + (vy * a2 - vz * a1)
        o4 -= (wz * a3 - wx * a5) + (vz * a0 - vx * a2)
        o5 -= (wx * a4 - wy * a3) + (vx * a1 - vy * a0)
    fx, fy, fz = flow[0], flow[1], flow[2]
    if use_added != 0.0 and (fx != 0.0 or fy != 0.0 or fz != 0.0):
        cx = wy * fz - wz * fy  # ω_r × v_c
        cy = wz * fx - wx * fz
        cz = wx * fy - wy * fx
        o0 -= M[0, 0] * cx + M[0, 1] * cy + M[0, 2] * cz
        o1 -= M[1, 0] * cx + M[1, 1] * cy + M[1, 2] * cz
        o2 -= M[2, 0] * cx + M[2, 1] * cy + M[2, 2] * cz
        o3 -= M[3, 0] * cx + M[3, 1] * cy + M[3, 2] * cz
        o4 -= M[4, 0] * cx + M[4, 1] * cy + M[4, 2] * cz
        o5 -= M[5, 0] * cx + M[5, 1] * cy + M[5, 2] * cz
    if use_quadratic != 0.0:  # −Hᵀ (d_q |H ν_r| H ν_r)
        for k in range(6):
            s = (
                H[k, 0] * vx
                + H[k, 1] * vy
                + H[k, 2] * vz
                + H[k, 3] * wx
                + H[k, 4] * wy
                + H[k, 5] * wz
            )
            f = d[k] * abs(s) * s
            o0 -= H[k, 0] * f
            o1 -= H[k, 1] * f
            o2 -= H[k, 2] * f
            o3 -= H[k, 3] * f
            o4 -= H[k, 4] * f
            o5 -= H[k, 5] * f
    out[0] = o0
    out[1] = o1
    out[2] = o2
    out[3] = o3
    out[4] = o4
    out[5] = o5
    return True


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def jacobian(p, q, nu, rel, up, out: np.ndarray) -> bool:
    """−Hᵀ diag(2 d_q |H ν_r|) H into ``out``; False without quadratic damping."""
    if p.switches[1] == 0.0:
        return False
    H = p.twist_at_point
    d = p.quadratic_damping
    vx, vy, vz, wx, wy, wz = rel[0], rel[1], rel[2], rel[3], rel[4], rel[5]
    g0 = g1 = g2 = g3 = g4 = g5 = 0.0
    for k in range(6):
        s = H[k, 0] * vx + H[k, 1] * vy + H[k, 2] * vz + H[k, 3] * wx + H[k, 4] * wy + H[k, 5] * wz
        g = 2.0 * d[k] * abs(s)
        if k == 0:
            g0 = g
        elif k == 1:
            g1 = g
        elif k == 2:
            g2 = g
        elif k == 3:
            g3 = g
        elif k == 4:
            g4 = g
        else:
            g5 = g
    for i in range(6):
        for j in range(i, 6):
            e = -(
                g0 * H[0, i] * H[0, j]
                + g1 * H[1, i] * H[1, j]
                + g2 * H[2, i] * H[2, j]
                + g3 * H[3, i] * H[3, j]
                + g4 * H[4, i] * H[4, j]
                + g5 * H[5, i] * H[5, j]
            )
            out[i, j] = e
            out[j, i] = e
    return True
