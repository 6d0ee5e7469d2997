"""The numba kernels (urblc.models.compiled) equal the numpy ones, to round-off.

For each force model with runtime kernels, over random states (attitudes, heights across
the surface and the floor, twists, flows) on the bundled vehicles' arrays and on small
shapes: the compiled ``wrench``/``jacobian`` return the numpy kernel's bool and, where
True, its numbers within 1e-12 of the size of the terms they sum.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("numba")

from urblc.models import fossen
from urblc.models.compiled import prepare

ROUND_OFF = 1e-12
SETTINGS = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)

unit_float = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = st.tuples(unit_float, unit_float, unit_float, unit_float).filter(
    lambda x: sum(c * c for c in x) > 1e-2
)
twists = st.tuples(*[st.floats(-3.0, 3.0, allow_nan=False)] * 6)
flows = st.one_of(st.just((0.0, 0.0, 0.0)), st.tuples(*[st.floats(-2.0, 2.0)] * 3))


def state(quat, height, twist, flow, nq=7):
    """q (root at ``height``), ν, ν_r = ν − [flow; 0], up (world +z in body axes), flow."""
    x, y, z, w = np.asarray(quat) / np.linalg.norm(quat)
    q = np.zeros(nq)
    q[2], q[3:7] = height, (x, y, z, w)
    # the third row of R (body → world): world +z in body axes
    up = np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
    nu, flow = np.array(twist, dtype=float), np.array(flow, dtype=float)
    rel = nu.copy()
    rel[:3] -= flow
    return q, nu, rel, up, flow


def kernels(model_module: str):
    """The compiled module a model names, and the model itself."""
    model = importlib.import_module(f"urblc.models.{model_module}").MODEL
    assert model.compiled == f"urblc.models.compiled.{model_module}"
    return model, importlib.import_module(model.compiled)


def same_wrench(model, compiled, params, args, scale):
    """Both wrenches: same bool, and equal to ROUND_OFF × scale where True."""
    ref, got = np.full(6, np.nan), np.full(6, np.nan)
    hit = model.wrench(params, *args, ref)
    assert compiled.wrench(prepare(params), *args, got) is hit
    if hit:
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=ROUND_OFF * scale)
    return hit


def same_jacobian(model, compiled, params, args, scale):
    """Both Jacobians: same bool, and equal to ROUND_OFF × scale where True."""
    ref, got = np.full((6, 6), np.nan), np.full((6, 6), np.nan)
    hit = model.jacobian(params, *args, ref)
    assert compiled.jacobian(prepare(params), *args, got) is hit
    if hit:
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=ROUND_OFF * scale)
    return hit


def vehicle_params(vehicle, name):
    return next(m.params for m in vehicle.models if m.name == name)


# --- prepare -----------------------------------------------------------------------------
def test_prepare_makes_floats_of_0d_arrays_and_float64_c_arrays_of_the_rest():
    from typing import NamedTuple

    class P(NamedTuple):
        level: np.ndarray
        flags: np.ndarray
        index: np.ndarray
        points: np.ndarray
        ready: float

    fortran = np.asfortranarray(np.arange(6.0).reshape(2, 3))
    frozen = np.arange(3, dtype=np.float32)
    frozen.flags.writeable = False
    p = prepare(P(np.array(2.5), np.array([True, False]), np.arange(3, dtype=np.int32),
                  fortran, 1.0))  # fmt: skip
    assert type(p) is P
    assert type(p.level) is float and p.level == 2.5
    assert p.flags.dtype == np.float64 and p.flags.tolist() == [1.0, 0.0]
    assert p.index.dtype == np.int64 and p.index.tolist() == [0, 1, 2]
    assert p.points.flags.c_contiguous and p.points.tolist() == fortran.tolist()
    assert p.ready == 1.0
    q = prepare(P(np.array(0.0), np.zeros(0, bool), np.zeros(0, int), frozen, 2.0))
    assert q.points.dtype == np.float64 and q.points.flags.writeable


# --- fossen ------------------------------------------------------------------------------
def _fossen_cases(bluerov2, bluerov2_fossen):
    """The bundled Fossen terms and synthetic ones with every switch on, off the origin."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=(6, 6))
    added = a @ a.T + np.diag([5.0, 8.0, 9.0, 0.2, 0.3, 0.1])
    quadratic = np.array([20.0, 30.0, 40.0, 1.0, 2.0, 0.5])
    point = np.array([0.05, -0.02, 0.11])
    return [
        vehicle_params(bluerov2, "fossen"),
        vehicle_params(bluerov2_fossen, "fossen"),
        fossen.terms(added, np.diag(np.ones(6)), quadratic, point, coriolis=True),
        fossen.terms(added, np.zeros((6, 6)), np.zeros(6), point, coriolis=False),
        fossen.terms(np.zeros((6, 6)), np.zeros((6, 6)), quadratic, np.zeros(3)),
    ]


def _fossen_scale(p, rel, flow):
    size = np.abs(p.added_mass).max() * np.abs(rel).max() * (np.abs(rel).max() + np.abs(flow).max())
    at_point = np.abs(p.twist_at_point).sum(axis=1).max() * np.abs(rel).max()
    quadratic = np.abs(p.quadratic_damping).max() * at_point**2 * 3
    return 36 * (size + quadratic) + 1e-300


@pytest.fixture(scope="module")
def fossen_cases(bluerov2, bluerov2_fossen):
    return _fossen_cases(bluerov2, bluerov2_fossen)


@SETTINGS
@given(quat=quaternions, twist=twists, flow=flows)
def test_fossen_kernels_equal_numpy(fossen_cases, quat, twist, flow):
    model, compiled = kernels("fossen")
    q, nu, rel, up, flow = state(quat, -1.0, twist, flow)
    for p in fossen_cases:
        scale = _fossen_scale(p, rel, flow)
        assert same_wrench(model, compiled, p, (q, nu, rel, up, flow), scale)
        same_jacobian(model, compiled, p, (q, nu, rel, up), scale)


def test_fossen_jacobian_is_false_without_quadratic_damping(fossen_cases):
    model, compiled = kernels("fossen")
    q, nu, rel, up, _ = state((0, 0, 0, 1), 0.0, (1.0,) * 6, (0.0,) * 3)
    out = np.full((6, 6), 7.0)
    assert compiled.jacobian(prepare(fossen_cases[3]), q, nu, rel, up, out) is False
    assert model.jacobian(fossen_cases[3], q, nu, rel, up, out) is False


# --- the on-disk cache -------------------------------------------------------------------
def test_a_second_process_loads_the_kernels_from_the_cache(fossen_cases, tmp_path):
    """cache=True: what one process compiled, the next one loads (no compile)."""
    code = (
        "import numpy as np\n"
        "from urblc.models import fossen\n"
        "from urblc.models.compiled import prepare, fossen as k\n"
        "p = prepare(fossen.terms(np.eye(6), np.eye(6), np.ones(6), np.zeros(3)))\n"
        "z = np.zeros(6)\n"
        "k.wrench(p, np.zeros(7), z, z, np.array([0, 0, 1.0]), np.zeros(3), np.empty(6))\n"
        "k.jacobian(p, np.zeros(7), z, z, np.array([0, 0, 1.0]), np.empty((6, 6)))\n"
        "hits = [sum(f.stats.cache_hits.values()) for f in (k.wrench, k.jacobian)]\n"
        "print(*hits)\n"
    )
    run = [sys.executable, "-c", code]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # a cache of its own: empty
    first = subprocess.run(run, capture_output=True, text=True, timeout=300, check=True, env=env)
    assert first.stdout.split() == ["0", "0"], first.stdout + first.stderr
    again = subprocess.run(run, capture_output=True, text=True, timeout=300, check=True, env=env)
    assert again.stdout.split() == ["1", "1"], again.stdout + again.stderr


# --- seabed ------------------------------------------------------------------------------
def _seabed_cases(bluerov2, bluerov2_urbl):
    """The bundled floors (336 and 320 contact points) and a box's eight corners."""
    from urblc.models import seabed

    corners = np.array([[x, y, z] for x in (-0.2, 0.3) for y in (-0.1, 0.1) for z in (-0.1, 0.05)])
    return [
        vehicle_params(bluerov2, "seabed"),
        vehicle_params(bluerov2_urbl, "seabed"),
        seabed.seabed_params(corners, 12.0, 9.81, -2.0),
    ]


@pytest.fixture(scope="module")
def seabed_cases(bluerov2, bluerov2_urbl):
    return _seabed_cases(bluerov2, bluerov2_urbl)


def _seabed_scales(p, q, nu, up):
    """Σ over the touching points of |force| (1 + |p|), and of (c + s)(1 + |p|)²."""
    from urblc.models import seabed

    contact = seabed._contact(p, float(q[2]), up, nu)
    if contact is None:
        return 1.0, 1.0
    point, force, _, damping, slip = contact
    arm = 1.0 + np.linalg.norm(point, axis=1)
    return float((np.abs(force).sum(axis=1) * arm).sum()), float(((damping + slip) * arm**2).sum())


@SETTINGS
@given(
    quat=quaternions,
    # from under the floor to out of its reach (0.31 m for the BlueROV2), and far above it
    above=st.one_of(st.floats(-0.15, 0.45), st.just(10.0)),
    twist=st.tuples(*[st.floats(-0.5, 0.5, allow_nan=False)] * 6),
    flow=flows,
)
def test_seabed_kernels_equal_numpy(seabed_cases, quat, above, twist, flow):
    model, compiled = kernels("seabed")
    hits = set()
    for p in seabed_cases:
        q, nu, rel, up, flow = state(quat, float(p.level) + above, twist, flow)
        force, stiff = _seabed_scales(p, q, nu, up)
        hit = same_wrench(model, compiled, p, (q, nu, rel, up, flow), force)
        assert same_jacobian(model, compiled, p, (q, nu, rel, up), stiff) is hit
        hits.add(hit)
    if above >= 0.45:
        assert hits == {False}


def test_seabed_kernels_see_resting_sliding_and_lifting_points(seabed_cases):
    """The three branches of a point's force: held (no slip), sliding, lifting (f_n = 0)."""
    model, compiled = kernels("seabed")
    p = seabed_cases[2]  # corners at z = −0.1 and 0.05: the lower four touch 1 mm deep
    for twist in [(0.0,) * 6, (0.3, -0.2, 0.0, 0.0, 0.0, 0.4), (0.0, 0.0, 5.0, 0.1, 0.0, 0.0)]:
        q, nu, rel, up, flow = state((0, 0, 0, 1), float(p.level) + 0.099, twist, (0.0,) * 3)
        force, stiff = _seabed_scales(p, q, nu, up)
        assert same_wrench(model, compiled, p, (q, nu, rel, up, flow), force)
        assert same_jacobian(model, compiled, p, (q, nu, rel, up), stiff)


def test_the_compiled_seabed_has_the_models_constants():
    from urblc.models import seabed
    from urblc.models.compiled import seabed as compiled

    assert (compiled.FRICTION, compiled.SLIP, compiled.ENGAGE) == (
        seabed.FRICTION,
        seabed.SLIP,
        seabed.ENGAGE,
    )


# --- immersion: one shape at a time ------------------------------------------------------
def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _rotation(quat):
    x, y, z, w = np.asarray(quat) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _compiled_rows(function, count, *args):
    """(V, M) of each shape by the compiled one-shape function: (count,), (count, 3)."""
    rows = np.array([function(*args[:-4], i, *args[-4:]) for i in range(count)]).reshape(-1, 4)
    return rows[:, 0], rows[:, 1:]


def _same_shapes(ref, got, size):
    np.testing.assert_allclose(got[0], ref[0], rtol=0.0, atol=ROUND_OFF * size**3)
    np.testing.assert_allclose(got[1], ref[1], rtol=0.0, atol=ROUND_OFF * size**4)


centres = st.tuples(*[st.floats(-0.5, 0.5)] * 3)
sizes = st.floats(0.0, 0.6)


@SETTINGS
@given(
    attitude=quaternions,
    water=quaternions,
    centre=centres,
    size=st.tuples(sizes, sizes, sizes),
    ell=st.floats(-1.0, 1.0),
)
def test_box_triangles_equal_numpy(attitude, water, centre, size, ell):
    from urblc.models import immersion
    from urblc.models.compiled import immersion as compiled

    tri = immersion.box_triangles(np.array(size), _rotation(attitude), np.array(centre))
    up = _rotation(water)[2]
    got = _compiled_rows(compiled.triangle_below, len(tri), tri, *up, ell)
    _same_shapes(immersion.triangles_below(tri, up, ell), got, 1.0 + abs(ell))


@SETTINGS
@given(
    axis=st.one_of(quaternions, st.sampled_from(["up", "down", "level", "near-level"])),
    water=quaternions,
    centre=centres,
    radius=sizes,
    length=st.floats(0.0, 1.0),
    ell=st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1e300, 1e300])),
)
def test_cylinders_equal_numpy(axis, water, centre, radius, length, ell):
    from urblc.models import immersion
    from urblc.models.compiled import immersion as compiled

    up = _rotation(water)[2]
    level = _unit(np.cross(up, [0.3, 1.0, -0.2]))
    axes = {"up": up, "down": -up, "level": level, "near-level": _unit(level + 1e-9 * up)}
    a = axes[axis] if isinstance(axis, str) else _rotation(axis)[:, 2]
    c, a, size = np.array([centre]), np.array([a]), np.array([[radius, length]])
    ref = immersion.cylinders_below(c, a, size[:, 0], size[:, 1], up, ell)
    got = _compiled_rows(compiled.cylinder_below, 1, c, a, size, *up, ell)
    _same_shapes(ref, got, 1.0)


@SETTINGS
@given(water=quaternions, centre=centres, radius=sizes, ell=st.floats(-1.0, 1.0))
def test_spheres_equal_numpy(water, centre, radius, ell):
    from urblc.models import immersion
    from urblc.models.compiled import immersion as compiled

    up = _rotation(water)[2]
    c, r = np.array([centre]), np.array([radius])
    got = _compiled_rows(compiled.sphere_below, 1, c, r, *up, ell)
    _same_shapes(immersion.spheres_below(c, r, up, ell), got, 1.0)


def test_the_compiled_cylinders_have_the_models_nodes():
    from urblc.models import immersion
    from urblc.models.compiled import immersion as compiled

    assert compiled.N_GAUSS == immersion.N_GAUSS


# --- surface -----------------------------------------------------------------------------
def _surface_cases(bluerov2, bluerov2_urbl):
    """The bundled shapes (boxes and cylinders) and a vehicle of each kind of shape: a box,
    a cylinder, a sphere and a link without primitives (a cube), off the root."""
    from urblc.models import surface
    from urblc.models.base import LinkField

    def link(name, volume, cob):
        cob = np.array(cob, dtype=float)
        return LinkField(name, 1.0, volume, cob, cob, np.zeros((3, 3)), 0.0)

    def pose(quat, centre):
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = _rotation(quat), centre
        return out

    links = [
        link("box", 0.3 * 0.2 * 0.1, (0.1, 0.0, 0.05)),
        link("tube", np.pi * 0.05**2 * 0.4, (-0.1, 0.15, -0.05)),
        link("ball", 4 / 3 * np.pi * 0.08**3, (0.0, -0.2, 0.1)),
        link("mesh", 0.002, (0.2, 0.1, -0.1)),
    ]
    shapes = {
        "box": [("box", (0.3, 0.2, 0.1), pose((0.1, 0.2, 0.0, 1.0), (0.1, 0.0, 0.05)))],
        "tube": [("cylinder", (0.05, 0.4), pose((0.0, 0.7, 0.0, 0.7), (-0.1, 0.15, -0.05)))],
        "ball": [("sphere", (0.08,), pose((0, 0, 0, 1), (0.0, -0.2, 0.1)))],
    }
    return [
        vehicle_params(bluerov2, "surface"),
        vehicle_params(bluerov2_urbl, "surface"),
        surface.surface_params(links, shapes, 1000.0, 9.81, 0.5),
    ]


@pytest.fixture(scope="module")
def surface_cases(bluerov2, bluerov2_urbl):
    return _surface_cases(bluerov2, bluerov2_urbl)


@SETTINGS
@given(
    quat=quaternions,
    # from deep under (out of reach, 0.31 m for the BlueROV2) to flying over the surface
    under=st.one_of(st.floats(-0.5, 0.5), st.just(-5.0)),
    twist=twists,
    flow=flows,
)
def test_surface_kernel_equals_numpy(surface_cases, quat, under, twist, flow):
    model, compiled = kernels("surface")
    hits = set()
    for p in surface_cases:
        q, nu, rel, up, flow = state(quat, float(p.level) + under, twist, flow)
        # every shape's lift fully submerged, times (1 + its lever arm): the terms' size
        scale = float(p.full[0]) * (1.0 + float(p.reach) + abs(under))
        hits.add(same_wrench(model, compiled, p, (q, nu, rel, up, flow), scale))
    if under == -5.0:
        assert hits == {False}


def test_surface_kernel_at_the_bundled_waterline(bluerov2, surface_cases):
    """The BlueROV2 floating level at its waterline (half its hull in the air): both True."""
    model, compiled = kernels("surface")
    p = surface_cases[0]
    for height in (0.0, 0.1, 0.2):
        q, nu, rel, up, flow = state((0, 0, 0, 1), height, (0.0,) * 6, (0.0,) * 3)
        assert same_wrench(model, compiled, p, (q, nu, rel, up, flow), float(p.full[0]))
