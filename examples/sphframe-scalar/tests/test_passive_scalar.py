"""sphframe-scalar against the analytic solution, a brute force and the conservation law."""

import math
import os

import numpy as np
import pytest

if os.environ.get("SPHFRAME_EXAMPLES_REQUIRED") != "1":  # .ci/run requires the package
    pytest.importorskip(
        "sphframe_scalar", reason="install it: pip install -e examples/sphframe-scalar"
    )

from scalar_scene import blob_moments  # noqa: E402

from sphframe.api import (  # noqa: E402
    CompositionError,
    ConfigError,
    PairTerm,
    Recorder,
    Simulation,
    Stage,
    load_config,
    registry,
    run_terms,
)
from sphframe_scalar.equation import PassiveScalar, dye_mass  # noqa: E402

D = 1e-3  # m^2/s
SIGMA0 = 0.05  # m: 2.5 particle spacings at n = 50


def test_gaussian_blob_spreads_as_the_analytic_solution(resting_box):
    # fluid at rest, periodic unit square, 50 x 50 particles, cubic spline at h = 1.3 dx, the
    # blob centred on a particle; run until sigma^2 = 4 sigma0^2 (peak down to 1/4). The images
    # of the periodic box are 1 m away: exp(-1 / (2 * 0.1^2)) ~ 1e-22, negligible.
    n = 50
    centre = [0.5 + 0.5 / n] * 2
    t_end = 3.0 * SIGMA0**2 / (2.0 * D)
    sim = Simulation.from_config(
        {
            "scene": {"kind": "resting_box", "n": n, "t_end": t_end, "probe": centre},
            "equations": [
                {
                    "kind": "passive_scalar",
                    "D": D,
                    "initial": {
                        "kind": "gaussian",
                        "centre": centre,
                        "width": SIGMA0,
                        "amplitude": 0.8,
                    },
                }
            ],
        }
    )
    result = sim.run()
    rec = sim.recorder
    t = np.asarray(rec.t)
    var = np.asarray(rec.var)
    peak = np.asarray(rec.peak)
    assert t[-1] == pytest.approx(t_end) and len(t) > 20
    # the lattice moments of the initial blob are those of the Gaussian (to ~1e-10)
    assert var[0] == pytest.approx([SIGMA0**2] * 2, rel=1e-6) and peak[0] == 0.8

    # variance: sigma^2(t) - sigma0^2 = 2 D t per axis, at every step. Measured ratio 1.0104
    # on both axes, at n = 50 and 100 alike: it is the lattice's second moment of Brookshaw's
    # weight for this kernel and h/dx (-2 sum_j V_j x_ij^2 F_ij = 1.0104 instead of 1;
    # 1.0007 for the quintic spline at h = dx, 0.974 for Wendland C2 at 1.3 dx), and forward
    # Euler adds no error to it (the rate of a quadratic moment is exact). 3 % bounds the
    # kernel's lattice error; D off by 10 % would be off by 10 %.
    growth = (var[1:] - var[0]) / (2.0 * D * t[1:, None])
    assert np.all(np.abs(growth - 1.0) < 0.03), (growth.min(), growth.max())
    # peak: c_max / A = sigma0^2 / (sigma0^2 + 2 D t) in 2D. Measured 0.9964 at the end:
    # forward Euler at C = 0.03 (-0.8 %, from a run at C = 0.01), the lattice factor above
    # (-0.8 %) and the Laplacian's truncation error at sigma0 = 2.5 dx (+1.2 %) nearly cancel.
    # 3 % bounds each of them; D off by 10 % gives 7.5 % at the end.
    exact = 0.8 * SIGMA0**2 / (SIGMA0**2 + 2.0 * D * t)
    assert np.all(np.abs(peak / exact - 1.0) < 0.03), (peak / exact).min()
    # the explicit stability limit is the step taken: 0.03 R^2 / D
    radius = sim.state.radius
    assert set(result.dt_limits) <= {"scalar_diffusion", "t_end"}
    assert result.dt_max == pytest.approx(0.03 * radius**2 / D)
    # the dye mass is conserved
    assert blob_moments(sim.state, centre)[2] == pytest.approx(
        0.8 * 2 * math.pi * SIGMA0**2 * 1000.0, rel=1e-9
    )


def test_the_criterion_is_set_by_the_adaptive_policy(resting_box):
    sim = Simulation.from_config(
        {
            "scene": {"kind": "resting_box", "n": 16, "t_end": 0.5},
            "equations": [{"kind": "passive_scalar", "D": D}],
            "time_step": {"kind": "adaptive", "criteria": {"scalar_diffusion": 0.01}},
        }
    )
    result = sim.run(max_steps=3)
    assert result.dt_max == pytest.approx(0.01 * sim.state.radius**2 / D)


def test_pair_term_matches_a_brute_force_over_all_pairs():
    # random particles with unequal densities and masses: the fused loop against numpy
    from sphframe_scalar._pairs import inverse_density, scalar_pair

    rng = np.random.default_rng(7)
    n, h = 120, 0.12
    x = rng.random((n, 2))
    m = rng.uniform(0.5, 1.5, n)
    rho = rng.uniform(900.0, 1100.0, n)
    c = rng.random(n)
    kernel = registry.get("kernels", "cubic_spline")()
    ck = kernel.compiled(h, 2)
    nl = registry.get("neighbour_search", "all_pairs")().build(x, ck.radius)
    term = PairTerm(
        scalar_pair,
        into=("dc",),
        constants={"D": D},
        prepare=inverse_density,
        prepared=("inv_rho",),
    )
    dc = run_terms(ck, nl, {"x": x, "m": m, "rho": rho, "c": c}, [term], out={"dc": 1})["dc"]

    xij = x[:, None, :] - x[None, :, :]
    r = np.sqrt((xij**2).sum(-1))
    np.fill_diagonal(r, 1.0)
    F = np.where(r < ck.radius, kernel.dWdr(r.ravel(), h, 2).reshape(n, n) / r, 0.0)
    np.fill_diagonal(F, 0.0)
    eta2 = 1e-4 * h * h
    K = D * m[None, :] * (1 / rho[:, None] + 1 / rho[None, :]) * F * r**2 / (r**2 + eta2)
    expected = (K * (c[:, None] - c[None, :])).sum(axis=1)
    assert np.allclose(dc, expected, rtol=1e-10, atol=1e-14 * np.abs(expected).max())
    # the weights are symmetric: sum_i m_i dc_i = 0 to round-off, although rho varies
    assert abs(np.dot(m, dc)) < 1e-13 * np.dot(m, np.abs(dc))


class DyeMass(Recorder):
    def __init__(self):
        self.mass = []

    def start(self, state):
        self.record(state)

    def record(self, state):
        self.mass.append(dye_mass(state))


def _dam_break(with_scalar: bool) -> dict:
    from sphframe.api import registry as reg

    scene = reg.get("scenes", "dam_break")(n=10, T_end=0.5)
    eqs = [dict(e) for e in scene.defaults()["equations"]]
    if with_scalar:
        eqs.append({"kind": "passive_scalar", "D": 1e-4})
    return {"scene": {"kind": "dam_break", "n": 10, "T_end": 0.5}, "equations": eqs}


def _rate_loops(sim):
    # the generated loops of one rate evaluation, each with the terms it fuses
    loops = list(sim.fused_loops)
    return [lp for lp in loops if any(t.owner.stage == Stage.RATES for t in lp.terms)], loops


def test_dam_break_conserves_the_dye_mass_in_one_fused_pass():
    sim = Simulation.from_config(_dam_break(True))
    record = DyeMass()
    result = sim.run([record])
    st = sim.state
    mass = np.asarray(record.mass)
    assert result.steps > 100 and st.t == pytest.approx(sim.t_end)
    # Sum_i m_i c_i over the fluid is conserved to round-off at every step (measured 3e-16
    # relative after 222 steps), while the blob spreads and moves with the collapsing column
    assert np.abs(mass / mass[0] - 1.0).max() < 1e-13
    c = st.particles["c"]
    assert c[st.free].max() < 0.9 and c[st.free].min() >= 0.0
    wall = st.particles.group("wall")
    assert np.all(c[wall] == 0.0)  # walls carry no dye (zero flux)
    # one pair pass for all the rates: the scalar's term joins the loop of continuity,
    # delta-SPH, momentum and artificial viscosity, and no loop is added
    rates, loops = _rate_loops(sim)
    assert len(rates) == 1
    owners = [t.owner.kind for t in rates[0].terms]
    assert "passive_scalar" in owners and "momentum" in owners and "continuity" in owners
    plain = Simulation.from_config(_dam_break(False))
    plain.setup()
    assert len(_rate_loops(plain)[1]) == len(loops)


def test_bad_initial_conditions_are_refused_naming_the_field(resting_box):
    with pytest.raises(ConfigError, match=r"equations\[0\].*initial.*lo .* must be below hi"):
        load_config(
            {
                "scene": "resting_box",
                "equations": [
                    {
                        "kind": "passive_scalar",
                        "initial": {"kind": "patch", "lo": [0.5, 0], "hi": [0.2, 1]},
                    }
                ],
            }
        )
    with pytest.raises(
        ConfigError, match=r"equations\[0\]\.initial: kind 'blob' .* 'gaussian', 'patch'"
    ):
        load_config(
            {
                "scene": "resting_box",
                "equations": [{"kind": "passive_scalar", "initial": {"kind": "blob"}}],
            }
        )
    # a table without a kind is a Gaussian blob
    cfg = load_config(
        {
            "scene": "resting_box",
            "equations": [{"kind": "passive_scalar", "initial": {"width": 0.02}}],
        }
    )
    assert cfg.equations[0].initial.kind == "gaussian" and cfg.equations[0].initial.width == 0.02
    with pytest.raises(ConfigError, match=r"equations\[0\]\.D"):
        load_config({"scene": "resting_box", "equations": [{"kind": "passive_scalar", "D": -1}]})
    sim = Simulation.from_config(
        {
            "scene": "resting_box",
            "equations": [
                {
                    "kind": "passive_scalar",
                    "initial": {"kind": "gaussian", "centre": [0.5, 0.5, 0.5]},
                }
            ],
        }
    )
    with pytest.raises(CompositionError, match=r"initial\.centre .* 3 component.* 2D"):
        sim.setup()


def test_patch_is_carried_unchanged_without_diffusion(resting_box):
    sim = Simulation.from_config(
        {
            "scene": {"kind": "resting_box", "n": 20, "t_end": 0.1},
            "equations": [
                {
                    "kind": "passive_scalar",
                    "D": 0.0,
                    "initial": {"kind": "patch", "lo": [0.2, 0.2], "hi": [0.5, 0.4], "value": 0.5},
                }
            ],
            "time_step": {"kind": "fixed", "dt": 0.05},
        }
    )
    sim.run()
    p = sim.state.particles
    inside = np.all((p["x"] >= [0.2, 0.2]) & (p["x"] <= [0.5, 0.4]), axis=1)
    assert inside.sum() == 6 * 4
    assert np.array_equal(p["c"], np.where(inside, 0.5, 0.0))
    assert isinstance(sim.equations[0], PassiveScalar)


def _sphframe(*argv, cwd):
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).parent / "sphframe"  # the console script of this environment
    return subprocess.run([str(exe), *argv], capture_output=True, text=True, cwd=cwd)


def test_cli_adds_the_scalar_and_refuses_a_bad_one_with_exit_2(tmp_path):
    base = [
        "run",
        "dam_break",
        "--set",
        "scene.n=6",
        "--set",
        "scene.T_end=0.05",
        "--set",
        "equations.5.kind=passive_scalar",
        "--no-output",
        "--quiet",
    ]
    ok = _sphframe(*base, "--set", "equations.5.D=1e-5", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert "front_rms" in ok.stdout
    bad = _sphframe(
        *base, "--set", "equations.5.initial={kind='gaussian', centre=[0, 0, 0]}", cwd=tmp_path
    )
    assert bad.returncode == 2
    assert "initial.centre = [0.0, 0.0, 0.0] has 3 component(s), but the scene is 2D" in bad.stderr
    assert "Traceback" not in bad.stderr and list(tmp_path.iterdir()) == []
