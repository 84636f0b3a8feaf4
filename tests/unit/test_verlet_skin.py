"""The Verlet-skin rebuild test (sphframe.ops.displacement): the shifted bound is a bound on
every pair's relative displacement, a common drift does not use up the skin, and the lists a
run steps with hold every pair within the support radius."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphframe import Simulation
from sphframe.ops.displacement import max_displacement2, max_relative_displacement2


def _wrap(d, period):
    per = np.asarray(period, dtype=float)
    out = d.copy()
    for k, p in enumerate(per):
        if p > 0:
            out[:, k] -= p * np.round(out[:, k] / p)
    return out


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.integers(1, 3),
    n=st.integers(1, 200),
    drift=st.floats(-5.0, 5.0),
)
def test_the_shifted_bound_holds_every_pair_and_ignores_a_common_drift(seed, dim, n, drift):
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(0.0, 1.0, (n, dim))
    d = rng.normal(0.0, 0.01, (n, dim))
    period = np.zeros(3)
    b = max_relative_displacement2(x0 + d, x0, period)
    # the exact value: the largest distance from the centre of the displacements' box
    c = 0.5 * (d.min(axis=0) + d.max(axis=0))
    exact = min(((d - c) ** 2).sum(axis=1).max(), (d**2).sum(axis=1).max())
    assert b == pytest.approx(exact, rel=1e-12, abs=1e-300)
    # a bound on every pair: |dx_i - dx_j| <= 2 sqrt(b)
    rel = np.sqrt(((d[:, None, :] - d[None, :, :]) ** 2).sum(axis=2)).max()
    assert rel <= 2.0 * np.sqrt(b) * (1 + 1e-12)
    # never looser than the textbook bound, and blind to a uniform translation
    assert b <= max_displacement2(x0 + d, x0, period) * (1 + 1e-12)
    shifted = max_relative_displacement2(x0 + d + drift, x0, period)
    assert shifted <= ((d - c) ** 2).sum(axis=1).max() * (1 + 1e-6) + 1e-12


def test_displacements_across_a_periodic_seam_are_minimum_images():
    x0 = np.array([[0.99, 0.5], [0.5, 0.5]])
    x = np.array([[0.01, 0.5], [0.52, 0.5]])  # both moved +0.02 (the first across the seam)
    seam = np.array([1.0, 0.0, 0.0])
    assert max_relative_displacement2(x, x0, seam) == pytest.approx(0.0, abs=1e-24)
    assert max_relative_displacement2(x, x0, np.zeros(3)) > 0.1


def _missing_pairs(st_) -> int:
    """Pairs within the support radius that the current list does not hold."""
    x = st_.particles["x"]
    n = x.shape[0]
    d = _wrap((x[:, None, :] - x[None, :, :]).reshape(-1, x.shape[1]), st_.period)
    r2 = (d**2).sum(axis=1).reshape(n, n)
    want = r2 < st_.radius**2
    np.fill_diagonal(want, False)
    have = np.zeros((n, n), dtype=bool)
    nl = st_.nl
    for i in range(n):
        have[i, nl.indices[nl.offsets[i] : nl.offsets[i + 1]]] = True
    return int((want & ~have).sum())


@pytest.mark.parametrize(
    "scene", [{"kind": "dam_break", "n": 8, "T_end": 50.0}, {"kind": "taylor_green", "n": 12}]
)
def test_every_pair_within_the_support_is_listed_at_every_step(scene):
    sim = Simulation.from_config({"scene": scene, "neighbour_search": {"skin": 0.3}})
    st_ = sim.setup()
    compute_rates, checked = st_.compute_rates, []

    def compute_and_check():  # the list as the rates use it, whatever the integrator
        compute_rates()
        assert _missing_pairs(st_) == 0, f"step {st_.step}"
        checked.append(st_.neighbour_builds)

    st_.compute_rates = compute_and_check  # what the integrators call
    for _ in range(120):
        sim.step()
    assert len(checked) >= 120
    assert checked[-1] < len(checked) / 2  # the skin is used: not a rebuild every evaluation


def test_the_written_out_2d_bound_is_the_general_one_bit_for_bit():
    """The open 2D rows of :func:`max_relative_displacement2` are written out; the same
    points with a zero third coordinate take the general loop, and give the same bits."""
    rng = np.random.default_rng(8)
    x0 = rng.uniform(0, 1, (5000, 2))
    x = x0 + rng.normal(0, 1e-3, x0.shape) + np.array([0.02, -0.01])
    pad = np.zeros((5000, 1))
    flat = max_relative_displacement2(x, x0, np.zeros(2))
    general = max_relative_displacement2(np.hstack([x, pad]), np.hstack([x0, pad]), np.zeros(3))
    assert flat == general
