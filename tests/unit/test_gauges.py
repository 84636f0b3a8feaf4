"""Gauges (issue 16, part B): config validation (exit 2 naming the gauge, nothing written), the
files a run writes, the error against a measured series, and resuming a run's series."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from sphframe.cli import main
from sphframe.config.gauges import Reference
from sphframe.config.pipeline import load_config
from sphframe.errors import ConfigError
from sphframe.interfaces.observer import Observer
from sphframe.session.session import RunSession, Status
from sphframe.solver.gauges import series_errors

SCENE = '[scene]\nkind = "hydrostatic"\nn = 8\nt_end = 0.02\n'
OUTPUT = "[output]\nsnapshots = 0\nvtk = false\n"


def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _gauge(**kw) -> str:
    lines = ["[[gauges]]"]
    for k, v in kw.items():
        if isinstance(v, str) and not v.startswith(("{", "[")):
            lines.append(f'{k} = "{v}"')
        else:
            lines.append(f"{k} = {v}")
    return "\n".join(lines) + "\n"


def _run(tmp_path: Path, *gauges: str, name: str = "run") -> tuple[int, str, Path]:
    cfg = tmp_path / f"{name}.toml"
    cfg.write_text(SCENE + OUTPUT + "".join(gauges))
    out = tmp_path / f"out_{name}"
    rc, _, err = _main(["run", str(cfg), "--out", str(out), "--quiet"])
    return rc, err, out


# ---- the error against a series ------------------------------------------------------------
def test_series_errors_are_exact_on_a_synthetic_series():
    """The simulation (a line, sampled at 0..3 s) interpolated onto the measured times inside
    its span (4 s is outside: left out), then RMS, RMS over the measured RMS, and maximum."""
    t_sim, v_sim = [0.0, 1.0, 2.0, 3.0], [0.0, 2.0, 4.0, 6.0]
    t_ref = np.array([0.5, 1.5, 2.5, 4.0])
    v_ref = np.array([1.1, 2.8, 5.3, 99.0])  # the line is 1, 3, 5 there: off by -0.1, 0.2, -0.3
    rms, rel, mx, n = series_errors(t_sim, v_sim, t_ref, v_ref)
    assert n == 3
    assert rms == pytest.approx(math.sqrt((0.01 + 0.04 + 0.09) / 3), rel=1e-14)
    assert rel == pytest.approx(rms / math.sqrt((1.1**2 + 2.8**2 + 5.3**2) / 3), rel=1e-14)
    assert mx == pytest.approx(0.3, rel=1e-14)
    assert all(math.isnan(e) for e in series_errors(t_sim, v_sim, [5.0, 6.0], [1.0, 1.0])[:3])
    # a probe that found no fluid (NaN) at a sample leaves that sample out
    rms2, *_ = series_errors([0, 1, 2, 3], [0.0, math.nan, 4.0, 6.0], [2.0, 3.0], [4.5, 6.0])
    assert rms2 == pytest.approx(math.sqrt(0.25 / 2), rel=1e-14)


@settings(max_examples=50, deadline=None)
@given(
    steps=hs.lists(hs.floats(1e-3, 1.0), min_size=2, max_size=30),
    values=hs.lists(hs.floats(-1e3, 1e3), min_size=31, max_size=31),
    where=hs.lists(hs.floats(0.0, 1.0), min_size=1, max_size=20),
    offset=hs.floats(-10.0, 10.0).filter(lambda c: abs(c) > 1e-6),
)
def test_series_errors_of_a_shifted_copy_are_the_shift(steps, values, where, offset):
    """A reference equal to the simulation (linearly interpolated, at any times within its
    span) plus a constant c has rms = max = |c| and rel_rms = |c| / RMS(reference)."""
    t = np.concatenate([[0.0], np.cumsum(steps)])
    v = np.asarray(values[: len(t)])
    tr = np.unique(np.asarray(where) * t[-1])
    vr = np.interp(tr, t, v) + offset
    rms, rel, mx, n = series_errors(t, v, tr, vr)
    assert n == len(tr)
    tol = 1e-9 * (abs(offset) + np.abs(v).max())
    assert abs(rms - abs(offset)) < tol and abs(mx - abs(offset)) < tol
    assert rel == pytest.approx(abs(offset) / np.sqrt(np.mean(vr * vr)), rel=1e-6)


def test_a_reference_series_is_read_in_its_units(tmp_path):
    f = tmp_path / "h.csv"
    f.write_text("# measured\ntime_ms,depth_cm\n\n0,10\n500,12.5\n1000,15\n")
    ref = Reference(file=str(f), time="time_ms", value="depth_cm", time_unit="ms", value_unit="cm")
    t, v = ref.series("length")
    np.testing.assert_allclose(t, [0.0, 0.5, 1.0], rtol=1e-15)
    np.testing.assert_allclose(v, [0.1, 0.125, 0.15], rtol=1e-15)
    # dimensionless, with the scales that make it SI
    ref = Reference(
        file=str(f),
        time="time_ms",
        value="depth_cm",
        time_unit="-",
        value_unit="-",
        time_scale=2.0,
        value_scale=0.5,
        value_offset=1.0,
    )
    t, v = ref.series("length")
    np.testing.assert_allclose(t, [0.0, 1000.0, 2000.0])
    np.testing.assert_allclose(v, [6.0, 7.25, 8.5])
    # a window, in seconds after the conversion
    window = ref.model_copy(update={"t_min": 500.0, "t_max": 1000.0})
    np.testing.assert_allclose(window.series("length")[0], [1000.0])


def test_the_gauges_page_shows_every_field():
    """docs/gauges.md has a row for every field of every gauge and of the reference."""
    from sphframe.config import gauges as G

    page = (Path(__file__).parents[2] / "docs" / "gauges.md").read_text()
    for cls in (G.ProbeGauge, G.HeightGauge, G.FrontGauge, G.ForceGauge, G.Reference):
        for name in cls.model_fields:
            assert f"| `{name}`" in page or f"`{name}`, " in page, (cls.__name__, name)


def test_a_run_reports_its_error_against_a_measured_series(tmp_path):
    """End to end: a run's front series, shifted by 3 mm and written in mm as a 'measured'
    series at the run's own sample times (where interpolation is exact), gives front.rms =
    front.max = 3 mm to round-off in the result table's errors and manifest.json, and a study
    picks it by name."""
    front = _gauge(kind="front", name="front", every=0.005)
    rc, err, out = _run(tmp_path, front, name="plain")
    assert rc == 0, err
    lines = (out / "gauges" / "front.csv").read_text().splitlines()
    assert lines[2] == "t,front"
    t, x = np.loadtxt(out / "gauges" / "front.csv", delimiter=",", skiprows=3, unpack=True)
    assert len(t) == 5 and t[0] == 0.0 and t[-1] == pytest.approx(0.02)  # 0, 5, 10, 15, 20 ms
    ref = tmp_path / "front_mm.csv"
    ref.write_text(
        "t,x\n"
        + "".join(
            f"{float(a)!r},{float((b + 0.003) * 1000)!r}\n" for a, b in zip(t, x, strict=True)
        )
    )
    with_ref = _gauge(
        kind="front",
        name="front",
        every=0.005,
        reference='{file = "front_mm.csv", time = "t", value = "x", value_unit = "mm"}',
    )
    rc, err, out = _run(tmp_path, with_ref, name="measured")
    assert rc == 0, err
    errors = json.loads((out / "manifest.json").read_text())["result"]["errors"]
    assert errors["front.rms"] == pytest.approx(0.003, rel=1e-9)
    assert errors["front.max"] == pytest.approx(0.003, rel=1e-9)
    assert errors["front.points"] == 5
    assert errors["front.rel_rms"] == pytest.approx(
        0.003 / np.sqrt(np.mean((x + 0.003) ** 2)), rel=1e-9
    )
    from sphframe.study.errors import pick

    assert pick(errors, "front.rms") == ("front.rms", errors["front.rms"])
    assert (out / "plots" / "gauge_front.png").is_file()


# ---- what a run writes -----------------------------------------------------------------------
def test_each_gauge_writes_its_series_and_figure(tmp_path):
    gauges = [
        _gauge(kind="probe", name="p_bottom", point="[0.5, 0.1]", every=0.01),
        _gauge(kind="probe", name="v_mid", point="[0.5, 0.5]", quantity="vy", every=0.01),
        _gauge(kind="probe", name="air", point="[0.5, 1.15]", every=0.01),
        _gauge(kind="height", name="h", position="[0.5]", every=0.01),
        _gauge(kind="force", name="f_bottom", part="bottom", component="y", every=0.01),
    ]
    rc, err, out = _run(tmp_path, *gauges)
    assert rc == 0, err
    manifest = json.loads((out / "manifest.json").read_text())
    names = ["p_bottom", "v_mid", "air", "h", "f_bottom"]
    assert manifest["gauges"] == [f"gauges/{n}.csv" for n in names]
    for n in names:
        assert f"plots/gauge_{n}.png" in manifest["plots"]
        assert (out / "plots" / f"gauge_{n}.png").stat().st_size > 0
    air = np.loadtxt(out / "gauges" / "air.csv", delimiter=",", skiprows=3)
    assert np.isnan(air[:, 1]).all()  # above the water: no fluid within the support
    p = np.loadtxt(out / "gauges" / "p_bottom.csv", delimiter=",", skiprows=3)
    assert np.all(p[:, 1] > 0)
    header = (out / "gauges" / "f_bottom.csv").read_text().splitlines()[0]
    assert header == "# gauge f_bottom: force, F_y [N/m], every 0.01 s"


class _CancelAt(Observer):
    def __init__(self, session: RunSession, step: int):
        self.session, self.step = session, step

    def on_step(self, sim):
        if sim.state.step == self.step:
            self.session.cancel()


def test_a_resumed_run_has_the_whole_series(tmp_path):
    """Stopped after 9 steps with checkpoints on and resumed, the run writes the same series
    as an uninterrupted one (the samples before the stop come from the checkpoint)."""
    from sphframe.io import checkpoint

    cfg = {
        "scene": {"kind": "hydrostatic", "n": 8, "t_end": 0.03},
        "output": {"snapshots": 0, "vtk": False, "plots": False, "checkpoint_every": "4 steps"},
        "gauges": [
            {"kind": "probe", "name": "p", "point": [0.5, 0.3], "every": 0.004},
            {"kind": "force", "name": "f", "part": "wall", "component": "y", "every": 0.002},
        ],
    }
    full = RunSession(cfg, folder=tmp_path / "full").execute()
    assert full.status is Status.DONE, full.reason
    session = RunSession(cfg, folder=tmp_path / "cut")
    stopped = session.execute([_CancelAt(session, 9)])
    assert stopped.status is Status.CANCELLED and stopped.checkpoint is not None
    # this process wrote it (a live pid): taken up as it is, not through Resume.find
    resume = checkpoint.Resume(stopped.checkpoint, checkpoint.load(stopped.checkpoint))
    resumed = RunSession(resume.config(), resume=resume).execute()
    assert resumed.status is Status.DONE, resumed.reason
    for name in ("p", "f"):
        a = (tmp_path / "full" / "gauges" / f"{name}.csv").read_text()
        b = (tmp_path / "cut" / "gauges" / f"{name}.csv").read_text()
        assert a == b
        assert len(a.splitlines()) > 8
    assert full.result.errors == resumed.result.errors


# ---- refused before the run: exit 2, the gauge named, nothing written --------------------------
BAD = {
    "unknown part": (
        _gauge(kind="force", name="f_lid", part="lid", every=0.01),
        ["f_lid", "'lid'", "'wall'", "'bottom'"],
    ),
    "point outside the domain": (
        _gauge(kind="probe", name="p_out", point="[1.5, 0.5]", every=0.01),
        ["p_out", "outside the domain"],
    ),
    "height line outside the domain": (
        _gauge(kind="height", name="h_out", position="[-0.2]", every=0.01),
        ["h_out", "outside the domain"],
    ),
    "point of the wrong dimension": (
        _gauge(kind="probe", name="p3", point="[0.5, 0.5, 0.1]", every=0.01),
        ["p3", "3 coordinates", "2D"],
    ),
    "velocity component the dimension lacks": (
        _gauge(kind="probe", name="w_mid", point="[0.5, 0.5]", quantity="vz", every=0.01),
        ["w_mid", "'vz' does not exist in 2D"],
    ),
    "missing CSV": (
        _gauge(
            kind="probe",
            name="p_ref",
            point="[0.5, 0.5]",
            every=0.01,
            reference='{file = "nope.csv", value_unit = "Pa"}',
        ),
        ["p_ref", "nope.csv", "does not exist"],
    ),
    "CSV without the column": (
        _gauge(
            kind="probe",
            name="p_col",
            point="[0.5, 0.5]",
            every=0.01,
            reference='{file = "ref.csv", value = "pressure", value_unit = "Pa"}',
        ),
        ["p_col", "no column 'pressure'", "'t', 'p'"],
    ),
    "CSV with text for a number": (
        _gauge(
            kind="probe",
            name="p_txt",
            point="[0.5, 0.5]",
            every=0.01,
            reference='{file = "bad.csv", value = "p", value_unit = "Pa"}',
        ),
        ["p_txt", "line 3", "no numbers"],
    ),
    "CSV with times out of order": (
        _gauge(
            kind="probe",
            name="p_ord",
            point="[0.5, 0.5]",
            every=0.01,
            reference='{file = "backwards.csv", value = "p", value_unit = "Pa"}',
        ),
        ["p_ord", "increase strictly"],
    ),
    "unit of another quantity": (
        _gauge(
            kind="probe",
            name="p_unit",
            point="[0.5, 0.5]",
            every=0.01,
            reference='{file = "ref.csv", value = "p", value_unit = "m"}',
        ),
        ["p_unit", "'m' is not a unit of pressure"],
    ),
    "duplicate names": (
        _gauge(kind="front", name="g1", every=0.01) + _gauge(kind="front", name="g1", every=0.02),
        ["gauges[1]", "g1", "unique"],
    ),
    "bad name": (
        _gauge(kind="front", name="g/1", every=0.01),
        ["gauges[0].name", "String should match pattern"],
    ),
}


@pytest.mark.parametrize("case", list(BAD), ids=[k.replace(" ", "_") for k in BAD])
def test_a_bad_gauge_is_refused_with_exit_2_naming_it(tmp_path, case):
    (tmp_path / "ref.csv").write_text("t,p\n0,1\n1,2\n")
    (tmp_path / "bad.csv").write_text("t,p\n0,1\n1,two\n")
    (tmp_path / "backwards.csv").write_text("t,p\n0,1\n2,2\n1,3\n")
    gauges, words = BAD[case]
    rc, err, out = _run(tmp_path, gauges)
    assert rc == 2, err
    for w in words:
        assert w in err, (w, err)
    assert "Traceback" not in err
    assert not out.exists()
    assert not any(p.name.startswith(".out_run") for p in tmp_path.iterdir())


def test_a_scene_without_a_fluid_has_no_gauges():
    with pytest.raises(ConfigError, match="gauges"):
        load_config({"scene": "diffusion", "gauges": [{"kind": "front", "name": "f", "every": 1}]})
    assert "gauges" in type(load_config({"scene": "dam_break"})).model_fields


def test_a_study_reruns_a_run_whose_reference_file_changed(tmp_path):
    """The study cache's key holds the reference file's contents: the same config with an
    edited measured series is another run (its errors change), an unchanged one the same."""
    from sphframe.study.cache import run_key

    f = tmp_path / "ref.csv"
    f.write_text("t,p\n0,1\n1,2\n")
    data = {
        "scene": {"kind": "hydrostatic", "n": 8},
        "gauges": [
            {
                "kind": "probe",
                "name": "p",
                "point": [0.5, 0.5],
                "every": 0.01,
                "reference": {"file": str(f), "value": "p", "value_unit": "Pa"},
            }
        ],
    }
    key = run_key(load_config(data), {})
    assert run_key(load_config(data), {}) == key
    f.write_text("t,p\n0,1\n1,3\n")
    assert run_key(load_config(data), {}) != key
