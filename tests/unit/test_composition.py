"""Composing pair terms: bad compositions refused before the run (naming the plugin and the
field), the loops the framework fuses for the scenes, and a third-party term joining them.

The test equations are in ``tests/helpers/pair_terms_fixtures.py`` (their njit functions must be
importable by module path); they use sphframe's public interfaces only.
"""

from __future__ import annotations

import contextlib
import inspect
import io

import numpy as np
import pytest
from helpers import pair_oracles as O
from helpers import pair_terms_fixtures as fx
from helpers.cloud import H_FACTOR, CloudScene, particle_set

from sphframe import Simulation
from sphframe.cli import main
from sphframe.compile.fusion import FusedLoop, PairTermError
from sphframe.config.models import FixedTimeStep
from sphframe.data.fields import FieldConflict
from sphframe.errors import CompositionError
from sphframe_plugins.equations.momentum import Momentum
from sphframe_plugins.equations.shifting import ParticleShifting
from sphframe_plugins.integrators.explicit import Euler
from sphframe_plugins.kernels.cubic_spline import CubicSpline
from sphframe_plugins.neighbour_search.cell_list import CellList

FIXTURES = "helpers.pair_terms_fixtures"


def lattice_simulation(equations, n: int = 6, dim: int = 2, **extra) -> Simulation:
    """A Simulation (not set up) of an n^dim lattice of fluid with x, m, rho, v (and ``extra``
    fields) and the given equations."""
    dx = 0.1
    axes = np.meshgrid(*[(np.arange(n) + 0.5) * dx] * dim, indexing="ij")
    x = np.stack([a.ravel() for a in axes], axis=1)
    k = x.shape[0]
    fields = {
        "x": x,
        "m": np.full(k, 1000.0 * dx**dim),
        "rho": np.full(k, 1000.0),
        "v": np.zeros((k, dim)),
        **{name: f(k, dim) for name, f in extra.items()},
    }
    scene = CloudScene(dim=dim, dx=dx)
    scene._particles = particle_set(dim, {"fluid": fields})
    return Simulation(
        scene,
        kernel=CubicSpline(h_factor=H_FACTOR),
        neighbour_search=CellList(),
        equations=list(equations),
        integrator=Euler(),
        time_step=FixedTimeStep(dt=1e-6),
    )


def fused_loops(sim) -> list[FusedLoop]:
    return list(sim.fused_loops)


def term_names(loop: FusedLoop) -> list[str]:
    return [t.pair.py_func.__name__ for t in loop.terms]


# ---- bad input, refused by Simulation.setup --------------------------------------------------
def test_a_field_that_nothing_provides_is_refused_naming_the_plugin_and_the_field():
    sim = lattice_simulation([fx.ReadsUnprovided()])
    with pytest.raises(CompositionError) as info:
        sim.setup()
    msg = str(info.value)
    assert "test_reads_conc" in msg and "'conc'" in msg
    assert "test_cloud" in msg  # ... and says which scene does not provide it
    assert sim.state is None  # refused before anything was built to run


@pytest.mark.parametrize("other, problem", [(fx.VectorC, "vector"), (fx.KelvinC, "'K'")])
def test_two_incompatible_declarations_are_refused_naming_both(other, problem):
    sim = lattice_simulation([fx.ScalarC(), other()])
    with pytest.raises(FieldConflict) as info:
        sim.setup()
    msg = str(info.value)
    assert "'c'" in msg and "test_c_scalar" in msg and other.kind_name() in msg
    assert problem in msg
    assert sim.state is None


def test_a_pair_term_that_does_not_compile_is_refused_with_the_plugins_line():
    sim = lattice_simulation([fx.DoesNotCompile()])
    with pytest.raises(PairTermError) as info:
        sim.setup()
    msg = str(info.value)
    lines, first = inspect.getsourcelines(fx.tuple_plus_float_pair.py_func)
    bad_line = first + next(k for k, ln in enumerate(lines) if "(1.0, 2.0)" in ln)
    assert "test_does_not_compile" in msg
    assert "tuple_plus_float_pair" in msg
    assert "pair_terms_fixtures.py" in msg and f"line {bad_line}" in msg, msg
    # ... and what is wrong there: numba's typing failure or the offending source line
    assert "UniTuple" in msg or "(1.0, 2.0)" in msg, msg
    assert len(msg) < 400, f"{len(msg)} characters: {msg}"
    assert "Traceback" not in msg and 'File "' not in msg
    assert sim.state is None and sim._dt_history == []  # refused before any step: not set up


def test_a_pair_term_summing_into_a_field_its_equation_does_not_write_is_refused():
    sim = lattice_simulation([fx.IntoUndeclared()])
    with pytest.raises(PairTermError) as info:
        sim.setup()
    msg = str(info.value)
    assert "test_into_undeclared" in msg and "'rho'" in msg and "plain_pair" in msg
    assert "writes" in msg


def test_a_finish_function_writing_a_field_its_equation_only_reads_is_refused():
    sim = lattice_simulation([fx.FinishWritesInput()])
    with pytest.raises(PairTermError) as info:
        sim.setup()
    msg = str(info.value)
    assert "test_finish_writes_input" in msg and "rho" in msg
    assert "writes_its_input_finish" in msg
    assert len(msg) < 400, f"{len(msg)} characters: {msg}"
    assert "Traceback" not in msg


# ---- ... and by the CLI: exit 2, nothing written ------------------------------------------------
BAD_CASES = {
    "unprovided_field": ([("test_reads_conc", "ReadsUnprovided")], ["test_reads_conc", "conc"]),
    "incompatible": (
        [("test_c_scalar", "ScalarC"), ("test_c_vector", "VectorC")],
        ["test_c_scalar", "test_c_vector", "'c'"],
    ),
    "does_not_compile": (
        [("test_does_not_compile", "DoesNotCompile")],
        ["test_does_not_compile", "tuple_plus_float_pair"],
    ),
    "into_undeclared": (
        [("test_into_undeclared", "IntoUndeclared")],
        ["test_into_undeclared", "rho"],
    ),
    "finish_writes_input": (
        [("test_finish_writes_input", "FinishWritesInput")],
        ["test_finish_writes_input", "rho"],
    ),
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_cli_refuses_a_bad_composition_with_exit_2_and_writes_nothing(case, fake_plugins, tmp_path):
    extra, words = BAD_CASES[case]
    for kind, cls in extra:
        fake_plugins.add("equations", kind, value=f"{FIXTURES}:{cls}")
    eqs = "\n".join(f'[[equations]]\nkind = "{k}"\n' for k, _ in extra)
    cfg = tmp_path / "bad.toml"
    cfg.write_text(
        '[scene]\nkind = "diffusion"\nn = 6\n\n[[equations]]\nkind = "diffusion"\n\n'
        + eqs
        + '\n[[boundaries]]\nkind = "dirichlet"\ngroup = "boundary"\n'
        'field = "T"\n'
    )
    out_dir = tmp_path / "run"
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(["run", str(cfg), "--out", str(out_dir)])
    except Exception as exc:  # noqa: BLE001 - the point: it must not escape as a traceback
        pytest.fail(f"sphframe run raised {type(exc).__name__} ({exc}) instead of exiting 2")
    assert rc == 2, (rc, err.getvalue())
    msg = err.getvalue()
    for w in words:
        assert w in msg, msg
    assert "Traceback" not in msg
    assert not out_dir.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


# ---- what the framework fuses ---------------------------------------------------------------
@pytest.mark.parametrize("scene", ["dam_break", "hydrostatic"])
def test_the_wcsph_rates_run_in_one_loop_and_the_wall_extrapolation_in_its_own(scene):
    sim = Simulation.from_config({"scene": {"kind": scene, "n": 4}})
    sim.setup()
    loops = fused_loops(sim)
    owners = [[t.owner.kind for t in lp.terms] for lp in loops]
    assert owners == [
        ["adami_wall"],
        ["continuity", "delta_sph", "momentum", "artificial_viscosity"],
    ]
    wall, rates = loops
    assert wall.rows == "wall" and rates.rows is None  # the walls' rows, then the fluid's
    # stage order: the equation of state, then the walls (which read p), then the rates
    eos = next(e for e in sim.equations if e.kind == "tait")
    order = [getattr(s, "__self__", s) for s in sim.plan]
    assert order.index(eos) < order.index(wall) < order.index(rates)
    assert len(order) == 3


def test_particle_shiftings_advection_correction_runs_in_a_second_pass():
    # the correction reads vs, which the first term's finish writes: same stage, same rows, so
    # only the data dependence can keep it out of the first pass
    sim = lattice_simulation(
        [Momentum(), ParticleShifting(advection_correction=True)], p=lambda k, d: np.zeros(k)
    )
    sim.setup()
    where = {}
    for k, lp in enumerate(fused_loops(sim)):
        for name in term_names(lp):
            where[name] = k
    assert where["shifting_advection_pair"] > where["shifting_pair"], where
    assert where["momentum_pair"] == where["shifting_pair"]  # no dependence: fused


def test_a_third_party_pair_term_joins_the_fused_rates_loop(fake_plugins):
    """Installed through entry points, with no change to sphframe: a passive scalar with its
    own evolved field and a source added into the density rate fuse with the dam break's rates
    (one pass over the pairs) and give their oracles' values."""
    fake_plugins.add("equations", "test_scalar", value=f"{FIXTURES}:PassiveScalar", dist="acme-dye")
    fake_plugins.add(
        "equations", "test_density_source", value=f"{FIXTURES}:DensitySource", dist="acme-dye"
    )
    from sphframe.config.pipeline import defaults_for

    eqs = defaults_for("dam_break", {"n": 4})["equations"]
    eqs += [{"kind": "test_scalar", "kappa": 0.01}, {"kind": "test_density_source", "gain": 0.5}]
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 4}, "equations": eqs})
    st = sim.setup()
    owners = [[t.owner.kind for t in lp.terms] for lp in fused_loops(sim)]
    assert owners == [
        ["adami_wall"],
        [
            "continuity",
            "delta_sph",
            "momentum",
            "artificial_viscosity",
            "test_scalar",
            "test_density_source",
        ],
    ]
    assert ("c", "dc") in st.integrated  # declared and evolved: allocated and integrated
    # the third-party sums against their oracles; the rest of drho is the composition without
    # them (the same state, evaluated by the first-party loop alone)
    p = st.particles
    rng = np.random.default_rng(7)
    p["c"][:] = rng.uniform(0.0, 1.0, p.n)
    sim.compute_rates()
    base = Simulation.from_config({"scene": {"kind": "dam_break", "n": 4}})
    base.setup()
    assert np.array_equal(base.state.particles["x"], p["x"])
    base.compute_rates()
    nf = st.free.stop
    P = O.Pairs(p["x"].copy(), st.h, np.zeros(2), nf)
    dc, dc_scale = O.brookshaw(P, p["m"], p["rho"], p["c"], 0.01)
    O.assert_close(p["dc"][:nf], dc[:nf], dc_scale[:nf], 1e-10, "third-party scalar")
    src, src_scale = O.rowsum(p["m"][None, :] * P.W, P.others)  # sum_j m_j W_ij, j != i
    base_drho = base.state.particles["drho"][:nf]
    O.assert_close(
        p["drho"][:nf] - base_drho,
        0.5 * src[:nf],
        0.5 * src_scale[:nf] + np.abs(base_drho),
        1e-10,
        "third-party density source",
    )
    dv0 = base.state.particles["dv"]
    np.testing.assert_allclose(p["dv"], dv0, rtol=0, atol=1e-12 * np.abs(dv0).max())
