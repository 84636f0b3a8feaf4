"""The Taylor–Green vortex against its exact solution (scene and reference)."""

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError
from sphframe.reference import taylor_green as ref
from sphframe_plugins.scenes.taylor_green import TaylorGreen

# Reduced size: 30 x 30 particles to t = 0.25 (about 220 steps). Measured there with the
# default composition: amplitude error 0.45 %, max|v| error 0.25 %, L1 0.9 %, decay-rate fit
# 3.0 % (the fit includes the start-up transient, in which the shifting first reorders the
# lattice). With the viscosity doubled: 18 %, 18 %, 12 % and 100 %; halved: 9.6 %, 9.2 %,
# 6.7 % and 46 %.
SMALL = {"kind": "taylor_green", "n": 30, "t_end": 0.25, "report_times": [0.1]}


def run(scene_cls=TaylorGreen, **scene):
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


class DoubledViscosity(TaylorGreen):
    """The run uses 2 nu while the reference keeps nu (a wrong viscosity)."""

    def constants(self):
        c = super().constants()
        c["nu"] = 2.0 * c["nu"]
        return c


@pytest.fixture(scope="module")
def small_run():
    return run()


def test_decay_meets_the_acceptance_target(small_run):
    # The acceptance target: 3 % on max|v| (at t = 0.5 with 50 x 50; it holds here too).
    assert small_run[1].errors["decay_error"] < 0.03


def test_decay_matches_exact_solution(small_run):
    # Measured at 30 x 30, t = 0.25: decay 0.42 %. The run is deterministic for a given tree
    # and thread count; what moves it is a change to the
    # discretisation (kernel, time step, integrator), so the bound is the measured value times
    # 1.5: a regression that moves the error by half fails. The mode amplitude is held to 2 %
    # (measured 0.45 %): a viscosity off by a factor 2 moves it by 9.6-18 %.
    e = small_run[1].errors
    assert e["decay_error"] < 1.5 * 0.0042, e
    assert e["amplitude_error"] < 0.02, e
    assert e["amplitude_error@t=0.1"] < 0.02, e


def test_velocity_field_matches_exact_solution(small_run):
    # L1 of |v - u_exact| relative to the peak speed: measured 0.9 % at t = 0.25 and 1.9 %
    # at t = 0.1 (the start-up transient); a doubled viscosity gives 12 % at t = 0.25.
    e = small_run[1].errors
    assert e["L1"] < 0.03, e
    assert e["L1@t=0.1"] < 0.04, e


def test_fitted_decay_rate(small_run):
    # ln A(t) fitted over every step: measured 3.0 % from b = -8 pi^2 / Re (the start-up
    # transient is in the fit); a viscosity off by a factor 2 is off by 46-100 %.
    e = small_run[1].errors
    assert e["decay_rate_error"] < 0.08, e
    assert e["decay_rate"] < 0


def test_wrong_viscosity_fails_the_bounds():
    # The same bounds catch a viscosity off by a factor 2 (measured 18 % and 12 %).
    _, r = run(DoubledViscosity)
    assert r.errors["amplitude_error"] > 5 * 0.02
    assert r.errors["L1"] > 3 * 0.03


def test_composition_needs_both_periodic_axes():
    with pytest.raises(ConfigError, match="periodic"):
        load_config(
            {"scene": {"kind": "taylor_green"}, "boundaries": [{"kind": "periodic", "axes": [0]}]}
        )


# ---- the reference itself ---------------------------------------------------------------
def test_reference_solves_navier_stokes():
    # Residuals of continuity and momentum by central differences (step 1e-4 on a unit box):
    # the field is exact, so they vanish to the differencing error (~1e-7 relative).
    U, L, nu, rho = 1.3, 2.0, 0.02, 1.7
    rng = np.random.default_rng(0)
    x = rng.uniform(0, L, (50, 2))
    t, e = 0.3, 1e-4

    def u(x, t):
        return ref.velocity(x, t, U, L, nu)

    def p(x, t):
        return ref.pressure(x, t, U, L, nu, rho, p_background=5.0)

    ex, ey = np.array([e, 0.0]), np.array([0.0, e])
    dudx = (u(x + ex, t) - u(x - ex, t)) / (2 * e)
    dudy = (u(x + ey, t) - u(x - ey, t)) / (2 * e)
    lap = (u(x + ex, t) + u(x - ex, t) + u(x + ey, t) + u(x - ey, t) - 4 * u(x, t)) / e**2
    dudt = (u(x, t + e) - u(x, t - e)) / (2 * e)
    grad_p = np.column_stack(
        [(p(x + ex, t) - p(x - ex, t)) / (2 * e), (p(x + ey, t) - p(x - ey, t)) / (2 * e)]
    )
    v = u(x, t)
    adv = v[:, :1] * dudx + v[:, 1:] * dudy
    residual = dudt + adv + grad_p / rho - nu * lap
    assert np.abs(dudx[:, 0] + dudy[:, 1]).max() < 1e-6 * U / L
    assert np.abs(residual).max() < 1e-4 * U * U / L


def test_reference_peak_speed_and_amplitude():
    n, L = 64, 1.0
    s = (np.arange(n) + 0.5) / n * L
    x = np.column_stack([a.ravel() for a in np.meshgrid(s, s, indexing="ij")])
    t = 0.5
    v = ref.velocity(x, t, 1.0, L, 0.01)
    assert ref.max_speed(t) == pytest.approx(np.exp(-8 * np.pi**2 / 100 * t))
    assert np.sqrt((v * v).sum(axis=1)).max() <= ref.max_speed(t) * (1 + 1e-12)
    assert ref.amplitude(x, v, L) == pytest.approx(ref.max_speed(t), rel=1e-12)
    noisy = v + 0.1 * np.random.default_rng(1).normal(size=v.shape)  # noise leaves A alone
    assert ref.amplitude(x, noisy, L) == pytest.approx(ref.max_speed(t), rel=0.01)
