"""The lecture's heat-diffusion problem against its analytic Fourier-series solution."""

import numpy as np
import pytest

from sphframe import Simulation


def run(n, integrator="euler", dt=None, t_end=0.05, steady_tol=0.0, check=True, **scene):
    cfg = {
        "scene": {
            "kind": "diffusion",
            "n": n,
            "t_end": t_end,
            "steady_tol": steady_tol,
            "report_times": [],
            **scene,
        },
        "integrator": {"kind": integrator},
    }
    if dt is not None:
        cfg["time_step"] = {"kind": "fixed", "dt": dt}
    sim = Simulation.from_config(cfg)
    return sim, sim.run(check=check)


def test_steady_state_at_lecture_resolution_within_one_percent():
    # Issue 3's acceptance bound: L-infinity under 1 % of the boundary value at steady state,
    # at the lecture's n_p = 50 and 2.5 dx support. Backward Euler with large steps reaches
    # the steady state of the *same* spatial operator as forward Euler in a few solves.
    # Measured: 0.55 % (forward Euler to the lecture's stop criterion gives the same 0.55 %).
    _, r = run(50, "backward_euler", dt=0.25, t_end=5.0)
    assert r.errors["Linf_vs_steady"] < 0.01
    assert r.errors["L2_vs_steady"] < 0.002


def test_steady_error_converges_at_second_order():
    # The Brookshaw Laplacian on a regular lattice with the edges on particle lines is second
    # order; halving dx must cut the RMS error by about 4 (we require > 2.8, i.e. order > 1.5).
    e = [run(n, "backward_euler", dt=0.25, t_end=5.0)[1].errors["L2_vs_steady"] for n in (10, 20)]
    assert e[0] / e[1] > 2.8, e


def test_transient_forward_euler_matches_series_solution():
    # At t = 0.05 the solution is far from steady (the slowest mode still carries ~15 % of its
    # initial amplitude), so this checks the time evolution and D. Measured at n = 20:
    # L2 ~ 0.3 % of T_b. A diffusivity off by 10 % gives ~1.5 %, hence the 0.8 % bound.
    sim, r = run(20, "euler", dt=5e-5, t_end=0.05)
    key = [k for k in r.errors if k.startswith("L2@t=")][0]
    assert r.errors[key] < 0.008, r.errors


def test_wrong_diffusivity_is_detected():
    # The same bound fails when the physics is wrong: the reference uses D = 1 but the run a
    # different D (we change the scene's D only in the reference by comparing two runs).
    sim, r = run(20, "euler", dt=5e-5, t_end=0.05, D=1.3)
    x = sim.particles["x"][sim.state.free]
    ref = sim.scene.reference(x, sim.state.t)  # reference with D = 1.3: consistent -> small
    sim.scene.D = 1.0
    ref_wrong = sim.scene.reference(x, sim.state.t)
    T = sim.particles["T"][sim.state.free]
    err_ok = np.sqrt(np.mean((T - ref) ** 2)) / 100
    err_wrong = np.sqrt(np.mean((T - ref_wrong) ** 2)) / 100
    assert err_ok < 0.008 < err_wrong


@pytest.mark.parametrize("integrator", ["crank_nicolson", "backward_euler"])
def test_implicit_integrators_are_stable_far_beyond_the_explicit_limit(integrator):
    # dt = 0.01 is ~40x the explicit stability limit at n = 20; implicit schemes stay bounded
    # by the boundary values (maximum principle) and close to the series solution.
    sim, r = run(20, integrator, dt=0.01, t_end=0.2)
    T = sim.particles["T"]
    assert T.min() > -1e-6 and T.max() < 100 + 1e-6
    assert r.errors["Linf_vs_steady"] < 0.03


def test_explicit_euler_beyond_its_limit_is_caught():
    from sphframe.errors import SimulationUnstable
    from sphframe.solver.checks import CheckFailed

    with pytest.raises(CheckFailed, match="explicit stability limit"):  # refused before
        run(20, "euler", dt=0.01, t_end=1.0)
    with pytest.raises(SimulationUnstable, match="maximum principle"):  # and if run anyway
        run(20, "euler", dt=0.01, t_end=1.0, check=False)


def test_lecture_stop_criterion_ends_the_run():
    sim, r = run(10, "euler", dt=1e-4, t_end=5.0, steady_tol=1e-6)
    assert r.t < 5.0  # stopped by max|T^{k+1} - T^k| < tol, not by t_end
    assert sim.recorder.change < 1e-6


def test_only_what_diffusion_needs_is_allocated():
    sim = Simulation.from_config({"scene": {"kind": "diffusion", "n": 8}})
    sim.setup()
    assert set(sim.particles.fields) == {"x", "m", "rho", "T", "dT"}
    assert sim.state.integrated == [("T", "dT")]
    assert sim.state.neighbour_builds == 1
    assert "gravity" not in str(type(sim.config).model_fields)
