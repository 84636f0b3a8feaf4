"""The free-surface scenes in 3D (scene.dim = 3): geometry of the tank (y up, z the depth),
the column's weight, walls that fill the kernel support, the depth boundary's checks, and the
figures (a mid-depth slice). The runs against the references are in
tests/numerics/test_scene_tanks_3d.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError
from sphframe.io.plotting import FieldPanel, draw

HYDRO = {"kind": "hydrostatic", "n": 8, "width": 0.5, "depth": 0.75, "dim": 3}
DAM = {"kind": "dam_break", "n": 6, "depth": 0.5, "tank_length": 2.0, "tank_height": 2.0, "dim": 3}


def _built(scene, **config):
    sim = Simulation.from_config({"scene": scene, **config})
    return sim, sim.scene.build(sim.build_context())


def _shepard_sums(sim, particles):
    r""":math:`\sum_j V_j W_{ij}` of every fluid particle over all particles (numpy brute force,
    minimum image along the periodic axes of the composition)."""
    x, f = particles["x"], particles.group("fluid")
    vol = particles["m"] / particles["rho"]
    h = sim.kernel.h_factor * sim.scene.spacing()
    ck = sim.kernel.compiled(h, 3)
    d = x[f][:, None, :] - x[None, :, :]
    lo, hi = sim.scene.box()
    for b in sim.boundaries:
        for ax in b.periodic_axes():
            length = hi[ax] - lo[ax]
            d[..., ax] -= length * np.round(d[..., ax] / length)
    q = np.sqrt((d * d).sum(axis=2)) / h
    w = np.zeros_like(q)
    near = q < ck.radius / h
    w[near] = [ck.w(float(v)) for v in q[near]]
    return (ck.norm * w * vol[None, :]).sum(axis=1), x[f]


@pytest.mark.parametrize("depth_boundary", ["walls", "periodic"])
def test_hydrostatic_tank_geometry_and_weight(depth_boundary):
    sim, p = _built({**HYDRO, "depth_boundary": depth_boundary})
    sc, dx = sim.scene, sim.scene.spacing()
    assert p.dim == 3 and p["x"].shape[1] == 3 and p["v"].shape[1] == 3
    nx, nz = round(sc.width / dx), sc.layers_z()
    assert nz == 6 and np.allclose(sc.box()[1], [nx * dx, sc.wall_height * sc.H0, nz * dx])
    f, w = p.group("fluid"), p.group("wall")
    xf, xw = p["x"][f], p["x"][w]
    assert len(xf) == nx * sc.n * nz
    # the fluid fills the plan; the walls stand outside it (below, beyond x, beyond z)
    assert xf[:, 0].min() > 0 and xf[:, 0].max() < nx * dx
    assert xf[:, 2].min() > 0 and xf[:, 2].max() < nz * dx
    outside = (xw[:, 1] < 0) | (xw[:, 0] < 0) | (xw[:, 0] > nx * dx)
    if depth_boundary == "walls":
        outside |= (xw[:, 2] < 0) | (xw[:, 2] > nz * dx)
        assert (xw[:, 2] < 0).any() and (xw[:, 2] > nz * dx).any()
    else:
        assert xw[:, 2].min() > 0 and xw[:, 2].max() < nz * dx
    assert outside.all()
    # mass rho0 dx^3: the column weighs rho0 g H0 per unit plan area
    assert np.allclose(p["m"], sc.rho0 * dx**3)
    weight = p["m"][f].sum() * sc.g / (nx * dx * nz * dx)
    assert math.isclose(weight, sc.rho0 * sc.g * sc.H0, rel_tol=1e-12)
    # every column of the plan holds the same compressed rows (a 2D column per (x, z))
    ys = np.sort(np.unique(np.round(xf[:, 1] / dx, 9)))
    assert len(ys) == sc.n
    assert sim.scene.constants()["g"] == [0.0, -sc.g, 0.0]


@pytest.mark.parametrize("depth_boundary", ["walls", "periodic"])
def test_walls_fill_the_kernel_support_in_3d(depth_boundary):
    # Sum_j V_j W_ij = 1 for every fluid particle whose support lies below the free surface:
    # the walls (bottom, ends, sides, edges and corners) complete the kernel wherever the
    # fluid touches them. Measured: within 2e-4 of 1 (quintic, h = dx); a missing corner
    # column or side wall leaves 0.55 to 0.9 there.
    sim, p = _built({**HYDRO, "depth_boundary": depth_boundary})
    s, xf = _shepard_sums(sim, p)
    radius = sim.kernel.radius(sim.kernel.h_factor * sim.scene.spacing())
    below = xf[:, 1] < xf[:, 1].max() - radius
    assert below.sum() >= 0.5 * len(xf)
    assert np.abs(s[below] - 1.0).max() < 2e-3, np.abs(s[below] - 1.0).max()


def test_dam_break_tank_geometry():
    sim, p = _built(DAM)
    sc, dx = sim.scene, sim.scene.spacing()
    nx, ny = sc.tank()
    nz = sc.layers_z()
    f = p.group("fluid")
    assert nz == 3 and len(p["x"][f]) == sc.n * 2 * sc.n * nz
    assert np.allclose(sc.box()[1], [nx * dx, ny * dx, nz * dx])
    # the column a x 2a x w against the back wall (x = 0), volume 2 a^2 w at rest
    xf = p["x"][f]
    assert xf[:, 0].max() < sc.a and xf[:, 1].max() < 2 * sc.a
    vol = (p["m"][f] / sc.rho0).sum()
    assert math.isclose(vol, 2 * sc.a**2 * nz * dx, rel_tol=1e-12)
    s, xf = _shepard_sums(sim, p)
    radius = sim.kernel.radius(sim.kernel.h_factor * dx)
    # inside the column: below its top and behind its front face x = a (both free surfaces)
    below = (xf[:, 1] < xf[:, 1].max() - radius) & (xf[:, 0] < sc.a - radius)
    # cubic spline, h = 1.3 dx, with the compressed rows against lattice walls: within 0.3 %
    assert np.abs(s[below] - 1.0).max() < 5e-3, np.abs(s[below] - 1.0).max()


@pytest.mark.parametrize("kind", ["hydrostatic", "dam_break"])
def test_depth_boundary_is_checked(kind):
    # deep enough for a periodic depth: 6 layers, two support radii are 6 and 5.2 spacings
    base = HYDRO if kind == "hydrostatic" else {**DAM, "depth": 1.0}
    with pytest.raises(ConfigError, match="scene.depth_boundary: 'periodic' needs dim = 3"):
        load_config({"scene": {**base, "dim": 2, "depth_boundary": "periodic"}})
    # periodic depth: the defaults add the periodic z axis
    cfg = load_config({"scene": {**base, "depth_boundary": "periodic"}})
    assert [b.kind for b in cfg.boundaries][-1] == "periodic"
    assert cfg.boundaries[-1].periodic_axes() == (2,)
    # ... which a composition may not drop
    adami = [b.model_dump(by_alias=True) for b in cfg.boundaries if b.kind == "adami_wall"]
    with pytest.raises(ConfigError, match=r"needs \{'kind': 'periodic', 'axes': \[2\]\}"):
        load_config({"scene": {**base, "depth_boundary": "periodic"}, "boundaries": adami})
    # walls across the depth and a periodic z axis contradict each other
    with pytest.raises(ConfigError, match="needs scene.depth_boundary = 'periodic'"):
        load_config({"scene": base, "boundaries": [*adami, {"kind": "periodic", "axes": [2]}]})
    # a periodic depth shorter than two support radii would meet particles twice
    with pytest.raises(ConfigError, match="shorter than two kernel support radii"):
        load_config({"scene": {**base, "depth": 0.1, "depth_boundary": "periodic"}})
    # 2D is unchanged: no periodic boundary, depth ignored, g has two components
    cfg2 = load_config({"scene": {**base, "dim": 2, "depth": 3.0}})
    assert [b.kind for b in cfg2.boundaries] == ["adami_wall"]
    assert cfg2.scene.constants()["g"] == [0.0, -cfg2.scene.g]


@pytest.mark.parametrize("kind", ["hydrostatic", "dam_break"])
def test_3d_figures_show_a_mid_depth_slice(kind, tmp_path):
    scene = HYDRO if kind == "hydrostatic" else DAM
    sim = Simulation.from_config({"scene": scene})
    sim.run(max_steps=3)
    figures = sim.scene.figures(sim.state, sim.recorder)
    fields = [pn for fig in figures for pn in fig.panels if isinstance(pn, FieldPanel)]
    assert len(fields) == 1
    x = np.asarray(fields[0].x)
    # one particle layer, the one nearest z = D/2, drawn in the x-y plane: also where the
    # layers straddle the plane (an even number of them: both were drawn, twice the density)
    assert x.shape[1] == 2 and "mid-depth slice" in fields[0].title
    st = sim.state
    z = st.particles["x"][st.free][:, 2]
    layers = np.unique(np.round(z / st.dx - 0.5))
    assert len(layers) % 2 == 0 or kind == "dam_break"  # the hydrostatic box straddles
    assert len(x) * len(layers) == st.free.stop - st.free.start
    for fig in figures:
        assert draw(fig, tmp_path).read_bytes()[:4] == b"\x89PNG"
    errors = sim.scene.errors(sim.state, sim.recorder)
    if kind == "hydrostatic":
        assert all(np.isfinite(v) for v in errors.values()), errors
    else:  # three steps reach no experimental point yet; the rest is measured
        assert errors["front_points"] == 0 and errors["wall_crossings"] == 0
        # three steps from rest: the bins still agree (measured 7e-5 a, a spacing is 0.17 a)
        assert 0 <= errors["front_spread_max"] < 0.01, errors
