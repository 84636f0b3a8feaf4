"""The liquid at rest in an open reservoir against the hydrostatic pressure rho0 g (H0 - y)."""

import math

import numpy as np
import pytest

from sphframe import Simulation


def run(n=20, t_end=1.0, **config):
    sim = Simulation.from_config(
        {"scene": {"kind": "hydrostatic", "n": n, "t_end": t_end}, **config}
    )
    return sim, sim.run()


@pytest.fixture(scope="module")
def coarse():
    # n = 20 particles over the 1 m column (~600 particles with the walls), 1 s of settling:
    # about 3 sqrt(H0/g) and 8 acoustic periods 4 H0/c0. About 2 s after compilation.
    return run()


def test_bottom_pressure_meets_the_lecture_target(coarse):
    # The target of the lecture: within 1 % (PySPH: 0.69 %).
    _, r = coarse
    assert abs(r.errors["p_bottom"]) < 0.01, r.errors


def test_bottom_pressure_within_its_measured_error(coarse):
    # Measured at n = 20: -0.15 % (-0.12 % before the free-slip walls mirrored the fluid's
    # velocity; -0.01 % at the default n = 40). The run is deterministic for a given tree
    # and thread count; what moves it is a change to the
    # discretisation (kernel, walls, time step, integrator), so the bound is the measured value
    # times 1.5: a regression that moves the error by half fails. The bottom pressure is fixed
    # by the column's weight, so an error here means the walls do not carry it. Measured with
    # wrong physics at n = 20: the wall's gravity term with the wrong sign -3.1 %; gravity
    # upwards: the column flies apart. (A kernel whose lattice gradient is off also fails:
    # cubic spline at h = 1.3 dx -1.3 %, Wendland C2 at h = 1.3 dx +3.2 %.)
    _, r = coarse
    assert abs(r.errors["p_bottom"]) < 1.5 * 0.0015, r.errors
    assert abs(r.errors["p_bottom_shepard"]) < 1.5 * 0.0015, r.errors


def test_pressure_profile_matches_hydrostatics(coarse):
    # Against rho0 g (H0 - y) the profile is off by the weakly compressible column's own
    # shortening, g H0 / 2 c0^2 = 0.5 % of rho0 g H0 near the top (measured 0.51 %); against
    # the exact profile of the weakly compressible column the SPH error is 0.14 % at n = 20
    # (0.03 % at n = 40). With the wall's gravity term of the wrong sign: 5.9 % and 6.0 %.
    _, r = coarse
    assert r.errors["p_profile_max"] < 0.01, r.errors
    assert r.errors["p_profile_max_wc"] < 0.004, r.errors
    assert r.errors["p_profile_rms"] < 0.008, r.errors


def test_column_stays_at_rest(coarse):
    # The column starts in (discrete) equilibrium: particles move by 0.012 dx and the largest
    # speed is 1.2e-4 sqrt(g H0) (measured). Out of balance it moves by tenths of dx or more:
    # 0.52 dx (speed 8e-3) with the wall's gravity term of the wrong sign, 0.43 dx in 3 s
    # (alpha = 0.1) with side-wall particles offset from the compressed fluid rows; hence
    # 0.1 dx and 2e-3.
    _, r = coarse
    assert r.errors["max_drift"] < 0.1, r.errors
    assert r.errors["max_speed"] < 2e-3, r.errors
    assert r.errors["kinetic_energy"] < 1e-6, r.errors


def test_wrong_wall_gravity_sign_is_detected():
    # The same bounds fail when the physics is wrong: with the wall pressure extrapolated
    # against gravity (p_w = p_f - rho g.(x_f - x_w)), the bottom walls carry too little.
    sim = Simulation.from_config({"scene": {"kind": "hydrostatic", "n": 20, "t_end": 0.5}})

    sim.setup()
    walls = [s for s in sim.fused_loops if s.rows == "wall"]
    assert len(walls) == 1
    walls[0].terms[0].constants["grav"] *= -1.0  # the wall term's own copy of g
    sim.state.rates_valid = False
    r = sim.run()
    assert abs(r.errors["p_bottom"]) > 0.01 or r.errors["max_drift"] > 0.1, r.errors


def test_initial_rows_weigh_the_column():
    # The compressed lattice: exact pressures rho0 g dx (k + 1/2) from the top, the column's
    # weight rho0 g H0 per unit width, volumes m / rho that tile the height H < H0.
    from sphframe_plugins.equations.eos import Tait
    from sphframe_plugins.scenes._tank import hydrostatic_rows

    rho0, c0, g, n, dx = 1000.0, 30.0, 9.81, 50, 0.02
    y, rho, p, H = hydrostatic_rows(n, dx, rho0, g, lambda q: Tait().density(q, rho0, c0))
    assert np.allclose(p, rho0 * g * (n * dx - (np.arange(n) + 0.5) * dx))
    assert math.isclose((rho0 * dx * dx * n) * g / dx, rho0 * g * n * dx)
    assert math.isclose(float((dx * rho0 / rho).sum()), H)
    assert 0.99 * n * dx < H < n * dx
    assert np.all(np.diff(y) > 0) and y[0] > 0 and y[-1] < H


def _with_modified_pressure(**momentum):
    from sphframe.config.pipeline import defaults_for

    eqs = defaults_for("hydrostatic")["equations"]
    for e in eqs:
        if e["kind"] == "momentum":
            e.update(momentum)
    return eqs


@pytest.fixture(scope="module")
def modified():
    return run(equations=_with_modified_pressure(modified_pressure=True))


def test_modified_pressure_keeps_the_column_at_rest(modified, coarse):
    # Filho's modified pressure p - rho0 g (H - y): the discrete gradient no longer balances
    # gravity, the hydrostatic part is applied exactly. Measured at n = 20, 1 s: bottom
    # pressure +0.24 %, drift 0.00022 dx (0.012 dx without), largest speed 5.7e-5. With the
    # exact part of the wrong sign (+rho0 g / rho instead of -) the bottom pressure is +120 %.
    _, r = modified
    assert abs(r.errors["p_bottom"]) < 0.01, r.errors
    assert r.errors["p_profile_max"] < 0.01, r.errors
    assert r.errors["max_drift"] < 0.1, r.errors
    assert r.errors["max_speed"] < 2e-3, r.errors
    assert r.errors["max_drift"] < coarse[1].errors["max_drift"], (r.errors, coarse[1].errors)


def test_modified_pressure_needs_gravity():
    with pytest.raises(ValueError, match="modified_pressure needs gravity"):
        run(t_end=0.01, equations=_with_modified_pressure(modified_pressure=True, gravity=False))
