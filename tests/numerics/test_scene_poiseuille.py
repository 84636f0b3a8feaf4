"""Body-force-driven Poiseuille flow against the transient series solution."""

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError
from sphframe.reference import poiseuille as ref
from sphframe_plugins.scenes.poiseuille import Poiseuille

# The default resolution (20 particles across) to t = 0.25 s, about 800 steps. Measured with
# the default composition, in units of u_max: L-inf 0.31 % at t = 0.0225, 0.37 % at 0.1125,
# 0.40 % at 0.25 (L2 0.13 %, 0.20 %, 0.28 %). With the viscosity halved the same errors are
# 2.6 %, 16 % and 49 %; doubled, 2.4 %, 21 % and 41 %.
SMALL = {"kind": "poiseuille", "n": 20, "t_end": 0.25, "report_times": [0.0225, 0.1125]}


def run(scene_cls=Poiseuille, **scene):
    cfg = load_config({"scene": {**SMALL, **scene}})
    sim = Simulation(
        scene_cls(**cfg.scene.model_dump()),
        kernel=cfg.kernel,
        neighbour_search=cfg.neighbour_search,
        equations=cfg.equations,
        boundaries=cfg.boundaries,
        integrator=cfg.integrator,
        time_step=cfg.time_step,
    )
    return sim, sim.run()


class HalvedViscosity(Poiseuille):
    """The run uses nu / 2 while the reference keeps nu (a wrong viscosity; halved rather than
    doubled because the viscous time step, and so the test, would take twice as long)."""

    def constants(self):
        c = super().constants()
        c["nu"] = 0.5 * c["nu"]
        return c


@pytest.fixture(scope="module")
def small_run():
    return run()


def test_profiles_match_series_solution(small_run):
    # The acceptance target is 1 % of u_max at steady state; at every reported time of the
    # transient the L-infinity error is held to that 1 % (measured 0.31-0.40 %), L2 to 0.6 %
    # (measured 0.13-0.28 %). At t = 0.1125 a viscosity off by a factor 2 is off by 16-21 %.
    e = small_run[1].errors
    for t in ("0.0225", "0.1125"):
        assert e[f"Linf@t={t}"] < 0.01, e
        assert e[f"L2@t={t}"] < 0.006, e
    assert e["Linf"] < 0.01, e
    assert e["L2"] < 0.006, e


def test_flow_stays_parallel(small_run):
    # No cross-stream velocity develops (measured 1e-5 u_max): the walls and the periodic
    # boundary do not disturb the layers.
    assert small_run[1].errors["Linf_vy"] < 1e-3


def test_wrong_viscosity_fails_the_bounds():
    # Measured with nu / 2: L-inf 16 % at t = 0.1125 and 49 % at 0.25.
    _, r = run(HalvedViscosity)
    assert r.errors["Linf@t=0.1125"] > 5 * 0.01
    assert r.errors["Linf"] > 10 * 0.01


def test_composition_needs_walls():
    with pytest.raises(ConfigError, match="adami_wall"):
        load_config(
            {"scene": {"kind": "poiseuille"}, "boundaries": [{"kind": "periodic", "axes": [0]}]}
        )


# ---- the reference itself ---------------------------------------------------------------
F, L, NU = 1e-4, 1e-3, 1e-6
UMAX = ref.u_max(F, L, NU)


def test_reference_starts_at_rest_and_reaches_the_parabola():
    y = np.linspace(0, L, 41)
    assert ref.u_max(F, L, NU) == pytest.approx(1.25e-5)
    assert np.all(ref.velocity(y, 0.0, F, L, NU) == 0.0)
    # at small t the core accelerates freely: u = F t away from the walls
    t = 1e-4
    assert ref.velocity(np.array([L / 2]), t, F, L, NU)[0] == pytest.approx(F * t, rel=1e-6)
    # the slowest mode decays on L^2 / (pi^2 nu): by t = 2 s it is below 1e-8 u_max
    np.testing.assert_allclose(
        ref.velocity(y, 2.0, F, L, NU), ref.steady(y, F, L, NU), atol=1e-8 * UMAX
    )
    np.testing.assert_allclose(ref.velocity(y, np.inf, F, L, NU).max(), UMAX, rtol=1e-12)
    u = ref.velocity(y, 0.1125, F, L, NU)
    assert abs(u[0]) < 1e-12 * UMAX and abs(u[-1]) < 1e-12 * UMAX


def test_reference_solves_the_diffusion_equation():
    # u_t = nu u_yy + F by central differences in y and t
    y = np.linspace(0.05 * L, 0.95 * L, 37)
    dy, t, dt = 1e-6, 0.05, 1e-5

    def u(y, t):
        return ref.velocity(y, t, F, L, NU)

    ut = (u(y, t + dt) - u(y, t - dt)) / (2 * dt)
    uyy = (u(y + dy, t) - 2 * u(y, t) + u(y - dy, t)) / dy**2
    assert np.abs(ut - NU * uyy - F).max() < 1e-4 * F
