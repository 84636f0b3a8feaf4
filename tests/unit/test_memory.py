"""Memory refused before it is allocated (issue 18, item 7): the scenes count their particles
without building them, the estimate covers what a run allocates, a run that would not fit is
refused with exit 2 and the largest resolution that fits, and a MemoryError that happens
anyway ends in one line, exit 4 and nothing left behind."""

from __future__ import annotations

import contextlib
import io

import pytest

from sphframe import Simulation
from sphframe.cli import main
from sphframe.solver import checks, memory
from sphframe.solver.memory import Available


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    "scene",
    [
        {"kind": "dam_break", "n": 9},
        {"kind": "dam_break", "n": 7, "tank_length": 3.0},
        {"kind": "dam_break", "n": 6, "dim": 3},
        {"kind": "dam_break", "n": 6, "dim": 3, "depth": 1.5, "depth_boundary": "periodic"},
        {"kind": "hydrostatic", "n": 11},
        {"kind": "hydrostatic", "n": 8, "wall_height": 1.7},
        {"kind": "hydrostatic", "n": 6, "dim": 3},
        {"kind": "diffusion", "n": 13},
        {"kind": "taylor_green", "n": 12},
        {"kind": "poiseuille", "n": 9},
    ],
)
@pytest.mark.parametrize("kernel", ["cubic_spline", "quintic_spline"])
def test_particle_count_is_the_built_count(scene, kernel):
    """Every first-party scene counts, without building them, exactly the particles it builds
    (with the wall layers of a 2h and a 3h kernel)."""
    sim = Simulation.from_config({"scene": scene, "kernel": {"kind": kernel}})
    ctx = sim.build_context()
    assert sim.scene.particle_count(ctx) == sim.scene.build(ctx).n


@pytest.mark.parametrize("dim", [2, 3])
def test_estimate_covers_the_arrays_a_run_allocates(dim):
    """The estimate is at least what the set-up run holds in its fields and neighbour list,
    and within 1.6 times it (the rest is the solver's temporaries and the list's slack,
    measured as the module's table says)."""
    sim = Simulation.from_config(
        {"scene": {"kind": "dam_break", "n": 12 if dim == 2 else 8, "dim": dim}}
    )
    st = sim.setup()
    held = sum(a.nbytes for a in st.particles.fields.values())
    held += st.nl.offsets.nbytes + st.nl.indices.nbytes
    # the half loop's sums of every particle, allocated at each evaluation
    held += max(loop.layout.sum_columns for loop in sim.fused_loops) * 8 * st.particles.n
    k = checks.lattice_neighbours(sim.kernel, dim)[0]
    estimate = st.particles.n * memory.bytes_per_particle(dim, k)
    assert held <= estimate <= 1.6 * held


def _free(monkeypatch, gib: float) -> None:
    monkeypatch.setattr(memory, "available", lambda: Available(gib * 2**30, "(test)"))


def test_a_run_that_does_not_fit_is_refused_with_the_largest_that_does(monkeypatch):
    _free(monkeypatch, 1.0)
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 1500}})
    found = checks.check_memory(sim)
    assert [f.severity for f in found] == ["error"]
    (f,) = found
    assert f.field == "scene.n"
    assert "n = 1500 makes 4,551,165 particles" in f.message and "GiB" in f.message
    best = int(f.suggestion.split("is ")[1].split(";")[0])
    per = memory.bytes_per_particle(2, checks.lattice_neighbours(sim.kernel, 2)[0])

    def need(n):
        s = sim.scene.model_copy(update={"n": n})
        return s.particle_count(type(sim.build_context()).for_scene(s, sim.kernel)) * per

    budget = memory.FIT_FRACTION * 2**30
    assert need(best) <= budget < need(best + 1)
    assert sim.state is None  # nothing was built


def test_more_than_half_the_free_memory_is_a_warning(monkeypatch):
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 200}})
    per = memory.bytes_per_particle(2, checks.lattice_neighbours(sim.kernel, 2)[0])
    need = sim.scene.particle_count(sim.build_context()) * per
    _free(monkeypatch, 1.5 * need / 2**30)
    assert [f.severity for f in checks.check_memory(sim)] == ["warning"]
    _free(monkeypatch, 2.5 * need / 2**30)
    assert checks.check_memory(sim) == []


def test_cli_refuses_before_allocating_and_writes_nothing(monkeypatch, tmp_path):
    _free(monkeypatch, 0.5)
    built = []
    monkeypatch.setattr(Simulation, "setup", lambda self: built.append(1))
    out = tmp_path / "run"
    rc, _, err = _main(["run", "dam_break", "--set", "scene.n=4000", "--out", str(out), "--quiet"])
    assert rc == 2
    assert "scene.n: n = 4000 makes 32,136,410 particles" in err
    assert "the largest scene.n that fits" in err
    assert not built and list(tmp_path.iterdir()) == []


def test_a_memory_error_in_a_step_is_one_line_exit_4_nothing_left(monkeypatch, tmp_path):
    calls = []
    real_step = Simulation.step

    def step(self, *a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise MemoryError("Unable to allocate 8.00 GiB for an array")
        return real_step(self, *a, **k)

    monkeypatch.setattr(Simulation, "step", step)
    out = tmp_path / "run"
    rc, _, err = _main(
        [
            "run",
            "dam_break",
            "--set",
            "scene.n=8",
            "--set",
            "scene.T_end=0.5",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert rc == 4
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == [
        "sphframe: out of memory at step 2; no output written; use a coarser resolution or "
        "free memory"
    ]
    assert list(tmp_path.iterdir()) == []


def test_a_scene_that_cannot_count_is_checked_once_built(monkeypatch):
    """A third-party scene without ``particle_count``: the built particles are counted
    before the fields and the neighbour list are allocated."""
    from sphframe.solver.checks import CheckFailed

    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 40}})
    monkeypatch.setattr(type(sim.scene), "particle_count", lambda self, ctx: None)
    assert checks.check_memory(sim) == []  # nothing to estimate before building
    _free(monkeypatch, 1e-4)
    allocated = []
    monkeypatch.setattr(Simulation, "_allocate_fields", lambda self, p: allocated.append(p))
    with pytest.raises(CheckFailed, match="n = 40 makes 4,583 particles"):
        sim.setup()
    assert not allocated
