"""One run session (issue 15): ``sphframe run``, the terminal UI's worker and a study's worker
run a config through :class:`~sphframe.session.session.RunSession` and give the same outcome,
each in its own words, for a normal run, a run the pre-run checks refuse, a blow-up the
stability guard stops and a cancelled run; and the session's own contract (one run per session,
a cancel before the start, a composition that cannot be built, a final checkpoint and resume).

A small diffusion scene (8 x 8 intervals, dt = 1e-4 s) throughout: seconds once compiled.
"""

from __future__ import annotations

import contextlib
import io
import signal

import numba
import pytest

from sphframe.cli import main
from sphframe.config.pipeline import resolve_config, to_dict
from sphframe.io import checkpoint
from sphframe.session.session import Outcome, RunSession, Status
from sphframe.solver.simulation import Simulation
from sphframe.study import execution

workers = pytest.importorskip("sphframe_tui.workers")

SMALL = ["scene.n=8", "scene.t_end=0.01", "scene.steady_tol=0", "time_step.dt=1e-4"]  # 100 steps
#: forward Euler at D dt / dx^2 ~ 0.6, 1.17 x its explicit limit: refused, or blows up at step 12
OVER = ["scene.n=8", "scene.t_end=1", "time_step.dt=0.01"]
LONG = ["scene.n=8", "scene.t_end=1", "scene.steady_tol=0", "time_step.dt=1e-4"]  # 10,000 steps


@pytest.fixture(autouse=True)
def _numba_threads():
    """A study's worker runs numba on one thread (``one_numba_thread``): give the others back."""
    n = numba.get_num_threads()
    yield
    numba.set_num_threads(n)


@pytest.fixture
def outcomes(monkeypatch):
    """Every Outcome a session returns during the test, in order."""
    seen: list[Outcome] = []
    real = RunSession.execute

    def spy(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        seen.append(out)
        return out

    monkeypatch.setattr(RunSession, "execute", spy)
    return seen


def cli(overrides, *extra):
    """``sphframe run diffusion --set ... --no-output --quiet``: (exit status, stderr)."""
    argv = [
        "run",
        "diffusion",
        *[a for o in overrides for a in ("--set", o)],
        "--no-output",
        "--quiet",
        *extra,
    ]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, err.getvalue()


def tui(overrides, job_hook=None):
    """The TUI's worker body, in this thread: the run's record."""
    job = workers.RunJob(1, resolve_config("diffusion", overrides), None)
    if job_hook is not None:
        job_hook(job)
    return job.execute()


def study(overrides):
    """A study's worker on one configuration (one warm-up, one timed run): its row."""
    return execution.execute(
        {"config": to_dict(resolve_config("diffusion", overrides)), "warmup_steps": 3, "repeat": 1}
    )


def three(seen, run_cli, run_tui, run_study):
    """Run the three front ends; return their results and the last Outcome of each."""
    got, last = [], []
    for run in (run_cli, run_tui, run_study):
        del seen[:]
        got.append(run())
        last.append(seen[-1])
    return got, last


REAL_STEP = Simulation.step


def before_step(monkeypatch, at, action):
    """Call ``action()`` just before step ``at`` is taken (replacing an earlier such patch)."""
    real = REAL_STEP

    def step(self):
        if self.state is not None and self.state.step == at - 1:
            action()
        return real(self)

    monkeypatch.setattr(Simulation, "step", step)


# ---- the three front ends, one outcome ---------------------------------------------------------
def test_a_normal_run_is_done_everywhere(outcomes):
    ((rc, err), rec, row), (a, b, c) = three(
        outcomes, lambda: cli(SMALL), lambda: tui(SMALL), lambda: study(SMALL)
    )
    assert (rc, rec.status, row["outcome"]) == (0, "done", "ok"), (err, rec.message, row)
    assert [o.status for o in (a, b, c)] == [Status.DONE] * 3
    assert a.result.steps == b.result.steps == c.result.steps == row["steps"] == 100
    assert a.reason == b.reason == c.reason == rec.message == "t_end reached"
    for o in (b, c):  # the study's worker runs numba on one thread: round-off at most
        assert o.result.errors == pytest.approx(a.result.errors, rel=1e-12)
    assert rec.result is b.result and a.folder is b.folder is c.folder is None


def test_a_dt_above_the_limit_is_refused_everywhere(outcomes):
    ((rc, err), rec, row), (a, b, c) = three(
        outcomes, lambda: cli(OVER), lambda: tui(OVER), lambda: study(OVER)
    )
    assert (rc, rec.status, row["outcome"]) == (2, "refused", "refused")
    assert [o.status for o in (a, b, c)] == [Status.REFUSED] * 3
    assert a.problems == b.problems == c.problems
    assert "explicit stability limit" in a.problems[0] and a.problems[0] in err
    assert a.result is None and a.step == 0  # built and checked, never stepped
    assert rec.message == f"refused by the pre-run checks: {b.reason}"
    assert row["reason"] == c.reason and row["steps"] == 0


def test_a_blow_up_is_stopped_by_the_guard_everywhere(outcomes, monkeypatch):
    # the checks are off: --no-checks for the CLI; for the TUI and the study, which have no
    # such switch, the checks find nothing
    monkeypatch.setattr(Simulation, "check", lambda self: (self.setup(), [])[1])
    ((rc, err), rec, row), (a, b, c) = three(
        outcomes, lambda: cli(OVER, "--no-checks"), lambda: tui(OVER), lambda: study(OVER)
    )
    assert (rc, rec.status, row["outcome"]) == (3, "unstable", "unstable")
    assert [o.status for o in (a, b, c)] == [Status.UNSTABLE] * 3
    d = [o.diagnosis for o in (a, b, c)]
    assert d[0].step == d[1].step == d[2].step == a.step == 12
    assert d[0].particle == d[1].particle == d[2].particle
    assert str(d[0]) == str(d[1]) and "maximum principle" in str(d[2])
    assert "became unstable" in err and "field 'T'" in err
    assert rec.message.startswith(f"the run became unstable: {d[1]}")
    assert row["reason"] == str(d[2]) and row["steps"] == 12


def test_a_cancelled_run_is_cancelled_everywhere(outcomes, monkeypatch):
    # each front end's own way to stop: SIGINT for the CLI (held to the end of the step), the
    # cancel of the TUI's run, Ctrl-C in a study worker's process (a KeyboardInterrupt)
    before_step(monkeypatch, 20, lambda: signal.raise_signal(signal.SIGINT))
    del outcomes[:]
    rc, err = cli(LONG)
    a = outcomes[-1]
    assert rc == 130 and "interrupted at step 20" in err and "(SIGINT); nothing written" in err

    job_box = []
    before_step(monkeypatch, 20, lambda: job_box[0].cancel())
    rec = tui(LONG, job_hook=job_box.append)
    b = outcomes[-1]
    assert rec.status == "cancelled" and rec.message.startswith("cancelled at step 20")

    def ctrl_c():
        raise KeyboardInterrupt

    before_step(monkeypatch, 21, ctrl_c)  # after step 20, as the others
    with pytest.raises(KeyboardInterrupt):  # the study stops; no row
        study(LONG)
    c = outcomes[-1]
    assert [o.status for o in (a, b, c)] == [Status.CANCELLED] * 3
    assert a.step == b.step == c.step == 20
    assert (a.signal, b.signal, c.signal) == (signal.SIGINT, None, None)
    assert a.result is None and a.checkpoint is None


# ---- the session itself ------------------------------------------------------------------------
def test_a_session_runs_once():
    s = RunSession(resolve_config("diffusion", SMALL))
    assert s.execute(max_steps=2).status is Status.DONE
    with pytest.raises(RuntimeError, match="has run"):
        s.execute()


def test_a_cancel_before_the_start_runs_nothing(tmp_path):
    s = RunSession(resolve_config("diffusion", SMALL), folder=tmp_path / "run")
    s.cancel()
    out = s.execute()
    assert out.status is Status.CANCELLED and out.step == 0 and out.reason == "cancelled"
    assert list(tmp_path.iterdir()) == []


def test_a_composition_that_cannot_be_built_is_refused():
    s = RunSession({"scene": {"kind": "poiseuille", "columns": 4, "n": 8}})
    assert s.prepare() == [] and not s.ready
    out = s.execute()
    assert out.status is Status.REFUSED and out.step is None
    assert out.problems[0].startswith("(composition): scene.columns")


def test_a_config_that_does_not_validate_is_refused():
    out = RunSession({"scene": {"kind": "diffusion", "n": 2}}).execute()
    assert out.status is Status.REFUSED and out.problems[0].startswith("scene.n:")


def test_a_failure_is_an_outcome_with_its_traceback(monkeypatch):
    def boom(self, *a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(Simulation, "run", boom)
    out = RunSession(resolve_config("diffusion", SMALL)).execute()
    assert out.status is Status.FAILED and out.reason == "RuntimeError: disk on fire"
    assert "Traceback" in out.traceback() and "disk on fire" in out.traceback()


def test_a_cancel_with_checkpoints_keeps_a_final_checkpoint_that_resumes(tmp_path, monkeypatch):
    cfg = resolve_config(
        "diffusion",
        [*SMALL, 'output.checkpoint_every="1000 steps"', "output.vtk=false", "output.plots=false"],
    )
    full = RunSession(cfg, folder=tmp_path / "full").execute()
    assert full.status is Status.DONE and full.folder == tmp_path / "full"

    s = RunSession(cfg, folder=tmp_path / "run", command="sphframe run (test)")
    before_step(monkeypatch, 40, s.cancel)  # during step 40, as the TUI's button would
    cut = s.execute()
    monkeypatch.undo()
    assert cut.status is Status.CANCELLED and cut.step == 40
    assert cut.checkpoint is not None and checkpoint.load(cut.checkpoint)["sim"]["step"] == 40
    assert not (tmp_path / "run").exists()

    # this process is alive, so locate() would call the folder busy: read it directly
    resume = checkpoint.Resume(cut.checkpoint, checkpoint.load(cut.checkpoint))
    resume.verify(cfg)
    again = RunSession(cfg, resume=resume)
    assert again.folder == tmp_path / "run" and again.command == "sphframe run (test)"
    assert again.prepare() == []  # a resumed run passed its checks when it started
    done = again.execute()
    assert done.status is Status.DONE and done.folder == tmp_path / "run"
    assert done.result.steps == full.result.steps == 100
    assert done.result.errors == full.result.errors
    assert not cut.checkpoint.exists() and not (done.folder / "checkpoint").exists()
