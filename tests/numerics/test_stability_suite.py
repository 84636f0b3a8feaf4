"""The stiff-and-extreme suite of ``sphframe check stability``, one test per case: each
outcome is asserted (what it must be is in each case's ``expected`` and in
:mod:`sphframe.testing.stability`)."""

from __future__ import annotations

import contextlib
import io

import pytest

from sphframe.testing.stability import cases, run_case

CASES = cases()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_stability_case(case):
    out = run_case(case)
    assert "uncaught" not in out.text, out.text
    assert out.passed, f"{case.name}: expected {case.expected}; got {out.text}"


def test_the_suite_covers_every_kernel_and_the_listed_cases():
    from sphframe import registry

    names = {c.name for c in CASES}
    for k in registry.available("kernels"):
        assert f"dam_break[{k}]" in names
        assert {f"diffusion[{k}-{f}x]" for f in ("0.5", "0.9", "1.1", "2")} <= names
    assert {
        "implicit[backward_euler]",
        "implicit[crank_nicolson]",
        "lucy_default_dt",
        "poiseuille_Re0.01",
        "stiff_eos",
        "coincident",
        "ballistic",
        "fast_particle",
        "disordered",
        "h_small",
        "h_large",
    } <= names


def test_a_failing_case_is_reported_not_raised():
    from sphframe.testing.stability import Case

    def boom():
        raise ZeroDivisionError("x")

    out = run_case(Case("boom", "", boom))
    assert not out.passed and out.text == "uncaught ZeroDivisionError: x"


def test_check_stability_prints_the_table():
    from sphframe.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["check", "stability", "--only", "ballistic"])
    text = buf.getvalue()
    assert rc == 0
    for col in ("case", "expected", "outcome", "result"):
        assert col in text
    assert "ballistic" in text and "pass" in text and "1 cases, all as expected" in text


def test_check_stability_refuses_a_selection_that_matches_no_case(capsys):
    # a CI gate built on `--only` must not pass by running nothing
    from sphframe.cli import main

    assert main(["check", "stability", "--only", "no_such_case"]) == 2
    err = capsys.readouterr().err
    assert "no_such_case" in err and "ballistic" in err  # names the known cases
    assert "Traceback" not in err
