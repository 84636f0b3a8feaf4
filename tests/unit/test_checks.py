"""Pre-run checks (sphframe.solver.checks): each refused command of issue 8 exits 2, writes nothing,
and names the field, the value and the bound."""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.cli import main
from sphframe.solver import checks


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _findings(cfg):
    return Simulation.from_config(cfg).check()


def _refused(tmp_path, *argv):
    out = tmp_path / "out"
    rc, stdout, err = _main(["run", *argv, "--out", str(out)])
    assert rc == 2, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a temporary folder
    assert "running" not in stdout  # refused before the start line
    return err


# ---- fixed dt above the explicit limit --------------------------------------------------------
def test_fixed_dt_above_the_acoustic_limit_is_refused_with_the_limit(tmp_path):
    err = _refused(
        tmp_path,
        "dam_break",
        "--set",
        "scene.n=10",
        "--set",
        "time_step.kind=fixed",
        "--set",
        "time_step.dt=0.005",
        "--set",
        "scene.t_end=0.045",
    )
    # c0 = 10 sqrt(2 g 2a), R = 2.6 dx: acoustic limit 0.125 R / c0
    a, g = 0.05715, 9.81
    limit = 0.125 * 2.6 * a / 10 / (10 * math.sqrt(2 * g * 2 * a))
    assert "time_step.dt: 0.005 s is" in err and "explicit stability limit" in err
    assert f"{limit:.3g}" in err and "acoustic" in err
    assert "time_step.kind = 'adaptive'" in err


@pytest.mark.parametrize(
    "argv",
    [
        ["--set", "time_step.dt=1e100", "--set", "scene.t_end=9e100"],
        ["--set", "time_step.dt=0.006", "--set", "scene.t_end=0.5", "--set", "scene.steady_tol=0"],
    ],
    ids=["dt=1e100", "dt=0.006"],
)
def test_fixed_dt_above_the_diffusion_limit_is_refused(tmp_path, argv):
    err = _refused(tmp_path, "diffusion", "--set", "scene.n=10", *argv)
    assert "largest stable dt is 0.005438 s" in err  # 2 / rho(A) at n = 10 (see below)
    assert "backward_euler" in err and "crank_nicolson" in err  # the implicit alternative


def test_the_exact_diffusion_limit_is_where_forward_euler_turns_unstable():
    """The bound 2/rho(A) is exact: just below it the largest mode decays, just above it
    grows (compared with the amplification factor 1 - dt lambda of that mode)."""
    import scipy.sparse as sp

    sim = Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}})
    lim = checks.explicit_limit(sim)
    st = sim.state
    A = sp.csr_matrix(sim.equations[0].linear_operator(st)[0])
    free = np.zeros(st.particles.n, bool)
    free[st.free] = True
    Aff = A[free][:, free].toarray()
    lam = np.linalg.eigvals(Aff)
    assert lim.exact == pytest.approx(2 / np.abs(lam).max(), rel=1e-6)
    growth = np.abs(1 + 1.01 * lim.exact * lam).max()  # T^{n+1} = (1 + dt lambda) T^n
    decay = np.abs(1 + 0.99 * lim.exact * lam).max()
    assert decay < 1 < growth
    assert lim.monotone == pytest.approx(1 / np.abs(np.diag(Aff)).max())


def test_fixed_dt_below_the_limit_is_accepted_and_between_the_bounds_warned():
    lim = checks.explicit_limit(Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}}))
    ok = _findings(
        {
            "scene": {"kind": "diffusion", "n": 10},
            "time_step": {"kind": "fixed", "dt": 0.9 * lim.monotone},
        }
    )
    assert ok == []
    warn = _findings(
        {
            "scene": {"kind": "diffusion", "n": 10},
            "time_step": {"kind": "fixed", "dt": 0.5 * (lim.monotone + lim.exact)},
        }
    )
    assert [f.severity for f in warn] == ["warning"] and "maximum principle" in warn[0].message


def test_every_default_scene_passes_the_checks():
    for scene in ("diffusion", "dam_break", "hydrostatic", "poiseuille", "taylor_green"):
        found = _findings({"scene": {"kind": scene, "n": 10}})
        assert found == [], (scene, [f.line() for f in found])


# ---- neighbours ---------------------------------------------------------------------------------
def test_too_few_neighbours_is_refused(tmp_path):
    err = _refused(tmp_path, "diffusion", "--set", "scene.n=10", "--set", "kernel.h_factor=0.5")
    assert "kernel.h_factor" in err and "0 neighbours" in err and "at least 8" in err
    assert "use h_factor >=" in err


@pytest.mark.parametrize(
    "kind,h,refused",
    [
        ("cubic_spline", 0.5, True),
        ("cubic_spline", 0.8, True),
        ("cubic_spline", 1.0, False),
        ("lucy_quartic", 1.4, True),
        ("lucy_quartic", 2.6, False),
        ("quintic_spline", 0.5, True),
        ("quintic_spline", 1.0, False),
        ("wendland_c2", 0.6, True),
        ("wendland_c2", 1.3, False),
    ],
)
def test_neighbour_rule_per_kernel(kind, h, refused):
    from sphframe import registry

    kernel = registry.get("kernels", kind)(h_factor=h)
    count, zeroth, first = checks.lattice_neighbours(kernel, 2)
    cfg = type("C", (), {"kernel": kernel, "scene": type("S", (), {"dim": 2})()})()
    found = checks.check_neighbours(cfg)
    assert bool(found) == refused, (count, zeroth, first)


def test_lattice_neighbour_count_is_the_number_of_lattice_points_in_the_support():
    from sphframe import registry

    cubic = registry.get("kernels", "cubic_spline")
    # R = 2.6 dx in 2D: rings at 1, sqrt2, 2, sqrt5 -> 4 + 4 + 4 + 8 = 20 (the "about 21")
    assert checks.lattice_neighbours(cubic(h_factor=1.3), 2)[0] == 20
    assert checks.lattice_neighbours(cubic(h_factor=1.3), 1)[0] == 4
    assert checks.lattice_neighbours(cubic(h_factor=0.5), 3)[0] == 0


# ---- non-finite values --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "item,field",
    [
        ("scene.t_end=inf", "scene.t_end"),
        ("time_step.dt=inf", "time_step.dt"),
        ("scene.D=inf", "scene.D"),
        ("scene.T_bottom=nan", "scene.T_bottom"),
        ("scene.T_bottom=-inf", "scene.T_bottom"),
    ],
)
def test_non_finite_values_are_refused(tmp_path, item, field):
    err = _refused(tmp_path, "diffusion", "--set", "scene.n=10", "--set", item)
    assert f"{field}:" in err and "not a finite number" in err


def test_non_finite_value_in_a_list_is_refused():
    found = checks.check_finite({"scene": {"report_times": [0.1, float("nan")]}})
    assert [f.field for f in found] == ["scene.report_times[1]"]


# ---- integrator -------------------------------------------------------------------------------
def test_an_implicit_integrator_on_nonlinear_equations_is_refused(tmp_path):
    err = _refused(
        tmp_path, "dam_break", "--set", "scene.n=10", "--set", "integrator.kind=backward_euler"
    )
    assert "integrator.kind: 'backward_euler' is implicit" in err
    assert "'momentum'" in err and "'tait'" in err and "use an explicit integrator" in err


def test_an_implicit_integrator_on_diffusion_is_accepted():
    assert (
        _findings(
            {
                "scene": {"kind": "diffusion", "n": 10},
                "integrator": {"kind": "crank_nicolson"},
                "time_step": {"kind": "fixed", "dt": 1.0},
            }
        )
        == []
    )


# ---- sound speed --------------------------------------------------------------------------------
def test_a_low_sound_speed_gets_a_warning_and_runs(tmp_path):
    rc, out, err = _main(
        [
            "run",
            "dam_break",
            "--set",
            "scene.n=6",
            "--set",
            "scene.c0_factor=5",
            "--set",
            "scene.T_end=0.05",
            "--no-output",
            "--quiet",
        ]
    )
    assert rc == 0, err
    assert "warning:" in err and "scene.c0_factor" in err and "expected speed" in err


def test_findings_are_plain_data_for_the_tui():
    [f] = _findings({"scene": {"kind": "dam_break", "n": 6, "c0_factor": 5}})
    assert (f.severity, f.field, f.check) == ("warning", "scene.c0_factor", "sound_speed")
    assert f.suggestion and f.message
    # the config-only checks need no simulation
    from sphframe.config.pipeline import load_config

    cfg = load_config(
        {
            "scene": {"kind": "diffusion", "n": 10},
            "kernel": {"kind": "cubic_spline", "h_factor": 0.5},
        }
    )
    assert [x.field for x in checks.config_findings(cfg)] == ["kernel.h_factor"]


def test_the_script_api_refuses_too(tmp_path):
    sim = Simulation.from_config({"scene": {"kind": "diffusion", "n": 10, "t_end": math.inf}})
    with pytest.raises(checks.CheckFailed, match="scene.t_end: inf is not a finite number"):
        sim.run()


def test_large_linear_problems_bracket_the_limit(monkeypatch):
    """Above EXACT_BELOW free particles rho(A) is not computed (ARPACK is slow there) but
    bracketed: Gershgorin's bound (safe) below the exact limit, a Rayleigh quotient above it."""
    exact = checks.explicit_limit(
        Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}})
    ).exact
    monkeypatch.setattr(checks, "EXACT_BELOW", 10)
    lim = checks.explicit_limit(Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}}))
    assert lim.criterion == "gershgorin" and lim.exact is None
    assert lim.dt < exact <= lim.unstable_above < 1.01 * exact

    def severity(dt):
        return [
            f.severity
            for f in _findings(
                {"scene": {"kind": "diffusion", "n": 10}, "time_step": {"kind": "fixed", "dt": dt}}
            )
        ]

    assert severity(0.9 * lim.dt) == []
    assert severity(0.5 * (lim.dt + exact)) == ["warning"]
    assert severity(1.05 * lim.unstable_above) == ["error"]


def test_linearity_is_declared_on_the_equation_interface():
    """``Equation.linear_operator`` defaults to None (not linear); ``is_linear`` says whether a
    class provides it, which the config-only integrator check needs (it has no state)."""
    from sphframe import registry
    from sphframe.interfaces import Equation

    diffusion = registry.get("equations", "diffusion")()
    momentum = registry.get("equations", "momentum")()
    assert diffusion.is_linear() and not momentum.is_linear()
    assert Equation.linear_operator(momentum, None) is None
    sim = Simulation.from_config({"scene": {"kind": "diffusion", "n": 8}})
    A, b = sim.equations[0].linear_operator(sim.setup())
    n = sim.state.particles.n
    assert A.shape == (n, n) and b.shape == (n,)


def test_the_checked_limit_is_kept_on_the_simulation_for_the_guard():
    """The pre-run dt check hands the limit it found to the guard through the simulation's
    declared ``explicit_limit``; an adaptive step has none."""
    sim = Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}})
    assert sim.explicit_limit is None
    assert sim.check() == []
    assert isinstance(sim.explicit_limit, checks.ExplicitLimit)
    again = checks.explicit_limit(Simulation.from_config({"scene": {"kind": "diffusion", "n": 10}}))
    assert sim.explicit_limit.dt == pytest.approx(again.dt, rel=1e-9)  # ARPACK's own round-off
    adaptive = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 10}, "time_step": {"kind": "adaptive"}}
    )
    adaptive.check()
    assert adaptive.explicit_limit is None and adaptive.find_explicit_limit() is None


def test_a_scene_and_an_integrator_declare_their_own_scales_on_the_interface():
    """``Scene.velocity_scale()`` (default None: estimated) sets the sound-speed check's U;
    ``Integrator.real_stability_bound`` (default 2) the exact explicit bound beta / rho(A)."""
    from typing import ClassVar

    from sphframe_plugins.integrators.explicit import Euler
    from sphframe_plugins.scenes.dam_break import DamBreak

    class Fast(DamBreak):
        def velocity_scale(self):
            return self.c0  # c0 = 1 x U: far below 10 U

    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 6}})
    sim.setup()
    assert sim.scene.velocity_scale() is None and checks.check_sound_speed(sim) == []
    fast = Simulation(
        Fast(n=6),
        kernel=sim.kernel,
        neighbour_search=sim.neighbour_search,
        equations=sim.equations,
        boundaries=sim.boundaries,
        integrator=sim.integrator,
        time_step=sim.time_step.config,
    )
    fast.setup()
    [f] = checks.check_sound_speed(fast)
    assert f.check == "sound_speed" and "is 1 x the expected speed" in f.message

    class Narrow(Euler):
        real_stability_bound: ClassVar[float] = 1.0

    cfg = {"scene": {"kind": "diffusion", "n": 10}}
    wide = checks.explicit_limit(Simulation.from_config(cfg))
    base = Simulation.from_config(cfg)
    narrow = checks.explicit_limit(
        Simulation(
            base.scene,
            kernel=base.kernel,
            neighbour_search=base.neighbour_search,
            equations=base.equations,
            boundaries=base.boundaries,
            integrator=Narrow(),
            time_step=base.time_step.config,
        )
    )
    assert Euler.real_stability_bound == 2.0
    assert narrow.exact == pytest.approx(0.5 * wide.exact, rel=1e-9)
