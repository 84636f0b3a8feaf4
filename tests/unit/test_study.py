"""``sphframe study``: the grid, the records, the cache, the backends, bad input, failed runs.

Studies here are tiny (the diffusion scene at n = 10 and 20 for 100 steps of dt = 1e-4), so the
whole file runs in well under a minute on two cores; most use ``jobs=0`` (in this process) and
one each goes through the process pool and a dask LocalCluster.
"""

from __future__ import annotations

import csv
import json
import math

import pytest

from sphframe.cli import main
from sphframe.errors import ConfigError
from sphframe.study import StudyInterrupted, execution, run_study
from sphframe.study.grid import Point, Sweep, _refuse_bad_values, combinations, split_values
from sphframe.study.plots import fitted_order, left_out

#: 100 steps, no steady-state stop: each run takes milliseconds after compilation
TINY = ["scene.t_end=0.01", "time_step.dt=1e-4", "scene.steady_tol=0"]
SWEEP = {"scene.n": [10, 20]}


def _direct_errors(n: int) -> dict[str, float]:
    """The same configuration run by hand, without the study machinery."""
    from sphframe.config.pipeline import resolve_config
    from sphframe.solver.simulation import Simulation

    cfg = resolve_config("diffusion", [*TINY, f"scene.n={n}"])
    return Simulation.from_config(cfg).run().errors


@pytest.fixture(scope="module")
def pooled(tmp_path_factory):
    """The tiny study through the default backend (a spawn pool of 2 workers)."""
    out = tmp_path_factory.mktemp("study")
    table = run_study("diffusion", SWEEP, overrides=TINY, out=out, jobs=2, progress=False)
    return out, table


# ---- outputs --------------------------------------------------------------------------------
def test_study_writes_csv_json_and_figures(pooled):
    out, table = pooled
    assert [r["outcome"] for r in table] == ["ok", "ok"]
    rows = list(csv.DictReader((out / "study.csv").open()))
    assert [r["scene.n"] for r in rows] == ["10", "20"]
    for col in (
        "error",
        "wall_s",
        "startup_s",
        "steps",
        "particles",
        "particle_steps_per_s",
        "mean_neighbours",
        "dt_limits",
        "errors.L2@end",
        "errors.Linf_vs_steady",
    ):
        assert col in rows[0], col
    assert rows[0]["error_name"] == "L2@end" and rows[0]["steps"] == "100"
    assert rows[0]["dt_limits"] == "fixed 100%"
    data = json.loads((out / "study.json").read_text())
    assert data["base_config"]["scene"]["t_end"] == 0.01
    assert data["versions"]["sphframe"] and data["base_plugins"]["kernel"]["kind"]
    assert data["grid"]["sweeps"] == {"scene.n": ["10", "20"]}
    assert len(data["runs"]) == 2 and data["runs"][1]["settings"] == {"scene.n": "20"}
    for name in ("work_precision.png", "convergence.png"):
        assert (out / name).stat().st_size > 10_000
    # one numba thread per worker, so that timings are comparable
    assert {r["numba_threads"] for r in table} == {1}


def test_study_records_the_scenes_own_errors(pooled):
    _, table = pooled
    for rec, n in zip(table, (10, 20), strict=True):
        direct = _direct_errors(n)
        for name, value in direct.items():  # deterministic: identical numbers
            assert rec["errors"][name] == value, name
        assert rec["error"] == direct["L2@t=0.01"]  # the primary error, L2@end
    # the error falls with resolution, and a cubic spline has 20 neighbours at h = 1.25 dx
    assert table[1]["error"] < table[0]["error"]
    assert table[0]["mean_neighbours"] == pytest.approx(20.0)
    assert table[0]["particles"] == 17 * 17 and table[0]["free_particles"] == 81
    assert table[0]["wall_s"] > 0 and table[0]["startup_s"] > 0


def test_rerun_is_a_cache_hit_and_force_reruns(pooled, monkeypatch):
    out, first = pooled
    calls = []
    monkeypatch.setattr(execution, "execute", lambda t: calls.append(t) or {})
    again = run_study("diffusion", SWEEP, overrides=TINY, out=out, jobs=0, progress=False)
    assert calls == [] and all(r["cached"] for r in again)
    assert [r["wall_s"] for r in again] == [r["wall_s"] for r in first]
    monkeypatch.undo()
    # one new value: only it runs
    more = run_study(
        "diffusion", {"scene.n": [10, 20, 12]}, overrides=TINY, out=out, jobs=0, progress=False
    )
    assert [r["cached"] for r in more] == [True, True, False]
    forced = run_study(
        "diffusion",
        SWEEP,
        overrides=TINY,
        out=out,
        jobs=0,
        progress=False,
        force=True,
        figures=False,
    )
    assert not any(r["cached"] for r in forced)
    assert [r["errors"] for r in forced] == [r["errors"] for r in first]


def test_dask_local_cluster_gives_the_same_errors(pooled, tmp_path):
    pytest.importorskip("distributed")
    _, table = pooled
    viadask = run_study(
        "diffusion",
        SWEEP,
        overrides=TINY,
        out=tmp_path,
        jobs=2,
        scheduler="local",
        progress=False,
        figures=False,
    )
    assert [r["errors"] for r in viadask] == [r["errors"] for r in table]
    assert json.loads((tmp_path / "study.json").read_text())["protocol"]["workers"] == "dask"


def test_rows_and_to_pandas(pooled):
    _, table = pooled
    rows = table.rows()
    assert rows[0]["scene.n"] == "10" and rows[0]["errors.L2@end"] == table[0]["error"]
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="needs pandas"):
            table.to_pandas()
    else:
        df = table.to_pandas()
        assert list(df["scene.n"]) == ["10", "20"]


# ---- failed runs are rows -------------------------------------------------------------------
def test_a_run_the_checks_refuse_is_a_row(tmp_path):
    # explicit Euler at dt = 5e-3 is ~40x over its limit at n = 20: refused before it runs
    t = run_study(
        "diffusion",
        {"time_step.dt": [1e-4, 5e-3]},
        overrides=["scene.t_end=0.2", "scene.n=20", "scene.steady_tol=0"],
        out=tmp_path / "a",
        jobs=0,
        progress=False,
    )
    assert [r["outcome"] for r in t] == ["ok", "refused"]
    assert "explicit stability limit" in t[1]["reason"]


def test_unstable_and_refused_runs_are_rows(tmp_path, monkeypatch):
    # explicit Euler at dt = 5e-3 is ~40x over its limit at n = 20: with the pre-run checks
    # bypassed (in process: jobs=0) the guard stops it
    from sphframe.solver.simulation import Simulation

    monkeypatch.setattr(Simulation, "check", lambda self: (self.setup(), [])[1])
    t = run_study(
        "diffusion",
        {"time_step.dt": [1e-4, 5e-3]},
        overrides=["scene.t_end=0.2", "scene.n=20", "scene.steady_tol=0"],
        out=tmp_path / "a",
        jobs=0,
        progress=False,
    )
    assert [r["outcome"] for r in t] == ["ok", "unstable"]
    assert "maximum principle" in t[1]["reason"]  # the guard: T left its physical range
    assert math.isnan(t[1]["error"]) and t[1]["steps"] > 0
    assert any("unstable" in ln and "dt=0.005" in ln for ln in left_out(t))
    assert (tmp_path / "a" / "work_precision.png").exists()
    # a periodic channel shorter than 2.5 kernel radii cannot be built: refused, with why
    p = run_study(
        "poiseuille",
        {"scene.columns": [4, 12]},
        overrides=["scene.t_end=1e-3", "scene.n=8"],
        jobs=0,
        progress=False,
    )
    assert [r["outcome"] for r in p] == ["refused", "ok"]
    assert "scene.columns" in p[0]["reason"]


def test_an_unexpected_failure_is_a_row(monkeypatch, tmp_path):
    from sphframe.solver.simulation import Simulation

    def boom(self, *a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(Simulation, "run", boom)
    t = run_study("diffusion", SWEEP, overrides=TINY, jobs=0, progress=False, out=tmp_path)
    assert [r["outcome"] for r in t] == ["error", "error"]
    assert "RuntimeError: disk on fire" in t[0]["reason"]
    assert not list((tmp_path / "cache").glob("*.json"))  # a failure like that is not cached


def test_interrupt_keeps_finished_runs_in_the_cache(monkeypatch, tmp_path):
    real = execution.execute
    seen = []

    def interrupted_second(task):
        seen.append(task)
        if len(seen) == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(execution, "execute", interrupted_second)
    with pytest.raises(StudyInterrupted) as info:
        run_study("diffusion", SWEEP, overrides=TINY, out=tmp_path, jobs=0, progress=False)
    assert (info.value.done, info.value.total) == (1, 2)
    assert not (tmp_path / "study.csv").exists()  # no half-written study
    monkeypatch.undo()
    t = run_study(
        "diffusion", SWEEP, overrides=TINY, out=tmp_path, jobs=0, progress=False, figures=False
    )
    # the finest run is submitted first (so that long runs do not finish alone at the end)
    assert [r["cached"] for r in t] == [False, True]


# ---- bad input: exit 2 before any run, naming the sweep ---------------------------------------
@pytest.mark.parametrize(
    "args, words",
    [
        (["--sweep", "kernel.hfactor=1.2,1.3"], ["--sweep kernel.hfactor=1.2,1.3", "Extra inputs"]),
        (["--sweep", "scene.n=10,2"], ["--sweep scene.n=10,2", "value 2", "greater than or equal"]),
        (["--sweep", "kernel.kind=cubic_spline,cubic"], ["value cubic", "cubic_spline"]),
        (["--sweep", "scene.n="], ["--sweep scene.n=", "empty sweep"]),
        (["--sweep", "scene.n=10,,20"], ["empty value"]),
        (["--sweep", "scene.n=10,10"], ["given twice"]),
        (["--sweep", "scene.n"], ["expected PATH=V1,V2"]),
        ([], ["needs at least one sweep"]),
        (
            [
                "--sweep",
                "scene.n=" + ",".join(map(str, range(10, 50))),
                "--sweep",
                "kernel.h_factor=" + ",".join(f"1.{k:02d}" for k in range(30)),
            ],
            ["1,200 runs", "--max-runs"],
        ),
        (
            ["--sweep", "scene.n=10,20", "--sweep", "kernel.h_factor=1.2", "--zip"],
            ["--zip", "as many values"],
        ),
        (["--sweep", "scene.n=10", "--repeat", "0"], ["--repeat 0"]),
        (["--sweep", "scene.n=10", "--set", "scene.D=-1"], ["scene.D"]),
    ],
)
def test_bad_input_is_refused_before_any_run(args, words, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(execution, "execute", lambda t: pytest.fail("a run was started"))
    out = tmp_path / "out"
    assert main(["study", "diffusion", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)
    assert "Traceback" not in err and not out.exists()


def test_unreachable_scheduler_is_refused(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(execution, "CONNECT_TIMEOUT", 1.0)
    monkeypatch.setattr(execution, "execute", lambda t: pytest.fail("a run was started"))
    out = tmp_path / "out"
    code = main(
        [
            "study",
            "diffusion",
            "--sweep",
            "scene.n=10,20",
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "--scheduler tcp://127.0.0.1:9" in err and "cannot reach" in err
    assert not out.exists()


def test_max_runs_lets_a_large_grid_through():
    from sphframe.study.grid import plan

    sweeps = {"scene.n": list(range(10, 50)), "kernel.h_factor": [1.2 + k / 100 for k in range(30)]}
    with pytest.raises(ConfigError, match="1,200 runs"):
        plan("diffusion", sweeps)
    assert len(plan("diffusion", sweeps, max_runs=1200).points) == 1200


# ---- the grid -------------------------------------------------------------------------------
def test_split_values_keeps_tables_and_arrays_whole():
    assert split_values('a,[1, 2],{kind = "x", y = 1},"p,q"') == [
        "a",
        "[1, 2]",
        '{kind = "x", y = 1}',
        '"p,q"',
    ]
    assert split_values("") == []


def test_product_and_zip():
    a, b = Sweep.make("scene.n", [10, 20]), Sweep.make("kernel.kind", ["x", "y"])
    assert combinations([a, b], False) == [
        {"scene.n": "10", "kernel.kind": "x"},
        {"scene.n": "10", "kernel.kind": "y"},
        {"scene.n": "20", "kernel.kind": "x"},
        {"scene.n": "20", "kernel.kind": "y"},
    ]
    assert combinations([a, b], True) == [
        {"scene.n": "10", "kernel.kind": "x"},
        {"scene.n": "20", "kernel.kind": "y"},
    ]
    assert Sweep.make("kernel", [{"kind": "lucy_quartic", "h_factor": 2.6}]).values == (
        '{kind = "lucy_quartic", h_factor = 2.6}',
    )


def test_a_value_failing_only_with_some_others_leaves_those_runs_out():
    a, b = Sweep.make("p.a", [1, 2]), Sweep.make("p.b", [3, 4])
    pts = [
        Point(0, {"p.a": "1", "p.b": "3"}),
        Point(1, {"p.a": "1", "p.b": "4"}, refused="x"),
        Point(2, {"p.a": "2", "p.b": "3"}),
        Point(3, {"p.a": "2", "p.b": "4"}),
    ]
    _refuse_bad_values([a, b], pts)  # no value fails everywhere: a refused row, no error
    pts[3].refused = "p.b: no"
    with pytest.raises(ConfigError, match=r"--sweep p.b=3,4: value 4: p.b: no"):
        _refuse_bad_values([a, b], pts)


def test_fitted_order_is_the_least_squares_slope():
    n = [10, 20, 40, 80]
    assert fitted_order(n, [3.0 * k**-2.0 for k in n]) == pytest.approx(2.0)
    assert fitted_order([1e-3, 2e-3], [1e-4, 4e-4], decreasing=False) == pytest.approx(2.0)
    assert math.isnan(fitted_order([10], [1.0]))


def test_help_lists_the_options(capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for opt in (
        "--sweep",
        "--zip",
        "--repeat",
        "--jobs",
        "--scheduler",
        "--out",
        "--force",
        "--max-runs",
        "--error",
    ):
        assert opt in text


def test_the_primary_error_is_the_scenes_own_declaration():
    """Studies plot what ``Scene.primary_error`` names: the first-party scenes' choices, and a
    third-party scene's without any table in sphframe to extend."""
    from typing import ClassVar, Literal

    from sphframe import registry
    from sphframe.study.errors import primary_error
    from sphframe_plugins.scenes.diffusion import Diffusion

    assert {
        k: primary_error(k)
        for k in ("diffusion", "dam_break", "hydrostatic", "poiseuille", "taylor_green")
    } == {
        "diffusion": "L2@end",
        "dam_break": "front_rms",
        "hydrostatic": "p_profile_max_wc",
        "poiseuille": "Linf",
        "taylor_green": "L1",
    }

    class HotSquare(Diffusion):
        kind: Literal["hot_square"] = "hot_square"
        primary_error: ClassVar[str | None] = "Linf@end"

    class Undeclared(Diffusion):
        kind: Literal["undeclared_square"] = "undeclared_square"
        primary_error: ClassVar[str | None] = None

    registry.register("scenes", HotSquare)
    registry.register("scenes", Undeclared)
    try:
        assert primary_error("hot_square") == "Linf@end"
        assert primary_error("undeclared_square") is None  # the first reported error
        assert primary_error("no_such_scene") is None
    finally:
        registry.unregister("scenes", "hot_square")
        registry.unregister("scenes", "undeclared_square")


def test_a_run_is_timed_by_the_fastest_of_its_repeats_never_the_warm_up(monkeypatch):
    # issue 18: with repeat=1 everywhere, the first repeat (or the compiling warm-up) and the
    # minimum are one number; three stubbed repeats of 3, 1 and 2 s after a 9 s warm-up tell
    # them apart
    import types

    from sphframe.session.session import Status
    from sphframe.study import execution

    walls = iter([9.0, 3.0, 1.0, 2.0])
    cpus = iter([8.0, 2.5, 0.9, 0.8])  # the least CPU need not be the least wall

    class FakeSession:
        def __init__(self, config):
            self.simulation = types.SimpleNamespace(current_state=None)

        def execute(self, max_steps=None):
            result = types.SimpleNamespace(
                wall_time=next(walls), startup_time=0.5, errors={"L2": 0.1}, t=1.0, steps=11,
                dt_limits={"fixed": 10}, n_particles=100, n_free=80, rate_evaluations=10,
                neighbour_builds=1, dt_min=0.1, dt_max=0.1, cpu_time=next(cpus),
                pair_interactions=12345, particle_updates=880,
            )  # fmt: skip
            return types.SimpleNamespace(status=Status.DONE, result=result)

    monkeypatch.setattr(execution, "RunSession", FakeSession)
    monkeypatch.setattr(execution, "mean_neighbours", lambda state: 20.0)
    rec = execution.execute({"config": {}, "repeat": 3})
    assert rec["outcome"] == "ok"
    assert rec["wall_all_s"] == [3.0, 1.0, 2.0]  # the warm-up is not a repeat
    assert rec["wall_s"] == 1.0
    assert rec["cpu_all_s"] == [2.5, 0.9, 0.8]
    assert rec["cpu_s"] == 0.8
    assert (rec["pair_interactions"], rec["particle_updates"]) == (12345, 880)
    assert rec["particle_steps_per_s"] == pytest.approx(100 * 10 / 1.0)
