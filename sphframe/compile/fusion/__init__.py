"""Pair terms, fused by the framework into one generated loop per group.

An equation (or boundary) that sums over neighbours does not write a loop: it declares
:class:`PairTerm` objects, small ``@numba.njit`` functions of one pair (i, j) whose parameters
are matched by name (the contract, with the table of pair quantities: :mod:`.term`). The
framework groups the composed terms that can run together (same stage, same rows, none reading
what another writes: :mod:`.plan`) and generates **one** loop per group, in the manner of
PySPH's ``Group`` and its precomputed symbols: the pair geometry and the kernel are evaluated
once per pair and handed to every term of the group, the kernel's shape functions compiled in.
The generated module is written to :func:`sphframe.compile.jit.cache_dir` and cached on disk by
numba, like the kernel-specialised loops.

The package, in the order a loop is made:

- :mod:`.term`: the contract (:class:`PairTerm`, :data:`CONTEXT_NAMES`, :class:`PairTermError`);
- :mod:`.plan`: which terms fuse into one loop (:func:`plan_groups`);
- :mod:`.binding`: what each parameter of a term's functions stands for (:class:`~.binding.Arg`);
- :mod:`.codegen`: the loop's source, section by section;
- :mod:`.loop`: :class:`FusedLoop`, which compiles, caches and calls it;
- :mod:`.chunks` and :mod:`.visited`: made once per neighbour list, the half loop's row
  chunks, and the lists each loop visits (the neighbour list without what the loop skips).
"""

from sphframe.compile.fusion.loop import FusedLoop, LoopState
from sphframe.compile.fusion.plan import plan_groups, term_reads
from sphframe.compile.fusion.term import CONTEXT_NAMES, PairTerm, PairTermError, owner_name

__all__ = [
    "CONTEXT_NAMES",
    "FusedLoop",
    "LoopState",
    "PairTerm",
    "PairTermError",
    "owner_name",
    "plan_groups",
    "term_reads",
]
