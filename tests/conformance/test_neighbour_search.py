"""Every registered neighbour search against the all-pairs reference.

Parametrised over ``registry.available("neighbour_search")`` by ``pytest_generate_tests``, so a
search installed by another package is tested with no edit here; ids read
``test_periodic[cell_list-2d]``.

Tolerance for ``kdtree``: cKDTree needs periodic coordinates in ``[0, L)``, so they are shifted
by ``lo`` and wrapped before the tree is built, and the tree evaluates distances (and periodic
images) with its own arithmetic. A pair whose distance is within a few ulps of r can therefore
be decided the other way than by the reference's ``sum(min_image(d)^2) <= r^2``. Such pairs are
ignored for kdtree when they lie within 1e-9 relative of r — far above rounding, far below any
physical spacing. The cell list computes distances exactly as the reference does and is held to
exact agreement.
"""

from __future__ import annotations

import functools
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphframe import registry
from sphframe.testing.neighbours import CLOUD_KINDS, check_search, clouds, reference

#: relative band around the radius in which a search may disagree with the reference
RTOL = {"kdtree": 1e-9}
DIMS = (1, 2, 3)

fast = settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def pytest_generate_tests(metafunc):
    if "search_name" in metafunc.fixturenames:
        names = registry.available("neighbour_search")
        metafunc.parametrize("search_name", names, ids=names)
    if "dim" in metafunc.fixturenames:
        metafunc.parametrize("dim", DIMS, ids=[f"{d}d" for d in DIMS])


def _check(search_name, cloud):
    search = registry.get("neighbour_search", search_name)()
    return check_search(
        search, cloud.x, cloud.radius, cloud.period, cloud.lo, rtol=RTOL.get(search_name, 0.0)
    )


# ---- hypothesis clouds ----------------------------------------------------------------------
@pytest.mark.parametrize("kind", CLOUD_KINDS)
@fast
@given(data=st.data())
def test_cloud(search_name, dim, kind, data):
    """Random clouds of each kind (see :func:`sphframe.testing.neighbours.clouds`)."""
    _check(search_name, data.draw(clouds(dim=dim, kinds=kind), label="cloud"))


# ---- fixed edge cases -----------------------------------------------------------------------
def _search(name):
    return registry.get("neighbour_search", name)()


def test_empty(search_name, dim):
    nl = _search(search_name).build(np.zeros((0, dim)), 0.1)
    assert nl.n == 0 and nl.n_pairs == 0 and nl.offsets.tolist() == [0]


def test_single_particle(search_name, dim):
    nl = _search(search_name).build(np.full((1, dim), 0.3), 0.1)
    assert nl.offsets.tolist() == [0, 1] and nl.indices.tolist() == [0]


def test_all_coincident(search_name, dim):
    x = np.full((7, dim), -2.5)
    nl = check_search(_search(search_name), x, 0.1)
    assert nl.n_pairs == 49


def test_zero_radius(search_name, dim):
    """r = 0: only coincident points are neighbours."""
    x = np.array([[0.0] * dim, [0.0] * dim, [1e-12] + [0.0] * (dim - 1), [1.0] * dim])
    nl = check_search(_search(search_name), x, 0.0)
    assert nl.counts().tolist() == [2, 2, 1, 1]


@pytest.mark.parametrize("ratio", [2.0, 2.5, 3.0, 3.5])
def test_few_periodic_cells(search_name, dim, ratio):
    """Box lengths of 2r .. 3.5r: one to three cells per periodic axis, wrap without double
    counting (a pair across the box face and inside it are the same pair)."""
    r = 0.25
    rng = np.random.default_rng(int(ratio * 10) + dim)
    length = ratio * r
    x = rng.uniform(0.0, length, (40, dim)) + 1.0
    x[:3, 0] = [1.0, 1.0 + length - 1e-12, 1.0 + length / 2]  # on and near the faces
    check_search(
        _search(search_name),
        x,
        r,
        np.full(dim, length),
        np.full(dim, 1.0),
        rtol=RTOL.get(search_name, 0.0),
    )


@functools.cache
def _larger_cloud(dim):
    rng = np.random.default_rng(dim)
    n = 4500  # above SERIAL_BELOW (sphframe.compile.jit): its threaded stages, two sort chunks
    side = n ** (1.0 / dim)
    x = rng.uniform(0.0, side, (n, dim))
    period = np.zeros(dim)
    period[0] = side
    return x, period, reference(x, 1.3, period)


def test_larger_cloud(search_name, dim):
    """Some thousands of points, periodic along axis 0 (the reference is computed once)."""
    x, period, ref = _larger_cloud(dim)
    check_search(_search(search_name), x, 1.3, period, rtol=RTOL.get(search_name, 0.0), ref=ref)


def test_one_dimensional_input(search_name):
    """Positions given as a flat array are 1D positions."""
    x = np.array([0.0, 0.05, 0.3, 0.31])
    nl = _search(search_name).build(x, 0.1)
    assert [sorted(r) for r in nl.as_sets()] == [[0, 1], [0, 1], [2, 3], [2, 3]]


def test_plugin_module_does_not_import_numba(search_name):
    """Listing plugins must stay free of numba (numba is imported in ``build``)."""
    module = registry.info("neighbour_search", search_name).value.split(":")[0]
    code = f"import sys, {module}; print('numba' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "False", f"importing {module} imports numba"


# ---- 3D: the reference itself, lattices and the scenes' tanks --------------------------------
def _brute_force_sets(x, radius, period):
    """Rows as sets by numpy broadcasting (minimum image per periodic axis): an oracle for the
    oracle, independent of sphframe.ops.pairs."""
    d = x[:, None, :] - x[None, :, :]
    for k, length in enumerate(period):
        if length > 0:
            d[..., k] -= length * np.round(d[..., k] / length)
    r2 = (d * d).sum(axis=2)
    return [set(np.flatnonzero(row <= radius * radius).tolist()) for row in r2]


@pytest.mark.parametrize("periodic", [False, True], ids=["open", "periodic"])
def test_reference_against_numpy_in_3d(periodic):
    """The all-pairs reference every search is held to, against numpy's broadcast distances on
    a 3D cloud (periodic in z and x, or open); pairs within 1e-9 r of the radius skipped."""
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 1.0, (300, 3)) * [1.0, 0.7, 0.6]
    period = np.array([1.0, 0.0, 0.6]) if periodic else np.zeros(3)
    r = 0.17
    got = reference(x, r, period if periodic else None).as_sets()
    want = _brute_force_sets(x, r, period)
    d = x[:, None, :] - x[None, :, :]
    for k, length in enumerate(period):
        if length > 0:
            d[..., k] -= length * np.round(d[..., k] / length)
    dist = np.sqrt((d * d).sum(axis=2))
    for i, (a, b) in enumerate(zip(got, want, strict=True)):
        diff = set(a) ^ b
        assert all(abs(dist[i, j] - r) <= 1e-9 * r for j in diff), (i, sorted(diff))


#: lattice points (i, j, k) with i^2 + j^2 + k^2 <= 6 (r = 2.6 dx, the cubic spline's support at
#: h = 1.3 dx): r3(0..6) = 1, 6, 12, 8, 6, 24, 24 (sums of three squares)
LATTICE_NEIGHBOURS_2_6 = 81


def test_3d_lattice_interior_counts(search_name):
    """On a cubic lattice (spacing 1, radius 2.6), every point at least 3 spacings from the
    faces has the 81 lattice points of the ball as neighbours; periodic in all three axes,
    every point has."""
    g = np.arange(9, dtype=float)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3) + 0.25
    search = _search(search_name)
    nl = check_search(search, x, 2.6, rtol=RTOL.get(search_name, 0.0))
    inner = np.all((x >= 3.25) & (x <= 5.25), axis=1)
    assert inner.sum() == 27
    assert (nl.counts()[inner] == LATTICE_NEIGHBOURS_2_6).all()
    nl = check_search(search, x, 2.6, np.full(3, 9.0), np.zeros(3), rtol=RTOL.get(search_name, 0.0))
    assert (nl.counts() == LATTICE_NEIGHBOURS_2_6).all()


@pytest.mark.parametrize("depth_boundary", ["walls", "periodic"])
def test_3d_dam_break_tank(search_name, depth_boundary):
    """The particles of the 3D dam break (fluid on compressed rows, walls on the lattice, so
    many distances are lattice distances), open or periodic in z, against the reference."""
    from sphframe import Simulation

    scene = {
        "kind": "dam_break",
        "n": 5,
        "dim": 3,
        "depth": 1.2,
        "tank_length": 2.0,
        "tank_height": 2.0,
        "depth_boundary": depth_boundary,
    }
    sim = Simulation.from_config({"scene": scene})
    particles = sim.scene.build(sim.build_context())
    x = particles["x"]
    lo, hi = sim.scene.box()
    period = np.array([0.0, 0.0, hi[2] - lo[2]]) if depth_boundary == "periodic" else None
    radius = sim.kernel.radius(sim.kernel.h_factor * sim.scene.spacing())
    nl = check_search(
        _search(search_name),
        x,
        radius,
        period,
        lo if period is not None else None,
        rtol=RTOL.get(search_name, 0.0),
    )
    assert nl.counts().max() <= LATTICE_NEIGHBOURS_2_6
