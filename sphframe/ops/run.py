"""Run pair terms on plain arrays: the operators of :mod:`sphframe.ops` and the equations share
one implementation (:mod:`sphframe.ops.terms`), evaluated by the same generated loops.

::

    from sphframe.compile.fusion import PairTerm
    from sphframe.ops import run_terms, terms
    rho = run_terms(ck, nl, {"x": x, "m": m}, [PairTerm(terms.summation_pair, into="rho",
                    assign=True, include_self=True)], out={"rho": 1})["rho"]
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from sphframe.data.fields import FieldSpec
from sphframe.compile.fusion import FusedLoop, PairTerm
from sphframe.data.neighbours import NeighbourList, period_array
from sphframe.data.particles import ParticleSet

__all__ = ["run_terms"]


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


def run_terms(kernel: Any, nl: NeighbourList, fields: Mapping[str, np.ndarray],
              terms: Sequence[PairTerm], out: Mapping[str, int], period: Any = None,
              name: str = "operator") -> dict[str, np.ndarray]:
    """Evaluate ``terms`` over every particle (all rows, every particle counted as free) and
    return the fields named in ``out`` (name -> components: 1 scalar, else one per dimension),
    allocated zero (or copied from the input of the same name). ``fields`` holds the inputs
    (``x`` included); they are never modified."""
    x = np.ascontiguousarray(fields["x"], dtype=np.float64)
    n, dim = x.shape
    arrays = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in fields.items()}
    for k, comps in out.items():
        if k in arrays:  # an input updated in place (Shepard density): work on a copy
            arrays[k] = arrays[k].copy()
        else:
            arrays[k] = np.zeros((n,) if comps == 1 else (n, dim))
    p = ParticleSet(dim=dim, fields=arrays, groups={"all": slice(0, n)})
    owner = _Operator(name, reads=tuple(fields), writes=tuple(out))
    per = period_array(nl.period if period is None else period, dim)
    st = _OperatorState(p, kernel, nl, per, slice(0, n))
    FusedLoop([replace(t, owner=owner) for t in terms], st)(st)
    return {k: arrays[k] for k in out}
