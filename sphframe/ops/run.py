"""Run pair terms on plain arrays: the operators of :mod:`sphframe.ops` and the equations share
one implementation (:mod:`sphframe.ops.terms`), evaluated by the same generated loops.

::

    from sphframe.compile.fusion import PairTerm
    from sphframe.ops import terms
    from sphframe.ops.run import run_terms
    rho = run_terms(ck, nl, {"x": x, "m": m}, [PairTerm(terms.summation_pair, into="rho",
                    assign=True, include_self=True)], out={"rho": 1})["rho"]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from sphframe.compile.fusion import FusedLoop, PairTerm
from sphframe.data.fields import FieldSpec
from sphframe.data.neighbours import NeighbourList, period_array
from sphframe.data.particles import ParticleSet

__all__ = ["run_terms", "run_components", "VECTOR", "PAIRS"]

#: ``out`` kind of a vector field, shape ``(n, dim)`` in every dimension (1 is a scalar)
VECTOR = "vector"
#: ``out`` kind of the values of a per-pair term (``PairTerm(per_pair=True)``): one entry per
#: listed pair, in the order of ``nl.indices``
PAIRS = "pairs"


class _Operator:
    """The owner of the terms an operator runs: it reads its inputs and writes its outputs."""

    group = "operators"

    def __init__(self, kind: str, reads: Sequence[str], writes: Sequence[str]):
        self.kind = kind
        self.reads = tuple(reads)
        self.writes = tuple(writes)
        self.fields: tuple[FieldSpec, ...] = ()
        self.optional_reads: dict[str, str] = {}


@dataclass
class _OperatorState:
    """The part of a solver state a fused loop reads."""

    particles: ParticleSet
    ck: Any
    nl: NeighbourList
    period: np.ndarray
    free: slice

    @property
    def dim(self) -> int:
        return self.particles.dim


def run_terms(
    kernel: Any,
    nl: NeighbourList,
    fields: Mapping[str, np.ndarray],
    terms: Sequence[PairTerm],
    out: Mapping[str, int | str],
    period: Any = None,
    name: str = "operator",
) -> dict[str, np.ndarray]:
    """Evaluate ``terms`` over every particle (all rows, every particle counted as free) and
    return the fields named in ``out``, allocated zero (or copied from the input of the same
    name). ``out`` maps a name to its kind: 1 a scalar field ``(n,)``; :data:`VECTOR`
    (``"vector"``) a vector field ``(n, dim)``, needed in 1D, where 1 means a scalar; any other
    number, the number of dimensions, also a vector field; :data:`PAIRS` (``"pairs"``) the
    values of a per-pair term, one per entry of ``nl.indices`` (row i's at
    ``nl.offsets[i]:nl.offsets[i + 1]``: a sparse matrix in CSR form). ``fields`` holds the
    inputs (``x`` included); they are never modified."""
    x = np.ascontiguousarray(fields["x"], dtype=np.float64)
    n, dim = x.shape
    arrays = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in fields.items()}
    for k, kind in out.items():
        if k in arrays:  # an input updated in place (Shepard density): work on a copy
            arrays[k] = arrays[k].copy()
        else:
            shape = nl.indices.shape if kind == PAIRS else (n,) if kind == 1 else (n, dim)
            arrays[k] = np.zeros(shape)
    p = ParticleSet(dim=dim, fields=arrays, groups={"all": slice(0, n)})
    owner = _Operator(name, reads=tuple(fields), writes=tuple(out))
    per = period_array(nl.period if period is None else period, dim)
    st = _OperatorState(p, kernel, nl, per, slice(0, n))
    FusedLoop([replace(t, owner=owner) for t in terms], st)(st)
    return {k: arrays[k] for k in out}


def run_components(
    kernel: Any,
    nl: NeighbourList,
    fields: Mapping[str, np.ndarray],
    f: np.ndarray,
    term: PairTerm,
    kind: int | str = 1,
    period: Any = None,
    name: str = "operator",
) -> np.ndarray:
    """Run ``term`` once per column of ``f`` (shape ``(n, c)``), offered to its pair function
    as the scalar field ``f`` (``f_i``, ``f_j``), and stack the results: ``(n, c)`` for a
    scalar sum (``kind`` 1), ``(n, c, dim)`` for a vector one (:data:`VECTOR`). The term sums
    into its one name in ``into``.

    A pair function takes a field's value at i and j as a number or a 3-tuple, so a field of
    several components is taken one column at a time, each a scalar field of its own."""
    (key,) = term.into
    return np.stack(
        [
            run_terms(
                kernel,
                nl,
                {**fields, "f": f[:, c]},
                [term],
                out={key: kind},
                period=period,
                name=name,
            )[key]
            for c in range(f.shape[1])
        ],
        axis=1,
    )
