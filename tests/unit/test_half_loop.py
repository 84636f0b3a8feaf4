"""The half loop (each pair of free particles visited once, :mod:`sphframe.compile.fusion`)
against the full loop on the same state, and every mirror that sphframe's plugins declare
against the exchanged call of the same pair function."""

import numpy as np
import pytest

from sphframe.compile.fusion.binding import Arg
from sphframe.compile.fusion.chunks import half_chunks
from sphframe.compile.fusion.codegen import SWAPPED, other_end
from sphframe.solver.simulation import Simulation

DAM = {"scene": {"kind": "dam_break", "n": 14, "T_end": 0.3}}
EQUATIONS = [
    {"kind": "continuity"},
    {"kind": "delta_sph"},
    {"kind": "tait"},
    {"kind": "momentum"},
    {"kind": "artificial_viscosity"},
]


def _with(equations):
    return {**DAM, "equations": equations}


CASES = {
    "dam break": DAM,
    "3D dam break": {"scene": {"kind": "dam_break", "dim": 3, "n": 6, "T_end": 0.3}},
    "modified pressure": _with(
        [*EQUATIONS[:3], {"kind": "momentum", "modified_pressure": True}, EQUATIONS[4]]
    ),
    "summation density": _with([{"kind": "summation_density"}, *EQUATIONS[2:]]),
    "Shepard density": _with([{"kind": "summation_density", "normalised": True}, *EQUATIONS[2:]]),
    "continuity form 1": _with([{"kind": "continuity", "form": 1}, *EQUATIONS[1:]]),
    "continuity form 2": _with([{"kind": "continuity", "form": 2}, *EQUATIONS[1:]]),
    "Taylor-Green (periodic)": {"scene": {"kind": "taylor_green", "n": 16}},
}


def _stepped(config, steps=30):
    sim = Simulation.from_config(config)
    sim.setup()
    for _ in range(steps):  # a moved state: the velocities and densities differ per pair
        sim.step()
    return sim


def _outputs(loop, st, half, monkeypatch):
    """The fields the loop writes, after one call from the same state, half or full."""
    monkeypatch.setenv("SPHFRAME_HALF_LOOP", "1" if half else "0")
    p = st.particles
    before = {name: p.fields[name].copy() for name in loop.layout.writable}
    loop(st)
    after = {name: p.fields[name].copy() for name in loop.layout.writable}
    for name, arr in before.items():
        p.fields[name][...] = arr
    return after, loop.last_half


@pytest.mark.parametrize("case", CASES)
def test_the_half_loop_sums_what_the_full_loop_sums(case, monkeypatch):
    sim = _stepped(CASES[case])
    st = sim.state
    halves = [loop for loop in sim.fused_loops if loop.layout.half]
    assert halves, "every case has a loop over the free particles"
    for loop in halves:
        full, was_half = _outputs(loop, st, False, monkeypatch)
        assert not was_half
        half, was_half = _outputs(loop, st, True, monkeypatch)
        for name in full:
            a, b = full[name][st.free], half[name][st.free]
            scale = np.abs(a).max()
            # the same sums in another order, mirrored values in place of calls: roundoff
            assert np.abs(a - b).max() <= 1e-12 * scale, (loop.names, name)
        assert was_half


@pytest.mark.parametrize("case", ["dam break", "Taylor-Green (periodic)"])
@pytest.mark.parametrize("chunks", [3, 16, 64])
def test_pairs_further_apart_than_a_chunk_are_evaluated_from_both_ends(case, chunks):
    """Even chunks too small to hold the list's reach (as a parallel loop takes when the list
    gives too few): the pairs beyond a chunk's reach are evaluated from both rows, the others
    once, and the sums are the full loop's."""
    from sphframe.compile.fusion.chunks import even_chunks

    sim = _stepped(CASES[case])
    st = sim.state
    loop = next(lp for lp in sim.fused_loops if lp.layout.half)
    p = st.particles
    results = []
    for half in (False, True):
        args = loop.arguments(st, serial=True)
        k = loop.layout.signature().index("chunks")
        args[k] = even_chunks(st.free.start, st.free.stop, chunks)
        args[k + 1] = half
        # the list a half loop visits over these chunks, the whole list for the full loop
        args[5], args[6] = loop.visited(st.nl, args[k]) if half else (st.nl.offsets, st.nl.indices)
        before = {name: p.fields[name].copy() for name in loop.layout.writable}
        loop._loop.serial(*args)
        results.append({name: p.fields[name][st.free].copy() for name in before})
        for name, arr in before.items():
            p.fields[name][...] = arr
    for name, a in results[0].items():
        assert np.abs(a - results[1][name]).max() <= 1e-12 * np.abs(a).max(), name


def test_the_half_loop_changes_the_result_when_a_mirror_is_wrong(monkeypatch):
    """The comparison above can fail: declare the continuity term's mirror with the wrong
    sign, and the half loop's density rate is no longer the full loop's."""
    import dataclasses

    from sphframe_plugins.equations import continuity

    real = continuity.Continuity.pair_terms

    def wrong(self, state):
        return [dataclasses.replace(t, mirror=-t.mirror) for t in real(self, state)]

    monkeypatch.setattr(continuity.Continuity, "pair_terms", wrong)
    sim = _stepped(DAM, steps=5)
    loop = next(lp for lp in sim.fused_loops if lp.layout.half)
    full, _ = _outputs(loop, sim.state, False, monkeypatch)
    half, _ = _outputs(loop, sim.state, True, monkeypatch)
    a, b = full["drho"][sim.state.free], half["drho"][sim.state.free]
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()


def _random_arguments(bound, vector, rng):
    """Random values for every parameter name of a bound term's pair function, as the loop
    names them at both ends: pair quantities, i- and j-values, prepared values."""
    x = rng.normal(size=3)
    v_i, v_j = rng.normal(size=3), rng.normal(size=3)
    F = -abs(rng.normal())
    vals = {
        "i": 3,
        "j": 7,
        "xij": tuple(x),
        "xji": tuple(-x),
        "r2": float(x @ x),
        "r": float(np.sqrt(x @ x)),
        "W": abs(rng.normal()),
        "F": F,
        "gradW": tuple(F * x),
        "gradWji": tuple(-F * x),
        "vij": tuple(v_i - v_j),
        "vji": tuple(v_j - v_i),
        "vol_i": abs(rng.normal()) + 0.1,
        "vol_j": abs(rng.normal()) + 0.1,
        "h": 0.3,
        "eta2": 1e-4 * 0.09,
        "dim": 3,
        "j_free": True,
        "True": True,
    }
    for a, kind in bound.pair_args:
        if kind in (Arg.VALUE, Arg.PREPARED):
            for end in (a, other_end(a)):
                field = end[:-2]
                if field == "v":
                    vals[end] = tuple(v_i if end.endswith("_i") else v_j)
                elif vector.get(field):
                    vals[end] = tuple(rng.normal(size=3))
                else:
                    vals[end] = abs(rng.normal()) + 0.5
    w = bound.term.mirror_weight
    if w != "vol":
        vals.setdefault(f"{w}_i", abs(rng.normal()) + 0.5)
        vals.setdefault(f"{w}_j", abs(rng.normal()) + 0.5)
    return vals


def _call(bound, consts, vals, swapped):
    args = []
    for a, kind in bound.pair_args:
        if kind is Arg.CONST:
            args.append(consts[a])
        elif kind is Arg.CONTEXT:
            args.append(vals[SWAPPED.get(a, a) if swapped else a])
        else:
            args.append(vals[other_end(a) if swapped else a])
    out = bound.term.pair.py_func(*args)
    return np.atleast_1d(np.asarray(out, dtype=float))


@pytest.mark.parametrize("case", [c for c in CASES if "periodic" not in c])
def test_every_declared_mirror_is_the_exchanged_call(case):
    """c_ji = mirror (q_i / q_j) c_ij, checked against the pair function itself called with i
    and j exchanged, over random pair quantities: a wrong sign or weight fails."""
    sim = Simulation.from_config(CASES[case])
    st = sim.setup()
    rng = np.random.default_rng(7)
    checked = 0
    for loop in sim.fused_loops:
        for b in loop.bound:
            if b.term.mirror is None:
                continue
            consts = b.term.constants_for(st)
            vector = {**loop.layout.vector, "v": True}
            for _ in range(20):
                vals = _random_arguments(b, vector, rng)
                w = b.term.mirror_weight
                q = vals[f"{w}_i"] / vals[f"{w}_j"]
                direct = _call(b, consts, vals, swapped=False)
                exchanged = _call(b, consts, vals, swapped=True)
                signs = np.array(b.term.mirror_signs())
                np.testing.assert_allclose(exchanged, signs * q * direct, rtol=1e-12, atol=1e-14)
            checked += 1
    assert checked, "each case composes at least one mirrored term"


def test_delta_sph_split_sums_to_the_whole_pair():
    """The odd and even parts of delta-SPH's corrected term add up to the term itself."""
    from sphframe_plugins.equations._delta_sph_terms import delta_sph_pair, delta_sph_split_pair
    from sphframe_plugins.equations._eos_kernels import tait_excess_density

    rng = np.random.default_rng(11)
    for _ in range(50):
        x = tuple(rng.normal(size=3) * 0.01)
        r2 = float(np.dot(x, x))
        args = (x, r2, -abs(rng.normal()), 1e-8, 1e-4, 1000 + rng.normal(), 1000 + rng.normal())
        consts = (0.3, np.array([0.0, -9.81, 0.0]), 1000.0, 30.0, 7.0, tait_excess_density)
        whole = delta_sph_pair.py_func(*args, consts[0], True, *consts[1:])
        odd, even = delta_sph_split_pair.py_func(*args, *consts)
        np.testing.assert_allclose(odd + even, whole, rtol=1e-10, atol=1e-18)


@pytest.mark.parametrize("law", ["tait", "linear_eos"])
def test_delta_sph_parts_in_one_call_are_the_split_pair(law):
    """The pair that takes the law's odd and even parts in one call gives the split pair's two
    values (the even one more exactly: without the cancellation of the odd halves)."""
    from sphframe import registry
    from sphframe_plugins.equations._delta_sph_terms import (
        delta_sph_parts_pair,
        delta_sph_split_pair,
    )

    eos = registry.get("equations", law)()
    excess, k = eos.excess_density_function()
    parts, _ = eos.excess_density_parts_function()
    rng = np.random.default_rng(5)
    for _ in range(50):
        x = tuple(rng.normal(size=3) * 0.01)
        r2 = float(np.dot(x, x))
        args = (x, r2, -abs(rng.normal()), 1e-8, 1e-4, 1000 + rng.normal(), 1000 + rng.normal())
        consts = (0.3, np.array([0.0, -9.81, 0.0]), 1000.0, 30.0, k)
        want = delta_sph_split_pair.py_func(*args, *consts, excess)
        got = delta_sph_parts_pair.py_func(*args, *consts, parts)
        scale = abs(want[0]) + abs(want[1])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)


def test_chunks_keep_each_chunks_writes_within_the_next():
    """The chunk rule of the half loop's phases, on a list whose reach varies: the mutual
    neighbours of every row of chunk t lie below the end of chunk t + 1."""
    rng = np.random.default_rng(3)
    n = 2000
    rows = []
    for i in range(n):
        span = 300 if i % 97 == 0 else 20  # a few rows reach far ahead
        rows.append(np.unique(rng.integers(max(0, i - 20), min(n, i + span), 8)))
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    indices = np.concatenate(rows).astype(np.int64)
    b = half_chunks(offsets, indices, 0, n, 50)
    assert b[0] == 0 and b[-1] == n and np.all(np.diff(b) >= 1)
    for t in range(len(b) - 1):
        for i in range(b[t], b[t + 1]):
            js = indices[offsets[i] : offsets[i + 1]]
            js = js[js > i]
            if js.size:
                assert js.max() < b[min(t + 2, len(b) - 1)]
    assert len(b) - 1 >= 4, "a mostly local list gives several chunks"


def test_a_mirror_that_cannot_hold_is_refused_with_its_rule():
    """A sign other than +1 or -1, signs that do not match ``into``, a per-pair term with a
    mirror, and a weight that is no field: refused before anything is compiled."""
    import numba

    from sphframe.compile.fusion import PairTerm, PairTermError
    from sphframe.data.neighbours import NeighbourList
    from sphframe.ops.run import run_terms
    from sphframe_plugins.kernels.cubic_spline import CubicSpline

    @numba.njit
    def mass_pair(W, m_j):
        return m_j * W

    with pytest.raises(ValueError, match=r"`mirror` is \+1, -1, None"):
        PairTerm(mass_pair, into=("s",), mirror=2)
    with pytest.raises(ValueError, match="for each name in `into`"):
        PairTerm(mass_pair, into=("s", "t"), mirror=(1,))
    with pytest.raises(ValueError, match="per-pair term"):
        PairTerm(mass_pair, into=("s",), mirror=1, per_pair=True)
    x = np.array([[0.0, 0.0], [0.1, 0.0]])
    ck = CubicSpline().compiled(0.1, 2)
    nl = NeighbourList(
        offsets=np.array([0, 2, 4]),
        indices=np.array([0, 1, 0, 1]),
        radius=ck.radius,
        period=np.zeros(2),
    )
    term = PairTerm(mass_pair, into=("s",), include_self=True, mirror=1, mirror_weight="nope")
    with pytest.raises(PairTermError, match="mirrors by 'nope'"):
        run_terms(ck, nl, {"x": x, "m": np.ones(2)}, [term], out={"s": 1})
