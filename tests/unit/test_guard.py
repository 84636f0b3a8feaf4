"""The stability guard: every blow-up stopped before anything is written (issue 8)."""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest

from sphframe import Simulation
from sphframe.cli import main
from sphframe.errors import SimulationUnstable
from sphframe.interfaces.observer import Observer
from sphframe.io.output import OutputWriter
from sphframe.solver.guard import StabilityGuard


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


HOSTILE = {
    "dam_break_dt": [
        "dam_break",
        "--set",
        "scene.n=10",
        "--set",
        "time_step.kind=fixed",
        "--set",
        "time_step.dt=0.005",
        "--set",
        "scene.t_end=0.045",
    ],
    "diffusion_dt_1e100": [
        "diffusion",
        "--set",
        "scene.n=10",
        "--set",
        "time_step.dt=1e100",
        "--set",
        "scene.t_end=9e100",
    ],
    "diffusion_dt_0.006": [
        "diffusion",
        "--set",
        "scene.n=10",
        "--set",
        "time_step.dt=0.006",
        "--set",
        "scene.t_end=0.5",
        "--set",
        "scene.steady_tol=0",
    ],
}


@pytest.mark.parametrize("name", list(HOSTILE))
def test_hostile_commands_are_refused_or_stopped_and_write_nothing(tmp_path, name):
    out = tmp_path / "run"
    rc, _, err = _main(["run", *HOSTILE[name], "--out", str(out)])
    assert rc == 2 and "explicit stability limit" in err  # refused before the run
    # and when the checks are skipped, the guard stops them: exit 3, no folder
    rc, _, err = _main(["run", *HOSTILE[name], "--out", str(out), "--no-checks"])
    assert rc == 3, err
    assert list(tmp_path.iterdir()) == []
    flat = " ".join(err.split())
    assert "became unstable" in flat and "no output written" in flat
    assert "at particle" in flat and "x = (" in flat and "at step" in flat
    assert "set by the fixed criterion" in flat and "Likely cause: the fixed dt" in flat
    assert "explicit stability limit" in flat
    assert "Traceback" not in err


def test_the_dam_break_blow_up_is_caught_at_its_first_step_out_of_bounds():
    sim = Simulation.from_config(
        {
            "scene": {"kind": "dam_break", "n": 10, "t_end": 0.045},
            "time_step": {"kind": "fixed", "dt": 0.005},
        }
    )
    with pytest.raises(SimulationUnstable) as info:
        sim.run(check=False)
    e = info.value
    assert e.step <= 3 and e.particle is not None and e.position.shape == (2,)
    assert "density" in e.what and e.criterion == "fixed"
    # before the guard stopped it, no state was negative-density or outside the tank
    assert e.t < 0.045


def test_diffusion_maximum_principle_is_enforced():
    sim = Simulation.from_config(
        {
            "scene": {"kind": "diffusion", "n": 10, "t_end": 0.5, "steady_tol": 0},
            "time_step": {"kind": "fixed", "dt": 0.006},
        }
    )
    with pytest.raises(SimulationUnstable, match="maximum principle") as info:
        sim.run(check=False)
    T = sim.state.particles["T"]
    # caught within 1 % of the boundary range, long before T reaches -82,410 K
    assert T[sim.state.free].min() > -10 and T.max() < 110
    assert info.value.step < 84  # t_end / dt = 83 steps


class Poke(Observer):
    """Changes the state after the guard has looked at it (at step ``at``)."""

    def __init__(self, at, fn):
        self.at, self.fn = at, fn

    def on_step(self, sim):
        if sim.state.step == self.at:
            self.fn(sim.state)


def _dam(**kw):
    return Simulation.from_config({"scene": {"kind": "dam_break", "n": 6, "T_end": 0.3, **kw}})


@pytest.mark.parametrize(
    "fn,match,particle",
    [
        (lambda st: st.particles["v"].__setitem__((3, 0), np.nan), "non-finite", 3),
        (
            lambda st: st.particles["v"].__setitem__((3, 0), 2 * st.constants["c0"]),
            "exceeded the artificial sound speed",
            3,
        ),
        (lambda st: st.particles["x"].__setitem__((0, 1), -2 * st.dx), "left the domain", 0),
        (lambda st: st.particles["rho"].__setitem__(5, 0.3 * st.constants["rho0"]), "density", 5),
        (lambda st: st.particles["rho"].__setitem__(5, 1.6 * st.constants["rho0"]), "density", 5),
    ],
    ids=["nan", "speed", "through-wall", "density-low", "density-high"],
)
def test_each_criterion_names_the_particle_and_its_position(fn, match, particle):
    sim = _dam()
    sim.setup()
    guard = sim.observers[0]
    guard.on_start(sim)  # the initial state passes
    fn(sim.state)
    with pytest.raises(SimulationUnstable, match=match) as info:
        guard.check(sim, force=True)
    assert info.value.particle == particle
    assert np.array_equal(info.value.position, sim.state.particles["x"][particle])


def test_a_state_that_breaks_within_a_step_is_reported_as_unstable():
    """NaN injected after the guard's look: the next step fails inside a compiled loop; that
    is reported as an instability, not a traceback."""
    sim = _dam()
    with pytest.raises(SimulationUnstable, match="non-finite"):
        sim.run([Poke(5, lambda st: st.particles["v"].__setitem__((3, 0), np.nan))], check=False)


def test_a_free_surface_splash_above_the_open_top_is_not_a_wall_crossing():
    sim = _dam()
    sim.setup()
    guard = sim.observers[0]
    guard.on_start(sim)
    lo, hi = guard._box
    box = sim.scene.box()
    assert hi[1] > 1.9 * box[1][1]  # open top: a whole tank height of margin
    assert lo[1] == pytest.approx(-0.5 * sim.state.dx)  # the bottom wall: half a spacing


def test_a_particle_over_a_wall_top_is_diagnosed_as_a_splash_not_a_penetration():
    """Beyond the side wall but above its top (the 3D building's far-corner splash that went
    over a 0.45 m wall): the cause says so and names the remedy; through the wall (below its
    top) keeps the generic diagnosis."""
    sim = _dam()
    sim.setup()
    guard = sim.observers[0]
    guard.on_start(sim)
    st = sim.state
    x = st.particles["x"]
    walls = np.ones(x.shape[0], dtype=bool)
    walls[st.free] = False
    top = float(x[walls, 1].max())
    hi = sim.scene.box()[1]
    x[0] = (hi[0] + 2 * st.dx, top + 3 * st.dx)  # beyond the right wall, above its top
    with pytest.raises(SimulationUnstable, match="left the domain") as info:
        guard.check(sim, force=True)
    assert "over the wall at x" in info.value.cause and "taller" in info.value.cause
    assert f"y = {top:.4g}" in info.value.cause
    x[0] = (hi[0] + 2 * st.dx, 0.5 * top)  # through the right wall
    with pytest.raises(SimulationUnstable, match="left the domain") as info:
        guard.check(sim, force=True)
    assert "over the wall" not in info.value.cause and "wall penetration" in info.value.cause


def test_a_poked_snapshot_state_is_never_written(tmp_path):
    """An observer between the guard and the writer corrupts the state at a snapshot step:
    the writer makes the guard look again before writing, so no folder appears."""
    sim = _dam()
    target = tmp_path / "run"
    writer = OutputWriter(target, config=sim.config, snapshots=2, vtk=False, plots=False)
    poke = Poke(-1, None)

    def at_the_end(s):
        poke.at = -1
        s.particles["rho"][2] = np.nan

    class LastStep(Observer):
        def on_step(self, sim):
            if sim.done():
                at_the_end(sim.state)

    with pytest.raises(SimulationUnstable, match="non-finite"):
        sim.run([LastStep(), writer], check=False)
    assert list(tmp_path.iterdir()) == []


def test_a_state_corrupted_after_the_last_step_is_caught_in_the_final_state():
    """An observer after the guard corrupts the state in the last step's ``on_step``, after
    the guard's own look at that step; no output writer is there to make it look again. Only
    the guard's final-state check can catch it (issue 18: a mutation that dropped that check
    passed every behavioural test)."""
    sim = _dam()

    class LastStep(Observer):
        def on_step(self, sim):
            if sim.done():
                sim.state.particles["rho"][2] = np.nan

    with pytest.raises(SimulationUnstable, match="non-finite") as info:
        sim.run([LastStep()], check=False)
    assert "in the final state" in str(info.value)
    assert sim.state.t == pytest.approx(sim.t_end)  # it ran to the end: not a step's check


def test_the_guard_looks_at_every_step_and_the_final_state():
    sim = _dam()
    result = sim.run()
    guard = next(ob for ob in sim.observers if isinstance(ob, StabilityGuard))
    assert guard.checks == result.steps + 2  # the initial state, every step, the final state


def test_run_twice_and_step_after_the_end_raise():
    from sphframe.errors import SimulationFinished

    sim = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 8, "t_end": 1e-3, "steady_tol": 0}}
    )
    r = sim.run()
    assert r.t == pytest.approx(1e-3)
    with pytest.raises(SimulationFinished, match="already reached t_end"):
        sim.step()
    with pytest.raises(SimulationFinished, match="raise sim.t_end"):
        sim.run()
    sim.t_end = 2e-3  # documented: raising t_end continues the run
    r2 = sim.run()
    assert r2.t == pytest.approx(2e-3) and r2.steps == 2 * r.steps


def test_a_run_stopped_by_max_steps_continues():
    sim = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 8, "t_end": 1e-3, "steady_tol": 0}}
    )
    assert sim.run(max_steps=30).steps == 30
    assert sim.run().t == pytest.approx(1e-3)


def test_the_guard_counts_find_what_the_scans_find():
    """The branch-free counting passes (run every step) agree with the serial scans that
    locate the first fault (run only when a count is not zero)."""
    from sphframe.solver import _guard_loops as g

    rng = np.random.default_rng(5)
    for n in (3, 5000):  # the serial and the parallel twin
        a = rng.normal(size=n)
        assert g.count_nonfinite(a.view(np.uint64)) == 0 and g.first_nonfinite(a) == -1
        for bad in (np.nan, np.inf, -np.inf):
            b = a.copy()
            b[n // 2] = bad
            b[n - 1] = bad
            assert g.count_nonfinite(b.view(np.uint64)) == 2
            assert g.first_nonfinite(b) == n // 2
        assert g.count_outside_range(a, 0, n, -10.0, 10.0) == 0
        assert g.count_outside_range(a, 0, n, 0.0, 10.0) == int((a < 0).sum())
        v = rng.normal(size=(n, 2))
        assert g.max_row_norm2(v, 0, n) == (v * v).sum(axis=1).max()
        assert g.max_row_norm2(v, 0, 0) == 0.0
        lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
        inside = np.all((v >= lo) & (v <= hi), axis=1)
        assert g.count_outside_box(v, 0, n, lo, hi) == int((~inside).sum())
        assert g.outside_box(v, 0, n, lo, hi) == int(np.argmin(inside))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_the_box_count_is_the_rows_outside_nan_included(dim):
    """:func:`count_outside_box` (its 2D and 3D rows written out) counts what numpy counts,
    a NaN coordinate as outside, within the rows asked."""
    from sphframe.solver._guard_loops import count_outside_box

    rng = np.random.default_rng(dim)
    x = rng.uniform(-0.2, 1.2, (3000, dim))
    x[7, dim - 1] = np.nan
    lo, hi = np.zeros(dim), np.ones(dim)
    want = int((~((x[5:2900] >= lo) & (x[5:2900] <= hi)).all(axis=1)).sum())
    assert count_outside_box(x, 5, 2900, lo, hi) == want
