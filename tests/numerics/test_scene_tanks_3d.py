"""The hydrostatic tank and the dam break in 3D (scene.dim = 3: y up, z the depth, walls on
every side) against the same references as in 2D: rho0 g H0 at the bottom, Martin & Moyce's
(1952) front averaged across the depth.

Kept tiny (numba's 3D loops compile once, then the runs take seconds): a few thousand
particles, most of them walls. Figures measured on the 2-core machine with one thread.
"""

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.reference import dam_break as ref

#: n = 12 over the 1 m column, a 0.5 m x 0.25 m plan (6 x 3 columns of 12 rows: 216 fluid,
#: 1,404 wall particles), side walls as high as the column; 0.5 s is four acoustic periods
#: 4 H0 / c0 and 1.6 sqrt(H0 / g) (the 2D test settles for 1 s at n = 20). About 1 s.
HYDRO_3D = {
    "kind": "hydrostatic",
    "n": 12,
    "width": 0.5,
    "depth": 0.25,
    "wall_height": 1.0,
    "t_end": 0.5,
    "dim": 3,
}

#: a/dx = 8, depth w = a/2 (4 layers), to T = 2 (the experiment's first three points) in a
#: tank 3 a long and 2 a high (the front reaches 2.3 a): 512 fluid, 4,164 wall particles,
#: about 730 steps, 5 s on one core.
DAM_3D = {
    "kind": "dam_break",
    "n": 8,
    "T_end": 2.0,
    "tank_length": 3.0,
    "tank_height": 2.0,
    "depth": 0.5,
    "dim": 3,
}


@pytest.fixture(scope="module")
def column():
    sim = Simulation.from_config({"scene": HYDRO_3D})
    return sim, sim.run()


def test_3d_bottom_pressure_within_one_percent(column):
    # The bound, as in 2D. Measured in 3D (quintic spline, h = dx): +0.005 % at this
    # size and time, -0.045 % to 1 s, -0.07 % at n = 16 to 1 s; 2D with the same plan and
    # n: +0.02 % (-0.12 % for the 2D test's n = 20, 1 m wide). With the wall's gravity term
    # of the wrong sign (test below) -8.6 % at 0.5 s: the bottom walls then carry too little.
    # The cubic spline at h = 1.3 dx, whose lattice gradient is off by 1 % in 2D (-1.3 %
    # there), gives +0.49 % in 3D.
    sim, r = column
    assert sim.state.dim == 3 and sim.state.n_free == 216
    assert abs(r.errors["p_bottom"]) < 0.01, r.errors
    assert abs(r.errors["p_bottom_shepard"]) < 0.01, r.errors


def test_3d_pressure_profile_and_rest(column):
    # As in 2D: against rho0 g (H0 - y) the profile is off by the weakly compressible column's
    # shortening g H0 / 2 c0^2 = 0.5 % near the top (measured 0.48 %), against the exact weakly
    # compressible profile by 0.03 %; the column stays at rest (drift 0.005 dx, largest speed
    # 1.5e-4 sqrt(g H0); with the wrong wall gravity 0.23 dx and 1.2e-2).
    _, r = column
    assert r.errors["p_profile_max"] < 0.01, r.errors
    assert r.errors["p_profile_max_wc"] < 0.004, r.errors
    assert r.errors["max_drift"] < 0.1, r.errors
    assert r.errors["max_speed"] < 2e-3, r.errors


def test_3d_wrong_wall_gravity_sign_is_detected():
    # the same bounds fail with the wall pressure extrapolated against gravity (measured at
    # 0.25 s: bottom pressure +10.8 %, profile 8.4 %, drift 0.14 dx)

    sim = Simulation.from_config({"scene": {**HYDRO_3D, "t_end": 0.25}})
    sim.setup()
    walls = [s for s in sim.fused_loops if s.rows == "wall"]
    assert len(walls) == 1
    walls[0].terms[0].constants["grav"] *= -1.0
    sim.state.rates_valid = False
    r = sim.run()
    assert abs(r.errors["p_bottom"]) > 0.01 or r.errors["p_profile_max"] > 0.01, r.errors


@pytest.fixture(scope="module")
def dam():
    sim = Simulation.from_config({"scene": DAM_3D})
    return sim, sim.run()


def test_3d_front_follows_martin_moyce(dam):
    # Relative RMS of the depth-averaged front Z = z/a against mm_a2.25in at its three points
    # with T <= 2, no time shift. Measured: 3.8 % (largest point 4.9 %); the 2D run at the
    # same a/dx and times 4.5 %, 3D periodic in z (the plane flow) 5.3 %, 3D with no-slip
    # walls 4.8 %; wrong physics misses by far (2D, a/dx = 15: no gravity 44 %, twice the
    # gravity 48 %). Measured now 3.7 % (largest point 4.9 %; 3.8 % before the free-slip walls
    # mirrored the fluid's velocity). The run is deterministic for a given tree (and
    # thread count); what moves it is a change to the
    # discretisation (kernel, walls, time step, integrator), so the bound is the measured value
    # times 1.5: a regression that moves the error by half fails.
    sim, r = dam
    assert sim.state.dim == 3
    assert r.errors["front_points"] == 3
    assert r.errors["front_rms"] <= 1.5 * 0.0375, r.errors
    assert r.errors["front_max"] <= 1.5 * 0.049, r.errors


def test_3d_front_meets_the_target(dam):
    # The target set for the 3D front: 10 % RMS, 15 % at any point (the 2D test's 15 % is over
    # T <= 3, where the SPH front has run further ahead of the experiment).
    _, r = dam
    assert r.errors["front_rms"] <= 0.10 and r.errors["front_max"] <= 0.15, r.errors


def test_3d_front_stays_below_ritter_and_in_the_tank(dam):
    # Ritter's Z = 1 + 2T bounds the front at every step (measured margin 0.0057); the front
    # moves (Z(2) = 2.28, experiment 2.29) and stays short of the far wall at 3 a
    sim, r = dam
    assert r.errors["ritter_violations"] == 0, r.errors
    h = sim.scene.history(sim.recorder)
    assert np.all(h["Z"] <= ref.ritter_front(h["T"]) + 1e-12)
    assert 2.0 < h["Z"][-1] < 2.8, h["Z"][-1]


def test_3d_front_is_one_front_across_the_depth(dam):
    # The depth bins' fronts spread as the fluid next to the side walls lags (the walls'
    # artificial viscosity and truncated kernel act like a slight friction, as the bottom does
    # in 2D): measured at most 0.24 a at T = 2 (two spacings; 0.15 a without the artificial
    # viscosity, 0.33 a with no-slip walls, 1e-15 a with a periodic depth). Half a column
    # width would mean the side walls hold the fluid back.
    _, r = dam
    assert 0.0 < r.errors["front_spread_max"] < 0.5, r.errors


def test_3d_no_particle_crosses_a_wall(dam):
    # every fluid particle stays inside x in [0, L], y >= 0 and z in [0, w] at every step
    _, r = dam
    assert r.errors["wall_crossings"] == 0, r.errors


def test_3d_volume_is_conserved(dam):
    # as in 2D: the volume sum m / rho differs from 2 a^2 w by the fluid's compression under
    # its own weight, O(g 2a / c0^2) = 0.25 % (measured: at most 0.17 %)
    _, r = dam
    assert r.errors["volume_change_max"] < 0.01, r.errors
    assert abs(r.errors["density_mean"]) < 0.01, r.errors
