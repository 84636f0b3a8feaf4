"""Richardson estimates where the truth is known: diffusion and the Taylor–Green vortex.

Each quantity's true error at the finest resolution is known: an error norm against the
analytic solution has the true value 0 (its true error is the norm itself), and the
Taylor–Green decay rate has the analytic rate b = -8 pi^2 nu / L^2. The criterion (issue 20):
the estimated error of the finest run is within a factor of 2 of its true error, or the
estimate is flagged as outside the asymptotic range. The factor 2 is the issue's: an error
estimate that is right to within 2 is what a GCI band with Fs = 1.25 to 3 claims.

Four resolutions each (the docs studies' Taylor–Green sweep; diffusion's with n = 30 added),
so that the second triple checks the first; with three, nothing can tell a sequence outside
the asymptotic range (see sphframe.study.richardson). The runs are those of docs/studies.md,
shortened there the same way.
"""

from __future__ import annotations

import pytest

from sphframe.config.pipeline import resolve_config
from sphframe.solver.simulation import Simulation
from sphframe.study.errors import with_end_aliases
from sphframe.study.richardson import richardson

CASES = {
    "diffusion": (["scene.t_end=0.1", "scene.steady_tol=0"], [10, 20, 30, 40]),
    "taylor_green": (["scene.t_end=0.25"], [16, 24, 32, 48]),
}


@pytest.fixture(scope="module")
def runs():
    out = {}
    for scene, (sets, ns) in CASES.items():
        res = {}
        for n in ns:
            sim = Simulation.from_config(resolve_config(scene, [*sets, f"scene.n={n}"]))
            r = sim.run()
            res[n] = with_end_aliases(r.errors, r.t)  # NAME@end, as a study records them
            if scene == "taylor_green":
                from sphframe.reference import taylor_green as ref

                res["b"] = ref.decay_rate(sim.scene.L, sim.scene.nu)
        out[scene] = res
    return out


def _estimate(runs, scene, quantity):
    ns = CASES[scene][1]
    return richardson([1.0 / n for n in ns], [runs[scene][n][quantity] for n in ns], quantity)


def _true_error(runs, scene, quantity):
    finest = runs[scene][CASES[scene][1][-1]][quantity]
    truth = runs[scene]["b"] if quantity == "decay_rate" else 0.0
    return abs(finest - truth)


QUANTITIES = [
    ("diffusion", "L2@end"),
    ("diffusion", "Linf@end"),
    ("diffusion", "L2@t=0.01"),
    ("taylor_green", "decay_rate"),
    ("taylor_green", "L1"),
    ("taylor_green", "amplitude_error"),
    ("taylor_green", "L1@t=0.1"),
]


@pytest.mark.parametrize(("scene", "quantity"), QUANTITIES)
def test_estimate_within_two_of_the_true_error_or_flagged(runs, scene, quantity):
    est = _estimate(runs, scene, quantity)
    true = _true_error(runs, scene, quantity)
    assert est.checked, "four resolutions: the asymptotic range is checked"
    if est.asymptotic:
        assert 0.5 <= est.error / true <= 2.0, (
            f"{scene} {quantity}: estimated {est.error:.3g}, true {true:.3g}, not flagged "
            f"(order {est.order:.3g}, orders {est.orders})"
        )
    else:
        assert est.flag


def test_diffusion_is_in_the_asymptotic_range(runs):
    """The diffusion errors converge regularly from n = 10: the estimates are not flagged,
    so the check above compares them with the truth (it could not pass by a flag)."""
    for q in ("L2@end", "Linf@end"):
        est = _estimate(runs, "diffusion", q)
        assert est.asymptotic, est.flag
        assert est.convergence == "monotone" and est.order > 1.0


def test_taylor_green_decay_rate_is_flagged_unsettled(runs):
    """From 16 to 48 particles per side the decay rate's observed order swings (about 2.7
    from the finest three, below zero from the coarsest three): flagged, not trusted."""
    est = _estimate(runs, "taylor_green", "decay_rate")
    assert "not settled" in est.flag
