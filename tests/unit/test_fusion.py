"""The fused-loop generator on its own: terms defined where they cannot be imported by name
still run (compiled per process, not cached), and the generated loop is specialised per
dimension."""

import numba
import numpy as np
import pytest

from sphframe.compile.fusion import PairTerm, PairTermError
from sphframe.data.neighbours import NeighbourList
from sphframe.ops.run import PAIRS, run_terms
from sphframe_plugins.kernels.cubic_spline import CubicSpline


def _all_pairs(x, radius):
    n = x.shape[0]
    d = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
    rows = [np.flatnonzero(d[i] <= radius) for i in range(n)]
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    return NeighbourList(
        offsets=offsets,
        indices=np.concatenate(rows).astype(np.int64),
        radius=radius,
        period=np.zeros(x.shape[1]),
    )


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_a_term_defined_in_a_function_runs_uncached(dim):
    @numba.njit
    def count_pair(W):  # local: not importable by name, so the loop is compiled per process
        return 1.0 if W > 0.0 else 0.0

    rng = np.random.default_rng(dim)
    x = rng.uniform(0, 1, (40, dim))
    h = 0.3
    ck = CubicSpline().compiled(h, dim)
    nl = _all_pairs(x, ck.radius)
    out = run_terms(
        ck, nl, {"x": x}, [PairTerm(count_pair, into=("n",), include_self=True)], out={"n": 1}
    )["n"]
    d = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
    assert np.array_equal(out, (d < ck.radius).sum(1).astype(float))


def test_a_pair_function_that_asks_for_an_unknown_name_is_refused():
    @numba.njit
    def bad_pair(W, nonsense):
        return W

    x = np.zeros((3, 2))
    x[:, 0] = [0.0, 0.1, 0.2]
    ck = CubicSpline().compiled(0.1, 2)
    with pytest.raises(PairTermError, match="asks for 'nonsense'"):
        run_terms(
            ck, _all_pairs(x, ck.radius), {"x": x}, [PairTerm(bad_pair, into=("n",))], out={"n": 1}
        )


@pytest.mark.parametrize("include_self", [False, True])
def test_a_per_pair_term_stores_each_pair_at_its_slot(include_self):
    """``PairTerm(per_pair=True)``: the value of the pair (i, indices[kk]) lands at kk, in the
    same pass as a summing term; skipped slots keep their value."""

    @numba.njit
    def distance_pair(r):
        return r + 1.0

    rng = np.random.default_rng(5)
    x = rng.uniform(0, 1, (30, 2))
    ck = CubicSpline().compiled(0.2, 2)
    nl = _all_pairs(x, ck.radius)
    out = run_terms(
        ck,
        nl,
        {"x": x},
        [
            PairTerm(distance_pair, into=("d",), per_pair=True, include_self=include_self),
            PairTerm(distance_pair, into=("s",)),
        ],
        out={"d": PAIRS, "s": 1},
    )
    rows = np.repeat(np.arange(30), np.diff(nl.offsets))
    r = np.sqrt(((x[rows] - x[nl.indices]) ** 2).sum(-1))
    inside = r < ck.radius
    skipped = ~inside | ((rows == nl.indices) & (not include_self))
    np.testing.assert_allclose(out["d"], np.where(skipped, 0.0, r + 1.0), rtol=1e-14)
    own = rows != nl.indices
    sums = np.bincount(rows[inside & own], (r + 1.0)[inside & own], minlength=30)
    np.testing.assert_allclose(out["s"], sums, rtol=1e-13)


def test_a_per_pair_term_is_refused_what_it_cannot_do():
    @numba.njit
    def one_pair(r):
        return 1.0

    with pytest.raises(ValueError, match="per-pair term stores scalars"):
        PairTerm(one_pair, into=("d",), per_pair=True, assign=True)
    x = np.random.default_rng(1).uniform(0, 1, (10, 2))
    ck = CubicSpline().compiled(0.3, 2)
    nl = _all_pairs(x, ck.radius)
    # an output of one entry per particle, not per pair: refused before the loop writes past it
    with pytest.raises(PairTermError, match="one entry per listed pair"):
        run_terms(ck, nl, {"x": x}, [PairTerm(one_pair, into=("d",), per_pair=True)], out={"d": 1})


def test_pair_loops_go_parallel_by_rows_and_pairs():
    """Serial below half SERIAL_BELOW rows (small scenes stay serial on a loaded machine) or
    below SERIAL_BELOW rows' worth of pairs; the 12k dam break's wall loop (2,406 rows, 45,089
    pairs) goes parallel. A per-particle pass counts a pair a row: the 10k dam break's stay
    serial, the 100k's go parallel."""
    from sphframe.compile import jit

    assert jit.runs_serial(1250, 1250 * 30)  # the README's dam break
    assert not jit.runs_serial(2406, 2406 * 19)
    assert jit.runs_serial(5000, 5000 * 2)  # many rows, few pairs
    assert not jit.runs_serial(9800, 9800 * 29)
    assert jit.runs_serial(10_104) and not jit.runs_serial(100_000)


def test_importing_the_fusion_package_does_not_import_numba():
    # plugins import PairTerm at discovery, which must not load numba
    import subprocess
    import sys

    code = "import sys, sphframe.compile.fusion; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
