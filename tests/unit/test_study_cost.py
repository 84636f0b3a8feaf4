"""A study's cost: CPU time, the deterministic work counts, and the ``--cost`` axis.

The counts are checked exactly on tiny runs: the pair interactions of a run are the listed
pairs of each pair loop's rows summed over its calls, here recomputed from the neighbour list
the solver holds at each rate evaluation (not from the loops' own counters); particle updates
are the free particles times the steps.
"""

from __future__ import annotations

import math

import pytest

from sphframe.errors import ConfigError
from sphframe.solver.simulation import Simulation
from sphframe.study.docs import fastest_below
from sphframe.study.plots import plottable
from sphframe.study.records import StudyTable, check_cost, cost_of


def _listed_pairs(sim: Simulation) -> int:
    """The listed pairs of every pair loop's rows in the current neighbour list."""
    st = sim.current_state
    total = 0
    for loop in sim.fused_loops:
        rows = st.free if loop.rows is None else st.particles.group(loop.rows)
        total += int(st.nl.offsets[rows.stop]) - int(st.nl.offsets[rows.start])
    return total


def _counted(sim: Simulation) -> list[int]:
    """Wrap the simulation's rate evaluation to note the listed pairs each one evaluates
    (the neighbour list is rebuilt inside ``compute_rates``, so read it after)."""
    seen: list[int] = []
    inner = sim.compute_rates

    def compute_rates() -> None:
        inner()
        seen.append(_listed_pairs(sim))

    sim.compute_rates = compute_rates  # type: ignore[method-assign]
    return seen


def test_fixed_particles_pairs_are_the_list_length_times_evaluations():
    """Diffusion: particles do not move, so one list; every rate evaluation runs the one
    diffusion loop over the free rows."""
    sim = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 10, "t_end": 1e-3, "steady_tol": 0}}
    )
    res = sim.run()
    st = sim.current_state
    assert res.neighbour_builds == 1
    assert len(sim.fused_loops) == 1
    listed = int(st.nl.offsets[st.free.stop]) - int(st.nl.offsets[st.free.start])
    assert listed > 0
    assert res.pair_interactions == listed * res.rate_evaluations
    assert res.particle_updates == res.n_free * res.steps
    assert res.summary()["pair_interactions"] == res.pair_interactions


def test_moving_particles_pairs_follow_each_rebuilt_list():
    """Taylor–Green: the list is rebuilt as the particles move; the count is the sum over
    rate evaluations of whatever list each one used."""
    sim = Simulation.from_config({"scene": {"kind": "taylor_green", "n": 12, "t_end": 0.05}})
    sim.setup()  # its first rate evaluation happens here, before the wrapper
    first = sim.current_state.pair_interactions
    assert first == _listed_pairs(sim)
    seen = _counted(sim)
    sim.current_state.compute_rates = sim.compute_rates  # the integrator calls the state's
    res = sim.run(check=False)
    assert res.neighbour_builds >= 2, "the run should rebuild its list at least once"
    assert len(set(seen)) > 1, "the rebuilt lists differ in length"
    assert res.pair_interactions == first + sum(seen)
    assert res.rate_evaluations == 1 + len(seen)
    assert res.particle_updates == res.n_free * res.steps


def test_cpu_time_is_measured_over_the_stepping():
    sim = Simulation.from_config(
        {"scene": {"kind": "diffusion", "n": 10, "t_end": 1e-3, "steady_tol": 0}}
    )
    res = sim.run()
    assert math.isfinite(res.cpu_time) and res.cpu_time > 0
    # one thread doing the work: its CPU time cannot exceed the wall time by much (the
    # numba threads of a parallel loop could; these loops are small enough to run serial)
    assert res.cpu_time <= 2 * res.wall_time + 0.05


def test_counts_survive_a_checkpoint():
    cfg = {"scene": {"kind": "taylor_green", "n": 12, "t_end": 0.05}}
    a = Simulation.from_config(cfg)
    a.run(max_steps=5, check=False)
    saved = a.state_dict()
    b = Simulation.from_config(cfg)
    b.load_state_dict(saved)
    assert b.current_state.pair_interactions == a.current_state.pair_interactions
    assert b.current_state.particle_updates == a.current_state.particle_updates
    ra, rb = a.run(check=False), b.run(check=False)
    assert rb.pair_interactions == ra.pair_interactions
    assert rb.particle_updates == ra.particle_updates


# ---- the cost axis --------------------------------------------------------------------------
def _table(cost: str) -> StudyTable:
    """Two runs with 1 % error or below: A cheaper in wall time, B in CPU time and pairs."""
    runs = [
        {"run": 0, "settings": {"scene.n": "10"}, "outcome": "ok", "error": 0.008,
         "wall_s": 1.0, "cpu_s": 3.0, "pair_interactions": 9_000_000},
        {"run": 1, "settings": {"scene.n": "20"}, "outcome": "ok", "error": 0.009,
         "wall_s": 2.0, "cpu_s": 1.5, "pair_interactions": 4_000_000},
    ]  # fmt: skip
    return StudyTable("diffusion", ["scene.n"], runs, "L2", resolution="scene.n", cost=cost)


@pytest.mark.parametrize(("cost", "run"), [("wall", 0), ("cpu", 1), ("pairs", 1)])
def test_fastest_to_one_percent_is_picked_on_the_cost_axis(cost, run):
    assert fastest_below(_table(cost), 0.01)["run"] == run


def test_runs_the_clock_does_not_separate_are_a_tie_won_by_the_smaller_error():
    """Within 20 % of the cheapest CPU time the pick is the most accurate run (a second set of
    timings reorders such runs; their errors do not move); beyond 20 % the cheaper wins; on
    the exact pair count the cheapest always wins."""
    runs = [
        {"run": 0, "settings": {"scene.n": "10"}, "outcome": "ok", "error": 0.009,
         "wall_s": 1.0, "cpu_s": 1.0, "pair_interactions": 4_000_000},
        {"run": 1, "settings": {"scene.n": "20"}, "outcome": "ok", "error": 0.004,
         "wall_s": 1.0, "cpu_s": 1.15, "pair_interactions": 4_000_001},
        {"run": 2, "settings": {"scene.n": "30"}, "outcome": "ok", "error": 0.001,
         "wall_s": 1.0, "cpu_s": 1.3, "pair_interactions": 9_000_000},
    ]  # fmt: skip
    cpu = StudyTable("diffusion", ["scene.n"], runs, "L2", resolution="scene.n", cost="cpu")
    assert fastest_below(cpu, 0.01)["run"] == 1
    runs[1]["cpu_s"], runs[0]["cpu_s"] = 1.0, 1.15  # the other order of the clock: same pick
    assert fastest_below(cpu, 0.01)["run"] == 1
    runs[1]["cpu_s"] = 0.9  # now run 0 costs more than 1.2 x run 1: not in the tie
    assert fastest_below(cpu, 0.01)["run"] == 1
    runs[1]["cpu_s"], runs[0]["cpu_s"] = 1.25, 1.0  # run 1 beyond 1.2 x the cheapest
    assert fastest_below(cpu, 0.01)["run"] == 0
    pairs = StudyTable("diffusion", ["scene.n"], runs, "L2", resolution="scene.n", cost="pairs")
    assert fastest_below(pairs, 0.01)["run"] == 0


def test_a_run_without_the_cost_is_not_plotted():
    rec = {"outcome": "ok", "error": 0.1, "wall_s": 1.0}
    assert plottable(rec, "wall")
    assert not plottable(rec, "cpu")  # an old record: no CPU time
    assert math.isnan(cost_of(rec, "pairs"))


def test_an_unknown_cost_is_refused():
    with pytest.raises(ConfigError, match="--cost flops: not a cost axis; choose one of cpu"):
        check_cost("flops")


def test_the_work_precision_axis_says_which_cost(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from sphframe.study import plots

    labels: dict[str, str] = {}
    orig = plots._save
    for cost in ("cpu", "wall", "pairs"):

        def save(fig, path, cost=cost):
            labels[cost] = fig.axes[0].get_xlabel()
            return orig(fig, path)

        monkeypatch.setattr(plots, "_save", save)
        plots.work_precision(_table(cost), tmp_path / f"{cost}.png")
    assert labels["cpu"].startswith("CPU time")
    assert labels["wall"].startswith("wall time")
    assert labels["pairs"] == "pair interactions evaluated"


# ---- the command line -----------------------------------------------------------------------
TINY = ["--set", "scene.t_end=0.01", "--set", "time_step.dt=1e-4", "--set", "scene.steady_tol=0"]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ["--sweep", "kernel.kind=cubic_spline,wendland_c2", "--estimate", "L2@end"],
            ["--estimate L2@end: needs a swept resolution", "this study sweeps kernel.kind"],
        ),
        (["--sweep", "scene.n=10,20,40", "--plot-estimate"], ["--plot-estimate: needs"]),
        (["--sweep", "scene.n=10,20", "--cost", "flops"], ["--cost", "invalid choice: 'flops'"]),
    ],
)
def test_bad_cost_and_estimate_options_are_refused_before_any_run(
    args, words, tmp_path, capsys, monkeypatch
):
    from sphframe.cli import main
    from sphframe.study import execution

    monkeypatch.setattr(execution, "execute", lambda t: pytest.fail("a run was started"))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) if "flops" in args else _nothing():
        assert main(["study", "diffusion", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)
    assert "Traceback" not in err and not out.exists()


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_study_prints_and_writes_the_estimate(tmp_path, capsys):
    import json

    from sphframe.cli import main

    out = tmp_path / "out"
    argv = ["study", "diffusion", *TINY, "--sweep", "scene.n=10,20,40", "--jobs", "0"]
    argv += ["--estimate", "L2@end", "--plot-estimate", "--cost", "pairs", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Richardson estimate of L2@end" in text
    assert "monotone: three resolutions" in text
    data = json.loads((out / "study.json").read_text())
    assert data["cost"] == "pairs"
    est = data["estimate"]["families"]["diffusion"]
    assert est["quantity"] == "L2@end" and est["resolutions"] == ["40", "20", "10"]
    assert est["note"].startswith("three resolutions: the asymptotic range is assumed")
    # the plotted error of each run is its distance from the extrapolated value
    assert data["error_name"] == "|L2@end - extrapolated|"
    for r in data["runs"]:
        assert r["error"] == pytest.approx(abs(r["errors"]["L2@end"] - est["extrapolated"]))
    assert all(r["pair_interactions"] > 0 and r["cpu_s"] > 0 for r in data["runs"])
    assert "--cost pairs" in data["command"] and "--estimate L2@end" in data["command"]
