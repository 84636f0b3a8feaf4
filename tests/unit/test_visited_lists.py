"""The lists the fused loops visit (:mod:`sphframe.compile.fusion.visited`): each keeps what
its loop would have visited of the neighbour list, so the loop's sums are the same."""

import numpy as np
import pytest

from sphframe.compile.fusion.chunks import half_chunks
from sphframe.compile.fusion.visited import half_rows, sorted_half_rows
from sphframe.solver.simulation import Simulation


def test_the_wall_loop_over_its_free_neighbours_sums_what_it_did_over_the_whole_list():
    """The dam break's wall loop (terms of free neighbours only) visits a list of those only:
    its sums are those of the loop over the whole list, bit for bit (same neighbours, same
    order)."""
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 14, "T_end": 0.3}})
    st = sim.setup()
    for _ in range(20):
        sim.step()
    loop = next(lp for lp in sim.fused_loops if lp._free_only)
    p = st.particles
    out = []
    for whole in (True, False):
        args = loop.arguments(st, serial=True)
        if whole:
            args[5], args[6] = st.nl.offsets, st.nl.indices
        else:
            assert args[6].size < st.nl.indices.size
        before = {name: p.fields[name].copy() for name in loop.layout.writable}
        loop._loop.serial(*args)
        out.append({name: p.fields[name].copy() for name in before})
        for name, arr in before.items():
            p.fields[name][...] = arr
    for name, a in out[0].items():
        np.testing.assert_array_equal(a, out[1][name], err_msg=name)


def _symmetric_list(n, rng):
    """A symmetric CSR list of n points on a line (i itself in each row), each row in a
    shuffled order."""
    x = np.sort(rng.uniform(0, 1, n))
    d = np.abs(x[:, None] - x[None, :])
    rows = [rng.permutation(np.flatnonzero(d[i] <= 12.0 / n)) for i in range(n)]
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    return offsets, np.concatenate(rows).astype(np.int64)


@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("skip_self", [True, False])
def test_the_visited_list_keeps_what_the_half_loop_visits_in_ascending_order(parallel, skip_self):
    """:func:`sorted_half_rows` keeps of each free row exactly what :func:`half_rows` keeps (and
    nothing of the others), its free neighbours in ascending order; on a list that is not
    symmetric it says so, and the loop then takes :func:`half_rows`."""
    rng = np.random.default_rng(5)
    n, f0, f1 = 3000, 200, 2700
    offsets, indices = _symmetric_list(n, rng)
    chunks = half_chunks.serial(offsets, indices, f0, f1, 100)
    chunks = np.unique(np.concatenate([chunks, [f0 + 150, f0 + 160]]))  # a short one too
    fn = sorted_half_rows.parallel if parallel else sorted_half_rows.serial
    o2, i2, ok = fn(offsets, indices, chunks, skip_self, 3 if parallel else 1)
    o1, i1 = half_rows.serial(offsets, indices, chunks, skip_self)
    assert ok
    np.testing.assert_array_equal(o1, o2)
    for i in range(n):
        got, want = i2[o2[i] : o2[i + 1]], i1[o1[i] : o1[i + 1]]
        np.testing.assert_array_equal(np.sort(got), np.sort(want))
        inner = got[(got >= f0) & (got < f1)]
        assert np.all(np.diff(inner) > 0), i
        if not f0 <= i < f1:
            assert got.size == 0
    # drop one entry: row 1000 lists 1001, row 1001 no longer lists 1000
    r = 1001
    row = indices[offsets[r] : offsets[r + 1]]
    keep = np.ones(indices.size, bool)
    keep[offsets[r] + int(np.flatnonzero(row == 1000)[0])] = False
    bad_off = offsets.copy()
    bad_off[r + 1 :] -= 1
    assert not fn(bad_off, indices[keep], chunks, skip_self, 3 if parallel else 1)[2]


def test_the_lists_are_derived_with_each_build_not_in_the_first_rate_evaluation():
    """A build derives what each loop visits of its new list (``FusedLoop.prepare``), so that
    the work is timed with the build: the rate evaluation after it reuses the lists, and a
    loop prepared again for the same list and threads keeps them."""
    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 14, "T_end": 0.3}})
    st = sim.setup()
    sim.step()
    half = next(lp for lp in sim.fused_loops if lp.layout.half)
    walls = next(lp for lp in sim.fused_loops if lp._free_only)
    builds = st.neighbour_builds
    sim._build_neighbours()
    assert st.neighbour_builds == builds + 1
    assert half._chunks is not None and half._chunks[0][0] is st.nl
    assert walls._free_list is not None and walls._free_list[0][0] is st.nl
    derived, free = half._chunks, walls._free_list
    sim.compute_rates()
    half.prepare(st)
    walls.prepare(st)
    assert half._chunks is derived and walls._free_list is free
