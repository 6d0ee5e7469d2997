"""Exact submerged volume and centre of buoyancy of boxes, cylinders and spheres.

Conventions. Every shape is given in the vehicle's body frame. ``up`` (3,) is the unit world
+z seen in the body frame and ``ell`` the height of the flat water plane above the body
origin along ``up``: a body-frame point x is under water where ``up @ x <= ell``. Each
function returns, per shape, the submerged volume V [m³] and its first moment
M = ∫ x dV [m⁴] over the submerged part, in the body frame (the centre of buoyancy of the
shape is M / V where V > 0). Everything is plain numpy on arrays, vectorised over the shapes,
with no Python loop over shapes or triangles, so that it ports to numba as it is.

Closed triangle meshes (boxes). By the divergence theorem with the field (x − O)/3,
V = Σ_faces ∫ (x − O)·n dA / 3 and M = ∫ x dV is the sum over the faces of signed tetrahedra
with a common apex O: a triangle (a, b, c), counter-clockwise seen from outside, adds

    v = (a − O)·((b − O) × (c − O)) / 6,    m = v (O + a + b + c) / 4.

The submerged solid is bounded by the submerged parts of the faces plus a cap on the water
plane. Taking O = ell·up, which lies ON the water plane, every tetrahedron on the cap is flat
(zero volume and moment), so the cap never needs to be built: it suffices to clip each
triangle to the half-space up·x <= ell (0, 1, 2 or 3 of its vertices below, keeping its
orientation) and sum the cones from O over the clipped pieces. With 1 vertex below the piece
is the corner triangle at that vertex, with 2 below the triangle minus the corner at the
vertex above; a cone from O over part of the triangle's plane has the volume of the part's
area fraction, t_j t_l for a corner cut at the fractions t_j, t_l of its two edges (see
``triangles_below``). The sum over a closed surface's triangles is exact up to round-off
(1e-15 of the volume for O within a few sizes of the shape: the tetrahedra grow with the
distance of O, so the round-off does too).

Cylinders (centre c, unit axis a, radius r, length L). With the axis coordinate
s ∈ [−L/2, L/2], c_a = up·a, u⊥ = up − c_a a, sθ = |u⊥| and m = u⊥/sθ, the cross-section at
s is a disc whose points c + s a + ρ (ρ ⊥ a, |ρ| <= r) are wet where m·ρ <= δ(s) = h(s)/sθ,
h(s) = ell − up·c − c_a s being the height of the water above the axis point. The wet part
of the disc is a circular segment of area and first moment along m (about the disc centre)

    A(δ) = r² acos(−δ/r) + δ √(r² − δ²),    P(δ) = −(2/3) (r² − δ²)^{3/2}    (|δ| <= r),

πr² and 0 where δ >= r, 0 and 0 where δ <= −r. So V = ∫ A ds and
M = ∫ [A (c + s a) + P m] ds. The axis splits into a fully wet part (h >= q = r sθ), a
partial part (|h| < q) and a dry part (h <= −q), found without dividing by a small c_a (the
boundaries are clipped to the axis before the division). The wet part is integrated in
closed form; on the partial part, δ = r sin ψ turns the integrands into entire functions of
ψ, A = r² (ψ + π/2 + sin ψ cos ψ), P = −(2/3) r³ cos³ψ, ds ∝ cos ψ dψ, and s is affine in
sin ψ. The partial part is integrated by Gauss–Legendre in ψ (N_GAUSS nodes) with the
weights w_i cos ψ_i normalised to sum 1 (so a constant integrates exactly and a level axis,
where ψ is constant, gives L·A(δ) exactly), and the axis position of each node is
interpolated through sum-to-product identities (sin ψ_A − sin ψ = 2 cos((ψ_A + ψ)/2)
sin((ψ_A − ψ)/2)), which stay accurate when the axis is nearly level and ψ barely varies.
The integrands have frequencies up to 4 in ψ over at most [−π/2, π/2]: against adaptive
quadrature the error is 2e-7 of the volume with 8 nodes, 2e-10 with 10, 7e-14 with 12 and
round-off (3e-16) from 14; N_GAUSS = 16 keeps a margin. Vertical (sθ = 0) and level (c_a = 0)
axes, a plane through the centre and fully wet or dry cylinders need no special case and
produce no NaN and no floating-point warning.

Spheres (centre c, radius r). With h = clip(ell − up·c, −r, r) the height of the water plane
above the centre, the submerged cap has V = π (r + h)² (2r − h)/3 and
M = V c − (π/4) ((r − h)(r + h))² up.
"""

from __future__ import annotations

import numpy as np

#: Gauss–Legendre nodes of the cylinders' partial part; 16 reach round-off (see module doc).
N_GAUSS = 16
_GL_T, _GL_W = np.polynomial.legendre.leggauss(N_GAUSS)
_GL_UP, _GL_DOWN = 0.5 * (1.0 + _GL_T), 0.5 * (1.0 - _GL_T)

# The box's corners (signs along its axes) and its 12 faces, counter-clockwise seen from
# outside: corner k has signs ((k >> 0) & 1, (k >> 1) & 1, (k >> 2) & 1) mapped to ∓1.
_BOX_SIGNS = np.array([[2 * ((k >> i) & 1) - 1 for i in range(3)] for k in range(8)], float)
_BOX_FACES = np.array(
    [
        [0, 4, 6], [0, 6, 2],  # -x
        [1, 3, 7], [1, 7, 5],  # +x
        [0, 1, 5], [0, 5, 4],  # -y
        [2, 6, 7], [2, 7, 3],  # +y
        [0, 2, 3], [0, 3, 1],  # -z
        [4, 5, 7], [4, 7, 6],  # +z
    ]
)  # fmt: skip
_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])  # vertex k+1, k+2 (= k−1) of k


def box_volume(size: np.ndarray) -> np.ndarray:
    """The volume of boxes of edge lengths ``size`` (..., 3)."""
    size = np.asarray(size, dtype=float)
    return size[..., 0] * size[..., 1] * size[..., 2]


def cylinder_volume(radius: np.ndarray, length: np.ndarray) -> np.ndarray:
    """The volume π r² L of cylinders of ``radius`` and ``length``."""
    return np.pi * np.asarray(radius, dtype=float) ** 2 * np.asarray(length, dtype=float)


def sphere_volume(radius: np.ndarray) -> np.ndarray:
    """The volume 4/3 π r³ of spheres of ``radius``."""
    return (4.0 / 3.0) * np.pi * np.asarray(radius, dtype=float) ** 3


def box_triangles(size: np.ndarray, rotation: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The surface of a box as 12 triangles (12, 3, 3), counter-clockwise seen from outside.

    ``size`` (3,) are its edge lengths along its own axes, ``rotation`` (3, 3) holds those
    axes in the body frame as columns (a proper rotation: a reflection would turn the
    normals inwards) and ``centre`` (3,) its centre in the body frame. Leading batch
    dimensions broadcast: sizes (B, 3), rotations (B, 3, 3) and centres (B, 3) give
    (B, 12, 3, 3). Triangle t, vertex k is ``out[t, k]``.
    """
    half = 0.5 * np.asarray(size, dtype=float)[..., None, :] * _BOX_SIGNS  # (..., 8, 3)
    rotation = np.asarray(rotation, dtype=float)
    corners = np.einsum("...ij,...kj->...ki", rotation, half)
    corners = corners + np.asarray(centre, dtype=float)[..., None, :]
    return corners[..., _BOX_FACES, :]


def _tetra(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Signed volumes a·(b × c)/6 of tetrahedra with apex at the origin, rows of (T, 3)."""
    return (
        a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
        + a[:, 1] * (b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2])
        + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    ) / 6.0


def triangles_below(tri: np.ndarray, up: np.ndarray, ell: float) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle's contribution to the submerged volume and first moment of its solid.

    ``tri`` (T, 3, 3) are triangles (vertex k of triangle t is ``tri[t, k]``), each
    counter-clockwise seen from outside the closed surface it belongs to. Each is clipped to
    up·x <= ell and its piece taken as a signed tetrahedron fan with apex O = ell·up on the
    water plane (module doc). Returns vol (T,) [m³] and moment (T, 3) [m⁴]; summed over the
    triangles of a closed surface they give its exact submerged V and M = ∫ x dV.

    The clipping, in the triangle's plane: where the plane separates one vertex k (the
    "lonely" one) from the other two j = k+1, l = k+2, it cuts the edges k→j and k→l at the
    fractions t_j = d_k/(d_k − d_j) and t_l = d_k/(d_k − d_l) of the heights d above water,
    leaving the corner triangle (x_k, x_k + t_j (x_j − x_k), x_k + t_l (x_l − x_k)), of the
    triangle's orientation. A cone from O over a piece of the triangle's plane has the
    volume of the piece's area fraction, so the corner adds v_c = t_j t_l v_full and
    v_c (O + (sum of its vertices relative to O)/4). The submerged piece is the corner with
    k below (1 vertex below), the triangle minus the corner with k above (2 below), the
    whole triangle with 3 below and nothing with 0. Vertices on the plane count as below,
    so a piece that shrinks to the plane fades to zero continuously.
    """
    tri = np.asarray(tri, dtype=float)
    up = np.asarray(up, dtype=float)
    origin = ell * up
    rel = tri - origin  # vertices relative to O
    d = np.einsum("tvi,i->tv", rel, up)  # (T, 3) heights above the water plane
    below = d <= 0.0
    d_next, d_prev = d[:, _NEXT], d[:, _PREV]
    lonely = (below != below[:, _NEXT]) & (below != below[:, _PREV])  # (T, 3), <= 1 per row
    full = _tetra(rel[:, 0], rel[:, 1], rel[:, 2])
    # for every vertex taken as k (only the lonely one counts; elsewhere safe denominators)
    t_next = d / np.where(lonely, d - d_next, 1.0)
    t_prev = d / np.where(lonely, d - d_prev, 1.0)
    corner = np.where(lonely, np.where(below, 1.0, -1.0), 0.0) * t_next * t_prev * full[:, None]
    whole = np.where(below.sum(axis=1) >= 2, full, 0.0)
    vol = whole + corner.sum(axis=1)
    # vertex sums as weights on the vertices: whole triangle (1, 1, 1); the corner at k puts
    # 3 − t_j − t_l on x_k, t_j on x_j = x_{k+1} and t_l on x_l = x_{k+2}
    to_next, to_prev = corner * t_next, corner * t_prev
    weight = (
        whole[:, None] + 3.0 * corner - to_next - to_prev + to_next[:, _PREV] + to_prev[:, _NEXT]
    )
    moment = vol[:, None] * origin + np.einsum("tv,tvi->ti", weight, rel) / 4.0
    return vol, moment


def closed_below(
    tri: np.ndarray, owner: np.ndarray, count: int, up: np.ndarray, ell: float
) -> tuple[np.ndarray, np.ndarray]:
    """The submerged volume (count,) and first moment (count, 3) of closed triangle meshes.

    ``tri`` (T, 3, 3) are the triangles of ``count`` closed surfaces (outward orientation)
    and ``owner`` (T,) the index in [0, count) of the surface each belongs to.
    """
    vol, moment = triangles_below(tri, up, ell)
    owner = np.asarray(owner)
    out_vol = np.bincount(owner, weights=vol, minlength=count)
    out_moment = np.empty((count, 3))
    for k in range(3):
        out_moment[:, k] = np.bincount(owner, weights=moment[:, k], minlength=count)
    return out_vol, out_moment


def cylinders_below(
    centre: np.ndarray,
    axis: np.ndarray,
    radius: np.ndarray,
    length: np.ndarray,
    up: np.ndarray,
    ell: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The submerged volume (C,) and first moment (C, 3) of cylinders.

    ``centre`` (C, 3) and unit ``axis`` (C, 3) in the body frame, ``radius`` (C,) and
    ``length`` (C,) [m]. Wet part in closed form, partial part by Gauss–Legendre in ψ with
    δ = r sin ψ (module doc): exact to round-off for every orientation.
    """
    centre = np.asarray(centre, dtype=float)
    axis = np.asarray(axis, dtype=float)
    r = np.asarray(radius, dtype=float)
    half = 0.5 * np.asarray(length, dtype=float)
    up = np.asarray(up, dtype=float)
    ca = axis @ up
    perp = up - ca[:, None] * axis
    stheta = np.sqrt(np.einsum("ij,ij->i", perp, perp))
    m = perp / np.where(stheta > 0.0, stheta, 1.0)[:, None]
    # σ = sign(c_a) s runs down the water, h = h0 − |c_a| σ: the disc is fully wet on
    # [−L/2, σ1] (h >= q), partly on [σ1, σ2] (|h| < q) and dry on [σ2, L/2] (h <= −q)
    sign = np.where(ca < 0.0, -1.0, 1.0)
    slope = np.abs(ca)
    reach = slope * half  # how far h moves from h0 along the half axis
    h0 = ell - centre @ up
    q = r * stheta
    # the crossings σ = e/|c_a| of h = ±q, rows (+q, −q); the division only where they lie
    # inside, on a clipped numerator (no overflow), else the whole axis (e >= 0) or none
    level = np.stack((q, -q))
    e = h0 - level
    inside = np.abs(e) < reach
    ratio = np.clip(e, -reach, reach) / np.where(inside, slope, 1.0)
    sigma1, sigma2 = np.where(inside, ratio, np.where(e >= 0.0, half, -half))
    area = np.pi * r * r
    wet_len = sigma1 + half
    vol = area * wet_len
    axial = area * sign * wet_len * (sigma1 - half) / 2.0  # ∫ s ds over the wet part

    # partial part: ψ = asin(h/q) from ψ_A (at σ1, h = min(q, top end)) down to ψ_B
    ends = np.clip(h0 + np.stack((reach, -reach)), -q, q)
    h_ab = np.where(inside, level, ends) / np.where(q > 0.0, q, 1.0)
    psi_a, psi_b = np.arcsin(np.clip(h_ab, -1.0, 1.0))
    psi_m = (0.5 * (psi_a + psi_b))[:, None]
    psi_h = (0.5 * (psi_a - psi_b))[:, None]
    psi = psi_m + psi_h * _GL_T  # (C, N)
    sin, cos = np.sin(psi), np.abs(np.cos(psi))  # cos ψ >= 0 on [−π/2, π/2], never 0
    # each node's fraction g of the way from σ1 to σ2: (sin ψ_A − sin ψ)/(sin ψ_A − sin ψ_B)
    num = np.cos(psi_m + psi_h * _GL_UP) * np.sin(psi_h * _GL_DOWN)
    den = np.cos(psi_m) * np.sin(psi_h)  # 0 only where ψ_h = 0
    g = np.where(den != 0.0, num / np.where(den != 0.0, den, 1.0), _GL_DOWN)
    weight = _GL_W * cos  # ds ∝ cos ψ dψ, normalised: a constant integrates exactly
    weight = weight / weight.sum(axis=1, keepdims=True)
    r_ = r[:, None]
    # >= 0 (at ψ = −π/2 the float cos ψ = 6e-17 would leave −6e-17 r²)
    seg_area = weight * (r_ * r_) * np.maximum(psi + 0.5 * np.pi + sin * cos, 0.0)
    seg_moment = weight * ((-2.0 / 3.0) * r_ * r_ * r_) * (cos * cos * cos)
    part_len = sigma2 - sigma1
    a_mean = seg_area.sum(axis=1)
    vol = vol + part_len * a_mean
    # ∫ A s ds = sign ∫ A σ dσ with σ = σ1 + g (σ2 − σ1)
    axial = axial + sign * part_len * (sigma1 * a_mean + part_len * (seg_area * g).sum(axis=1))
    across = part_len * seg_moment.sum(axis=1)
    moment = vol[:, None] * centre + axial[:, None] * axis + across[:, None] * m
    return vol, moment


def spheres_below(
    centre: np.ndarray, radius: np.ndarray, up: np.ndarray, ell: float
) -> tuple[np.ndarray, np.ndarray]:
    """The submerged volume (S,) and first moment (S, 3) of spheres: exact spherical caps.

    ``centre`` (S, 3) in the body frame and ``radius`` (S,) [m].
    """
    centre = np.asarray(centre, dtype=float)
    r = np.asarray(radius, dtype=float)
    up = np.asarray(up, dtype=float)
    h = np.clip(ell - centre @ up, -r, r)
    vol = np.pi * (r + h) ** 2 * (2.0 * r - h) / 3.0
    lift = 0.25 * np.pi * ((r - h) * (r + h)) ** 2
    return vol, vol[:, None] * centre - lift[:, None] * up
