"""The dam break over a dry bed against Martin & Moyce's (1952) experiment."""

import math

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.reference import dam_break as ref


@pytest.fixture(scope="module")
def coarse():
    # a/dx = 15 (450 fluid particles, ~1000 with the walls) to T = 3: about 2100 steps, 2-3 s
    # after compilation on one core.
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 15, "T_end": 3.0}})
    return sim, sim.run()


def test_front_follows_martin_moyce(coarse):
    # The lecture's target: relative RMS of Z = z/a against mm_a2.25in over the 4 data points
    # with T <= 3, no time shift, at most 15 %. Measured: 8.1 % at a/dx = 15, 10.2 % at the
    # default 25, 11.4 % at 40, 13.2 % at 100 (the SPH front runs slightly ahead of the
    # experiment, whose column was released by a gate). Wrong physics misses it by far
    # (measured at a/dx = 15): no
    # gravity in the momentum equation 44 %, gravity twice too strong 48 %. (The sign of the
    # wall pressure's gravity term changes it by < 1 %: the hydrostatic test checks that.)
    _, r = coarse
    assert r.errors["front_points"] == 4
    assert r.errors["front_rms"] <= 0.15, r.errors
    assert r.errors["front_max"] <= 0.2, r.errors


def test_front_stays_below_ritter(coarse):
    # Ritter's inviscid shallow-water front Z = 1 + 2T bounds every real front from above;
    # the simulated one must not cross it at any step (measured margin >= 0.003).
    sim, r = coarse
    assert r.errors["ritter_violations"] == 0, r.errors
    h = sim.scene.history(sim.recorder)
    assert np.all(h["Z"] <= ref.ritter_front(h["T"]) + 1e-12)
    # and it moves: at T = 3 the front has run 3.74 a (mm_a2.25in, interpolated: 3.64 a)
    assert 3.0 < h["Z"][-1] < 4.5, h["Z"][-1]


def test_no_particle_crosses_a_wall(coarse):
    # The Adami walls must keep every fluid particle inside the tank (x in [0, L], y >= 0) at
    # every step; the count is accumulated by the run's recorder.
    _, r = coarse
    assert r.errors["wall_crossings"] == 0, r.errors


def test_volume_is_conserved(coarse):
    # Mass is conserved exactly; the volume sum m/rho differs from 2a^2 only by the weakly
    # compressible fluid's compression under its own weight, O(g 2a / c0^2) = 0.25 % for
    # c0 = 10 sqrt(2 g 2a) (measured: at most 0.25 %, -0.09 % at the end). A density that
    # drifts (e.g. density diffusion without its hydrostatic correction near walls, or a wall
    # that lets particles pile up) shows up as a growing change, hence 1 %.
    _, r = coarse
    assert r.errors["volume_change_max"] < 0.01, r.errors
    assert abs(r.errors["density_mean"]) < 0.01, r.errors


def test_column_height_follows_martin_moyce(coarse):
    # Residual height at the back wall, H* = eta / 2a against tau = t sqrt(g/a): measured
    # relative RMS 2.9 % at a/dx = 15 over the 10 points with tau <= 2.1 (6.4 % at the
    # default a/dx = 25 to tau = 2.47). Particles stuck on the back wall above the column
    # (what the wall settings of the defaults prevent) gave 48 %.
    _, r = coarse
    assert r.errors["height_rms"] < 0.15, r.errors


def test_end_time_follows_T_end():
    # t_end is derived from T_end (t = T sqrt(a / 2g)) unless given, and not frozen into the
    # saved parameters, so changing a or T_end changes it.
    from sphframe.config.pipeline import load_config

    cfg = load_config({"scene": {"kind": "dam_break", "T_end": 2.0, "a": 0.1}})
    assert math.isclose(cfg.scene.t_end, 2.0 * math.sqrt(0.1 / (2 * 9.81)))
    assert "t_end" not in cfg.scene.parameters()
    cfg = load_config({"scene": {"kind": "dam_break", "t_end": 0.05}})
    assert cfg.scene.t_end == 0.05 and cfg.scene.parameters()["t_end"] == 0.05


def test_reference_data():
    # The packaged experiments: every front lies below Ritter's bound, fronts advance, the
    # column height falls; T = sqrt(2) tau links the two time scales.
    for name in ref.FRONT_DATASETS:
        T, Z = ref.front(name)
        assert len(T) >= 8 and np.all(np.diff(T) > 0) and np.all(np.diff(Z) > 0)
        assert np.all(Z <= ref.ritter_front(T))
    tau, H = ref.column_height()
    assert np.all(np.diff(H) < 0) and H[0] < 1 and H[-1] > 0
    T, Z = ref.front()
    assert ref.relative_rms(T, Z, T, Z) == (0.0, len(T))
    rms, k = ref.relative_rms(T, 1.1 * Z, T, Z, T_max=3.0)
    assert k == 4 and math.isclose(rms, 0.1)
    with pytest.raises(ValueError, match="unknown dam-break dataset"):
        ref.front("nope")


def test_fused_rates_equal_the_separate_loops():
    # the framework fuses continuity, delta-SPH, momentum and artificial viscosity into one
    # generated pass over the pairs: the rates must equal those of one loop per term

    from sphframe.compile.fusion import FusedLoop

    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 8}})
    st = sim.setup()
    fused = [s for s in sim.fused_loops if s.rows is None]
    assert len(fused) == 1 and len(fused[0].terms) == 4  # one pass for the four rate terms
    p, f = st.particles, st.free
    p["v"][f] = np.random.default_rng(0).normal(0.0, 0.1, p["v"][f].shape)
    sim.compute_rates()
    dv, drho = p["dv"].copy(), p["drho"].copy()
    assert np.abs(dv[f]).max() > 0 and np.abs(drho[f]).max() > 0
    p["dv"][:] = 0.0
    p["drho"][:] = 0.0
    for term in fused[0].terms:
        FusedLoop([term], st)(st)
    assert np.allclose(dv, p["dv"], rtol=1e-12, atol=1e-12 * np.abs(dv).max())
    assert np.allclose(drho, p["drho"], rtol=1e-12, atol=1e-12 * np.abs(drho).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_the_initial_column_is_measured_exactly(dim):
    # issue 18: the probes report the front and the height half a spacing past the outermost
    # particle; without that offset the front error stays inside its bound, so the initial
    # column is checked: front exactly a (Z(0) = 1), height 2a less the hydrostatic squeeze
    extra = {"depth": 0.02} if dim == 3 else {}
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "dim": dim, "n": 8, **extra}})
    state = sim.setup()
    record, a = sim.recorder, sim.scene.a
    record.start(state)
    record.record(state)
    assert record.front[0] == pytest.approx(a, rel=1e-12)
    # the rows are stacked at the hydrostatic density (rho0 at the top, rho0 (1 + g 2a / c0^2)
    # at the bottom): the column is shorter than 2a by about half the bottom's compression
    squeeze = sim.scene.g * 2 * a / sim.scene.c0**2
    deficit = 1 - record.height[0] / (2 * a)
    assert 0.25 * squeeze < deficit < squeeze
