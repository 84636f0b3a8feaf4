"""Which pair terms run together in one loop: consecutive terms of a stage that do not read what
another of them writes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sphframe.compile.fusion.term import PairTerm, component_fields, parameters

__all__ = ["plan_groups", "term_reads"]


def term_reads(term: PairTerm) -> set[str]:
    """The fields a term's functions read: ``<f>_i``/``<f>_j`` values, ``vij``, volumes, and
    the arrays its finish function takes that its component does not write."""
    names: set[str] = set()
    for fn in (term.pair, term.prepare):
        if fn is None:
            continue
        for p in parameters(fn):
            if p[-2:] in ("_i", "_j"):
                names.add(p[:-2])
            elif p == "vij":
                names.add("v")
            elif p in ("vol_i", "vol_j"):
                names |= {"m", "rho"}
            else:
                names.add(p)  # a plain field name (prepare functions take them so)
    if term.finish is not None:
        names |= set(parameters(term.finish)) - set(term.into) - set(term.owner.writes)
    return names & (component_fields(term.owner) | {"m", "rho", "v"})


def plan_groups(items: Sequence[tuple[int, Any]]) -> list[list[Any]]:
    """Split an ordered list of ``(stage, PairTerm)`` into fusable runs: consecutive terms of
    the same stage and rows, none reading a field an earlier term of the run writes and none
    writing a field an earlier term reads (in one loop, rows are written while others are
    still being summed)."""
    groups: list[list[Any]] = []
    key = None
    written: set[str] = set()
    read: set[str] = set()
    for stage, term in items:
        reads, writes = term_reads(term), set(term.owner.writes)
        k = (stage, term.rows)
        if groups and k == key and not (reads & written) and not (writes & read):
            groups[-1].append(term)
        else:
            groups.append([term])
            key, written, read = k, set(), set()
        written |= writes
        read |= reads
    return groups
