"""The cell list's one-pass build (a padded table sized by the previous build) gives the list
of the two-pass build, entry for entry, including when a row outgrows the table."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sphframe_plugins.neighbour_search.cell_list import CellList


def _same(a, b):
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.indices, b.indices)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.integers(1, 3),
    n=st.integers(2, 6000),
    periodic=st.booleans(),
)
def test_one_pass_equals_two_passes(seed, dim, n, periodic):
    rng = np.random.default_rng(seed)
    L = 1.0
    x = rng.uniform(0.0, L, (n, dim))
    r = 2.5 * L / n ** (1.0 / dim)
    per = np.full(dim, L if periodic and L >= 2 * r else 0.0)
    first = CellList()
    two = first.build(x, r, per)  # no capacity yet: count, then fill
    assert first._row_cap > 0
    one = first.build(x, r, per)
    _same(one, two)
    # positions moved: rows grow past the table, and the build falls back to a second pass
    tight = CellList()
    tight._row_cap = 1
    _same(tight.build(x, r, per), two)


def test_the_table_is_not_used_past_its_memory_cap(monkeypatch):
    import sphframe_plugins.neighbour_search.cell_list as cl

    monkeypatch.setattr(cl, "TABLE_MAX", 100)
    s = CellList()
    x = np.random.default_rng(0).uniform(0, 1, (500, 2))
    s.build(x, 0.1)
    assert s._row_cap == 0
