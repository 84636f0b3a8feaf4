"""Gauges (issue 16, part B) against the hydrostatic column: probes read rho0 g d, the height
gauge reads the column's height and the force gauge on the tank gives the fluid's weight.

One settled run of the 2D hydrostatic scene (n = 20: 400 fluid particles, 1 s, about three
acoustic periods 4 H / c0 and the scene's own settling time) serves the tests that need one.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from sphframe.solver.simulation import Simulation

N = 20
DEPTHS = (0.25, 0.5, 0.75)  # below the surface, in units of H0


def _config(t_end: float) -> dict:
    gauges = [
        {"kind": "probe", "name": f"p{k}", "point": [0.5, 1.0 - d], "every": 0.05}
        for k, d in enumerate(DEPTHS)
    ]
    gauges += [
        {"kind": "height", "name": "h", "position": [0.5], "every": 0.05},
        {"kind": "front", "name": "front", "every": 0.05},
    ]
    gauges += [
        {"kind": "force", "name": f"f_{part}", "part": part, "component": "y", "every": 0.05}
        for part in ("wall", "bottom", "left", "right")
    ]
    return {"scene": {"kind": "hydrostatic", "n": N, "t_end": t_end}, "gauges": gauges}


@pytest.fixture(scope="module")
def settled():
    sim = Simulation.from_config(_config(1.0))
    sim.run(check=False)
    return sim


def _surface(sim) -> float:
    """The height H of the weakly compressible column (its compressed rows' top)."""
    return sim.scene.rows(sim.state.eos)[3]


def test_a_probe_in_fluid_at_rest_reads_rho0_g_d(settled):
    """After settling, each probe reads rho0 g d, d the depth below the column's surface H.

    Tolerance 1 % of rho0 g d, the issue's bound for pressure gauges after settling. What the
    reading may differ by: the weakly compressible model's own excess, p = rho0 g d (1 + g d /
    2 c0^2 + ...), at most g d / 2 c0^2 = 0.375 % at d = 0.75 H0 (c0 = 10 sqrt(g H0)), and what
    is left of the column's acoustic ringing; Shepard's average of a linear field is exact in
    the bulk up to the lattice's quadrature error (0.08 % for the quintic spline with h = dx,
    the scene's docstring). A probe that reads the pressure one particle row off (dx = H0 / 20:
    20 % of rho0 g d at d = H0 / 4, 6.7 % at 3 H0 / 4) fails."""
    sim, H = settled, _surface(settled)
    for k, d in enumerate(DEPTHS):
        t, p = sim.gauges.arrays(f"p{k}")
        assert t[0] == 0.0 and t[-1] == pytest.approx(1.0)
        expected = sim.scene.rho0 * sim.scene.g * (H - (1.0 - d))
        assert p[-1] == pytest.approx(expected, rel=0.01), (d, p[-1], expected)


def test_the_height_gauge_reads_the_column_height(settled):
    """The settled column's height H (its compressed rows' top; H0 (1 - g H0 / 2 c0^2)).

    Tolerance 0.02 dx: where the kernel sum S = sum_j V_j W falls through 1/2, a flat surface
    of a uniform lattice; the lattice's quadrature error of S (about 1e-3) moves that point by
    about 1e-3 of the support (3 dx), and the linear interpolation between samples dx / 4
    apart adds less. Reading the top particle's centre instead of the surface would be off by
    dx / 2, 25 times the tolerance."""
    sim = settled
    _, h = sim.gauges.arrays("h")
    dx = sim.state.dx
    assert abs(h[-1] - _surface(sim)) < 0.02 * dx, (h[-1], _surface(sim))
    assert np.all(np.abs(h - _surface(sim)) < 0.02 * dx)  # at every sample, t = 0 included


def test_the_force_on_the_tank_is_the_fluid_weight(settled):
    """The force on the walls balances the fluid's weight M g (per unit width, 2D).

    Exactly, the fluid's momentum balance: the pair forces between fluid particles cancel in
    pairs, so the force on all the walls is M g less the fluid's total momentum rate sum_i m_i
    dv_i, to round-off (checked to 1e-9 of M g on the final state's rates). After settling
    that rate is what is left of the ringing: within 1 % of M g (the bound the issue sets for
    a settled column's gauges); the bottom carries it, the side walls' vertical share being
    the small tangential force of a free-slip Adami wall (below 0.1 %, asserted)."""
    sim = settled
    st = sim.state
    p, f = st.particles, st.free
    weight = float(p["m"][f].sum()) * sim.scene.g
    sim.compute_rates()  # the final state's rates, as the last sample saw them
    momentum_rate = (p["m"][f][:, None] * p["dv"][f]).sum(axis=0)
    wall = next(g for g in sim.gauges.gauges if g.name == "f_wall")
    assert sim.gauges.measure(wall, st) == pytest.approx(
        -weight - momentum_rate[1], abs=1e-9 * weight
    )
    f_wall = sim.gauges.arrays("f_wall")[1][-1]
    assert f_wall == pytest.approx(-weight, rel=0.01)
    bottom, left, right = (sim.gauges.arrays(f"f_{s}")[1][-1] for s in ("bottom", "left", "right"))
    assert bottom + left + right == pytest.approx(f_wall, rel=1e-12)  # the parts add up
    assert bottom == pytest.approx(-weight, rel=0.01)
    assert abs(left) < 1e-3 * weight and abs(right) < 1e-3 * weight


def test_the_front_of_a_column_at_rest_is_its_width(settled):
    """The front is the largest x plus dx / 2: the column's width W = 1 at rest, within the
    particles' drift (the scene's max_drift, a small fraction of dx)."""
    _, x = settled.gauges.arrays("front")
    assert x[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.abs(x - 1.0) < 0.05 * settled.state.dx)


@pytest.fixture(scope="module")
def initial():
    sim = Simulation.from_config(_config(0.01))
    sim.setup()
    return sim


@settings(max_examples=25, deadline=None)
@given(
    x=hs.floats(0.025, 0.975),  # across the fluid's columns, next to the side walls too
    d=hs.floats(0.15, 0.85),  # a support (3 dx = 0.15) from the surface and the bottom
)
def test_a_probe_in_the_built_column_reads_its_pressure(initial, x, d):
    """Anywhere in the column as built (rows at exact hydrostatic pressures rho0 g (H0 - y0),
    y0 the uncompressed lattice height) at least a support below the surface and above the
    bottom, a probe reads the pressure of the weakly compressible column at rest, the scene's
    exact profile (reference_wc), to 2e-3 of rho0 g dx: the Shepard average of a field linear
    in the row index over a lattice that is symmetric about the point vertically up to the
    rows' compression (1 % over the column) and the lattice quadrature error (measured: at
    most 2.4e-4 rho0 g dx over a 39 x 15 grid of such points). Next to a side wall the
    support is cut (the fluid's kernel sum falls to 0.78), which Shepard's normalisation
    undoes for a field that does not vary across the tank; without it the reading there
    would be 22 % low. An interpolation off by a tenth of a row (0.1 rho0 g dx) fails."""
    sim = initial
    st, sc = sim.state, sim.scene
    H = _surface(sim)
    y = H - d
    probe = sim.gauges.gauges[0].model_copy(update={"point": [x, y]})
    expected = sc.reference_wc(np.array([y]), st.eos)[0]
    got = sim.gauges.measure(probe, st)
    assert abs(got - expected) < 2e-3 * sc.rho0 * sc.g * st.dx, (x, y, got, expected)


def test_gauges_in_3d():
    """The 3D tank (n = 8, W = 0.5, D = 0.25 m, 20 ms from its equilibrium start): the force on
    the walls is the fluid's weight within 1 % (the 2D test's bound; the start is at rest), a
    probe at (W/2, H0/2, D/2) reads rho0 g d within 1 %, and the front along z is the depth
    D = 0.25 m within 0.05 dx."""
    cfg = {
        "scene": {"kind": "hydrostatic", "dim": 3, "n": 8, "t_end": 0.02, "width": 0.5},
        "gauges": [
            {"kind": "probe", "name": "p", "point": [0.25, 0.5, 0.125], "every": 0.01},
            {"kind": "force", "name": "f", "part": "wall", "component": "y", "every": 0.01},
            {"kind": "front", "name": "fz", "axis": 2, "every": 0.01},
        ],
    }
    sim = Simulation.from_config(cfg)
    sim.run(check=False)
    st, sc = sim.state, sim.scene
    weight = float(st.particles["m"][st.free].sum()) * sc.g
    assert sim.gauges.arrays("f")[1][-1] == pytest.approx(-weight, rel=0.01)
    d = _surface(sim) - 0.5
    assert sim.gauges.arrays("p")[1][-1] == pytest.approx(sc.rho0 * sc.g * d, rel=0.01)
    assert abs(sim.gauges.arrays("fz")[1][-1] - 0.25) < 0.05 * st.dx


def test_a_probe_on_a_periodic_seam_sees_across_it():
    """Taylor-Green vortex as built (periodic square, n = 20): u(x + L/2, y) = -u(x, y) and
    the lattice is the same after a shift of L/2, so a probe on the seam x = 0 (half its
    support across it) reads exactly minus the probe at x = L/2, to round-off; a probe that
    saw only one side of the seam would read a one-sided average instead."""
    pts = [[0.0, 0.3], [0.5, 0.3], [0.02, 0.13], [0.52, 0.13], [0.98, 0.77], [0.48, 0.77]]
    cfg = {
        "scene": {"kind": "taylor_green", "n": 20},
        "gauges": [
            {"kind": "probe", "name": f"u{k}", "point": p, "quantity": "vx", "every": 1.0}
            for k, p in enumerate(pts)
        ],
    }
    sim = Simulation.from_config(cfg)
    st = sim.setup()
    u = [sim.gauges.measure(g, st) for g in sim.gauges.gauges]
    for a, b in zip(u[::2], u[1::2], strict=True):
        assert abs(a) > 0.5
        assert a == pytest.approx(-b, abs=1e-12)


@pytest.mark.parametrize("n", [8, 12])
def test_the_dam_breaks_initial_column_is_measured_by_the_gauges(n):
    """The dam break as built (cubic spline, h = 1.3 dx): a height gauge at x = a/2 reads the
    column's height H (its hydrostatically compressed rows' top, 2a less the squeeze) and
    the front gauge the column's width a (to round-off). Tolerance 0.02 dx for the height, as
    in the settled tank: measured 6e-4 dx at n = 8 and 5e-4 dx at n = 12 with this kernel."""
    from sphframe_plugins.scenes._tank import hydrostatic_rows

    a = 0.05715
    cfg = {
        "scene": {"kind": "dam_break", "n": n},
        "gauges": [
            {"kind": "height", "name": "h", "position": [a / 2], "every": 1.0},
            {"kind": "front", "name": "front", "every": 1.0},
        ],
    }
    sim = Simulation.from_config(cfg)
    st = sim.setup()
    sc = sim.scene
    H = hydrostatic_rows(2 * n, st.dx, sc.rho0, sc.g, lambda q: st.eos.density(q, sc.rho0, sc.c0))[
        3
    ]
    assert H < 2 * a - 0.02 * st.dx  # squeezed by more than the tolerance: 2a would fail
    assert abs(sim.gauges.series["h"][1][0] - H) < 0.02 * st.dx
    assert sim.gauges.series["front"][1][0] == pytest.approx(a, abs=1e-12)
