"""The case scene against the built-in scenes it reproduces and against hydrostatics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.read import read_toml
from sphframe.interfaces.context import BuildContext

CASES = Path(__file__).resolve().parents[2] / "examples" / "cases"


def case(name: str) -> dict:
    return read_toml(CASES / f"{name}.toml")


def built(cfg):
    eos = next(e for e in cfg.equations if e.kind == "tait")
    return cfg.scene.build(BuildContext.for_scene(cfg.scene, cfg.kernel, eos))


def test_dam_break_case_builds_the_built_in_particles():
    # same particles as `sphframe run dam_break` (a/dx = 25): fluid positions, densities and
    # pressures bit for bit (the same hydrostatic rows), walls as a set to round-off (they are
    # listed in lattice order, and computed as lo + (i + 1/2) dx)
    from sphframe.config.pipeline import load_config

    a = load_config(case("dam_break"))
    b = load_config({"scene": {"kind": "dam_break"}})
    pa, pb = built(a), built(b)
    for g in ("fluid", "wall"):
        xa, xb = pa["x"][pa.group(g)], pb["x"][pb.group(g)]
        assert xa.shape == xb.shape
        ka, kb = np.lexsort(xa.T[::-1]), np.lexsort(xb.T[::-1])
        np.testing.assert_allclose(xa[ka], xb[kb], rtol=0, atol=1e-15)
        for f in ("rho", "p", "m", "v"):
            np.testing.assert_array_equal(pa[f][pa.group(g)][ka], pb[f][pb.group(g)][kb])
    np.testing.assert_array_equal(pa["x"][pa.group("fluid")], pb["x"][pb.group("fluid")])
    assert a.scene.constants() == b.scene.constants()


def test_dam_break_case_front_equals_the_built_in_scene():
    # The Done-when of issue 16: front RMS within 0.005 of `sphframe run dam_break` at equal
    # resolution. Short and coarse here (a/dx = 10, to T = 2.1: three of Martin & Moyce's
    # points): the particles are the same, so only the summation order of the walls differs
    # and the fronts agree to round-off (measured: equal to all printed digits).
    data = case("dam_break")
    n, a, T = 10, 0.05715, 2.1
    dx = a / n
    data["scene"].update(dx=dx, t_end=T * math.sqrt(a / (2 * 9.81)))
    nx, ny = round(5.366 * n), math.ceil(3.0 * n)
    data["scene"]["domain"] = {"lo": [0.0, 0.0], "hi": [nx * dx, ny * dx]}
    data["scene"]["geometry"][0]["hi"] = [nx * dx, ny * dx]
    rc = Simulation.from_config(data).run()
    rb = Simulation.from_config({"scene": {"kind": "dam_break", "n": n, "T_end": T}}).run()
    assert rc.errors["front_points"] == rb.errors["front_points"] >= 2
    assert abs(rc.errors["front_rms"] - rb.errors["front_rms"]) < 1e-6, (rc.errors, rb.errors)
    assert rc.errors["wall_crossings"] == 0


@pytest.fixture(scope="module")
def tank():
    # examples/cases/hydrostatic.toml with its own probes, at half its resolution (dx = H0 /
    # 20 = 0.05 m: 400 fluid particles), settled for its t_end = 1 s (about three acoustic
    # periods 4 H0 / c0, and the built-in scene's settling time)
    data = case("hydrostatic")
    data["scene"]["dx"] = 0.05
    sim = Simulation.from_config(data)
    sim.run()
    return sim


def test_hydrostatic_case_gauges_read_rho0_g_d_at_three_depths(tank):
    # The Done-when of issue 16: the hydrostatic case's pressure gauges at three depths agree
    # with rho0 g d within 1 % after settling. d is the depth of each probe below the surface
    # H of the compressed column (the top of the rows of _tank.hydrostatic_rows, 0.5 % below
    # H0). What the reading may differ by: the weakly compressible model's own excess, p =
    # rho0 g d (1 + g d / 2 c0^2 + ...), at most g d / 2 c0^2 = 0.375 % at d = 0.75 m (c0 =
    # 10 sqrt(g H0)); what is left of the column's acoustic ringing; the lattice quadrature
    # error of Shepard's average (0.1-0.3 % of rho0 g H0 settled, the built-in scene's
    # p_profile_max_wc). A probe that read one particle row off (dx = 0.05 m: 20 % of rho0 g
    # d at d = 0.25 m, 6.7 % at 0.75 m) fails. Measured: +0.09 %, +0.13 %, +0.23 % at d =
    # 0.25, 0.5, 0.75 m (the file at its own dx = 0.025 m: +0.12 %, +0.23 %, +0.35 %).
    from sphframe_plugins.scenes._tank import hydrostatic_rows

    st, sc = tank.state, tank.scene
    H = hydrostatic_rows(
        20, 0.05, sc.rho0, sc.g(), lambda p: st.eos.density(p, sc.rho0, sc.sound_speed)
    )[3]
    names = ("p_quarter", "p_half", "p_three_quarters")
    assert [g.name for g in tank.gauges.gauges] == list(names)
    for g in tank.gauges.gauges:
        t, p = tank.gauges.arrays(g.name)
        assert t[0] == 0.0 and t[-1] == pytest.approx(1.0)
        d = H - g.point[1]
        assert 0.2 < d < 0.8
        assert p[-1] == pytest.approx(sc.rho0 * sc.g() * d, rel=0.01), (g.name, d, p[-1])
