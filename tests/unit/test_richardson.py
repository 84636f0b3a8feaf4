"""Richardson extrapolation and the GCI: the arithmetic on sequences of known order, and the
flags on sequences outside the asymptotic range.

The scene checks (diffusion, Taylor–Green, where the truth is known) are in
tests/numerics/test_richardson_scenes.py.
"""

from __future__ import annotations

import math

import pytest

from sphframe.errors import ConfigError
from sphframe.study.records import StudyTable
from sphframe.study.richardson import (
    SAFETY_FACTOR,
    estimates,
    observed_order,
    richardson,
    spacing,
)


def test_constant_ratio_second_order_is_exact():
    # f(h) = 1 + 0.5 h^2 at h = 0.1, 0.05, 0.025: p = 2, f_ext = 1, in any input order
    h = [0.05, 0.1, 0.025]
    f = [1 + 0.5 * x**2 for x in h]
    est = richardson(h, f, quantity="q")
    assert est.h == (0.025, 0.05, 0.1)
    assert est.convergence == "monotone"
    assert est.ratio == pytest.approx(0.25, rel=1e-12)  # eps21 / eps32 = r^-p
    assert est.order == pytest.approx(2.0, rel=1e-12)
    assert est.extrapolated == pytest.approx(1.0, abs=1e-14)
    f1, f2 = 1 + 0.5 * 0.025**2, 1 + 0.5 * 0.05**2
    assert est.error == pytest.approx(f1 - 1.0, rel=1e-10)  # the true error of the finest
    # Roache: GCI = Fs |(f2 - f1)/f1| / (r^p - 1), Fs = 1.25 for three grids
    assert SAFETY_FACTOR == 1.25
    assert est.gci == pytest.approx(1.25 * abs((f2 - f1) / f1) / (2**2 - 1), rel=1e-12)
    assert est.gci_abs == pytest.approx(1.25 * est.error, rel=1e-12)
    assert est.asymptotic and est.flag == ""


def test_varying_ratio_order_by_iteration():
    # f(h) = 2 - 3 h^1.5 at ratios 5/3 and 2: Celik's fixed point recovers p = 1.5 exactly
    h = [0.03, 0.05, 0.1]
    f = [2 - 3 * x**1.5 for x in h]
    est = richardson(h, f)
    assert est.order == pytest.approx(1.5, rel=1e-10)
    assert est.extrapolated == pytest.approx(2.0, rel=1e-12)
    assert est.error == pytest.approx(3 * 0.03**1.5, rel=1e-9)


def test_observed_order_of_a_constant_ratio_is_the_log_ratio():
    # eps32 / eps21 = 8 at r = 2: p = 3
    assert observed_order(2.0, 2.0, 1.0, 8.0) == pytest.approx(3.0, rel=1e-15)


def test_an_oscillatory_sequence_is_flagged():
    est = richardson([0.1, 0.05, 0.025], [1.10, 0.97, 1.01])
    assert est.convergence == "oscillatory"
    assert est.ratio < 0
    assert not est.asymptotic and est.flag.startswith("oscillatory")


def test_a_divergent_sequence_is_flagged_and_not_extrapolated():
    # the finest two differ more than the coarser two
    est = richardson([0.1, 0.05, 0.025], [1.00, 1.01, 1.05])
    assert est.convergence == "divergent"
    assert est.order < 0
    assert not est.asymptotic and est.flag.startswith("divergent")
    assert math.isnan(est.extrapolated) and math.isnan(est.gci)


def test_an_unsettled_order_over_four_resolutions_is_flagged():
    # the finest three: second order; the coarser three: a different order
    h = [0.0125, 0.025, 0.05, 0.1]
    f = [1 + x**2 for x in h[:3]] + [1 + 0.05**2 + 1e-1]
    est = richardson(h, f)
    assert est.order == pytest.approx(2.0, rel=1e-9)
    assert est.orders[0] == est.order and est.orders[1] > 3
    assert not est.asymptotic and "not settled" in est.flag


def test_a_next_triple_of_negative_order_is_flagged():
    # the finest three look second order; the coarser three do not converge at all
    h = [0.0125, 0.025, 0.05, 0.1]
    f = [1 + x**2 for x in h[:3]] + [1 + 0.05**2 - 1e-3]
    est = richardson(h, f)
    assert est.orders[1] < 0 or math.isnan(est.orders[1])
    assert "not settled" in est.flag


def test_converged_and_degenerate_sequences():
    assert richardson([1, 2, 4], [3.0, 3.0, 3.0]).convergence == "converged"
    d = richardson([1, 2, 4], [3.0, 3.0, 3.5])
    assert d.convergence == "degenerate" and not d.asymptotic


def test_fewer_than_three_resolutions_is_an_error():
    with pytest.raises(ValueError, match="three or more distinct"):
        richardson([0.1, 0.05], [1.0, 1.1])


def test_spacing_of_a_swept_resolution():
    assert spacing("scene.n", "20") == 0.05
    assert spacing("scene.dx", "0.01") == 0.01


def _table(values, resolution="scene.n"):
    runs = [
        {
            "run": k,
            "settings": {"kernel.kind": kern, "scene.n": str(n)},
            "outcome": "ok",
            "errors": {"L2": v},
        }
        for k, (kern, n, v) in enumerate(values)
    ]
    return StudyTable("diffusion", ["kernel.kind", "scene.n"], runs, "L2", resolution=resolution)


def test_estimates_per_family():
    vals = [("a", n, 0.5 / n**2) for n in (10, 20, 40)] + [("b", 10, 0.1), ("b", 20, 0.05)]
    found = estimates(_table(vals), "L2")
    a = found["a"]
    assert not isinstance(a, str)
    assert a.order == pytest.approx(2.0) and a.extrapolated == pytest.approx(0.0, abs=1e-15)
    assert a.labels == ("40", "20", "10")
    assert isinstance(found["b"], str) and "three resolutions" in found["b"]


def test_estimate_names_an_unknown_quantity_and_refuses_a_study_without_resolution():
    vals = [("a", n, 0.5 / n**2) for n in (10, 20, 40)]
    assert estimates(_table(vals), "Linf")["a"].startswith("no run reports Linf; they report L2")
    with pytest.raises(ConfigError, match="--estimate L2: needs a swept resolution"):
        estimates(_table(vals, resolution=None), "L2")
