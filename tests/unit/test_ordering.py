"""Spatial re-sorting of the moving particles (issue 10's locality lever): the column-sweep
order, the permutation of every field with the ids, and that a re-sorted run is the same run
particle by particle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphframe import Simulation
from sphframe.data.particles import ParticleSet
from sphframe.solver.ordering import SpatialSorter, sweep_axes, sweep_keys


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dim=st.integers(1, 3), n=st.integers(2, 300))
def test_the_order_sorts_the_keys_and_is_a_permutation(seed, dim, n):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 3.0, (n, dim))
    s = SpatialSorter(0.1)
    order = s.order(x)
    if order is None:  # already sorted
        keys = sweep_keys(x, 0.1, s.axes)
    else:
        assert np.array_equal(np.sort(order), np.arange(n))
        keys = sweep_keys(x[order], 0.1, s.axes)
    assert np.all(np.diff(keys) >= 0)
    assert s.order(x if order is None else x[order]) is None  # sorted stays put


def test_columns_run_along_the_longest_axis_and_a_near_tie_keeps_its_choice():
    assert sweep_axes(np.array([1.0, 3.0])) == (1, 0)
    assert sweep_axes(np.array([2.0, 1.0, 3.0])) == (2, 0, 1)
    # the previous sweep is kept while its first axis is at least 0.9 of the longest
    assert sweep_axes(np.array([1.0, 1.05]), previous=(0, 1)) == (0, 1)
    assert sweep_axes(np.array([1.0, 1.5]), previous=(0, 1)) == (1, 0)


def test_a_lattice_built_column_by_column_is_already_in_order():
    """(as the scenes build their blocks: the long axis outer, the short one inner), also off
    the origin and at spacings that do not divide evenly in binary"""
    for dx, off in ((0.1, 0.0), (0.003, 0.0015), (1 / 3, 7.0)):
        A, B = np.meshgrid(off + np.arange(40) * dx, off + np.arange(20) * dx, indexing="ij")
        x = np.column_stack([A.ravel(), B.ravel()])
        assert SpatialSorter(dx).order(x) is None
        B2, A2 = np.meshgrid(off + np.arange(20) * dx, off + np.arange(40) * dx, indexing="ij")
        across = np.column_stack([A2.ravel(), B2.ravel()])  # the short axis outer
        order = SpatialSorter(dx).order(across)
        np.testing.assert_array_equal(across[order], x)


def test_non_finite_positions_are_left_to_the_guard():
    x = np.array([[0.0, 1.0], [np.nan, 0.0], [0.5, 0.5]])
    assert SpatialSorter(0.1).order(x) is None


def test_permute_moves_every_field_and_the_ids_within_the_rows():
    p = ParticleSet(
        dim=2,
        fields={"x": np.arange(12.0).reshape(6, 2), "rho": np.arange(6.0)},
        groups={"fluid": slice(0, 4), "wall": slice(4, 6)},
    )
    x_arr = p["x"]
    assert not p.reordered and list(p.ids) == list(range(6))
    p.permute(slice(0, 4), np.array([2, 0, 3, 1]))
    assert p["x"] is x_arr  # in place: plugins may hold the arrays
    assert list(p["rho"]) == [2.0, 0.0, 3.0, 1.0, 4.0, 5.0]
    assert list(p.ids) == [2, 0, 3, 1, 4, 5]
    np.testing.assert_array_equal(p["x"][p.ids.argsort()], np.arange(12.0).reshape(6, 2))


def _dam(reorder: int, steps: int):
    sim = Simulation.from_config(
        {"scene": {"kind": "dam_break", "n": 12}, "neighbour_search": {"reorder": reorder}}
    )
    sim.setup()
    for _ in range(steps):
        sim.step()
    return sim


def test_a_re_sorted_run_is_the_same_run_particle_by_particle():
    """Sorting changes only the order in which pair sums are added up: after 400 steps (about
    40 rebuilds, a sort at each) every particle, found by its id, is where the unsorted run
    has it to round-off (1e-9 of the column width)."""
    plain, sorted_ = _dam(0, 400), _dam(1, 400)
    assert sorted_._sorter.sorts > 5 and not plain.state.particles.reordered
    p, q = plain.state.particles, sorted_.state.particles
    back = np.argsort(q.ids)  # row of each id in the sorted run
    assert not np.array_equal(q.ids, np.arange(q.n))
    for name in ("x", "v", "rho"):
        scale = np.abs(p[name]).max()
        np.testing.assert_allclose(q[name][back], p[name], rtol=0, atol=1e-9 * scale, err_msg=name)
    assert sorted_.result().errors["front_rms"] == pytest.approx(
        plain.result().errors["front_rms"], rel=1e-9
    )


def test_the_hydrostatic_drift_follows_the_particles_through_a_sort():
    sim = Simulation.from_config(
        {
            "scene": {"kind": "hydrostatic", "n": 10, "t_end": 0.05},
            "neighbour_search": {"reorder": 1},
        }
    )
    st_ = sim.setup()
    rec = sim.recorder
    rng = np.random.default_rng(3)
    f = st_.free
    order = rng.permutation(f.stop - f.start)
    before = rec.drift(st_).copy()
    st_.reorder(order)
    np.testing.assert_array_equal(rec.drift(st_), before[order])
