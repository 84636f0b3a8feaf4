"""The case scene against the built-in scenes it reproduces and against hydrostatics."""

from __future__ import annotations

import copy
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
    # the hydrostatic case, half size (H0 = 0.5 m, dx = 0.025: 400 fluid particles), settled
    # for 0.5 s (5 acoustic periods 4 H0 / c0)
    data = copy.deepcopy(case("hydrostatic"))
    s = data["scene"]
    s.update(t_end=0.5, flow_speed=math.sqrt(9.81 * 0.5))
    s["domain"]["hi"] = [0.5, 0.6]
    s["geometry"][0]["hi"] = [0.5, 0.6]
    s["geometry"][1]["hi"] = [0.5, 0.5]
    sim = Simulation.from_config(data)
    sim.run()
    return sim


def test_hydrostatic_case_pressure_at_three_depths(tank):
    # rho0 g d at depths d = H/4, H/2, 3H/4 below the surface H of the compressed column
    # (0.49756 m: the rows of _tank.hydrostatic_rows), Shepard-interpolated from the fluid
    # (as a probe gauge reads it). The bound is 1 %; the discretisation error of the
    # settled column is 0.1-0.3 % of rho0 g H0 (the built-in scene's p_profile_max_wc, 0.14 %
    # at this resolution), which is at most 0.6 % of rho0 g d at d = H/4. Measured:
    # +0.24 %, +0.26 %, +0.34 % at d = H/4, H/2, 3H/4.
    from sphframe_plugins.scenes._tank import shepard

    st = tank.state
    H = 0.49756423285425655
    d = np.array([0.25, 0.5, 0.75]) * H
    pts = np.column_stack([np.full(3, 0.25), H - d])
    p = shepard(st, pts, "p", st.free)
    rel = p / (1000.0 * 9.81 * d) - 1.0
    assert np.all(np.abs(rel) < 0.01), rel
