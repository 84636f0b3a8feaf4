"""The fused loop of one group of pair terms: bound, generated, compiled (cached on disk) and
called."""

from __future__ import annotations

import inspect
import os
import re
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from sphframe.compile import jit
from sphframe.compile.fusion import codegen
from sphframe.compile.fusion.binding import Arg, bind, field_array
from sphframe.compile.fusion.term import PairTerm, PairTermError, owner_name

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.data.particles import ParticleSet

__all__ = ["FusedLoop", "LoopState"]


#: the half loop's chunks (:mod:`.chunks`): about this many over the rows, of at least
#: MIN_CHUNK rows; below CHUNKS_PER_THREAD chunks a thread (a list whose mutual neighbours lie
#: far apart in index) the parallel loop takes even chunks instead, and the pairs further apart
#: in index than a chunk are evaluated from both ends
MAX_CHUNKS = 64
MIN_CHUNK = 64
CHUNKS_PER_THREAD = 2


class LoopState(Protocol):
    """The part of a solver state that a fused loop reads (the operators of :mod:`sphframe.ops`
    hand it a stand-in); a term's ``constants`` function gets the whole state."""

    particles: ParticleSet
    ck: Any  # the CompiledKernel: h, norm, radius, w, dwdq, f
    nl: Any  # the NeighbourList (offsets, indices), built before the loop is called
    period: np.ndarray  # box lengths (0: not periodic)
    free: slice  # the free (integrated) particles

    @property
    def dim(self) -> int: ...


def periodic_axes(state: LoopState) -> tuple[bool, ...]:
    """Which of the state's axes are periodic (period > 0)."""
    return tuple(bool(float(state.period[k]) > 0.0) for k in range(state.dim))


class FusedLoop:
    """One generated loop over the rows of a particle group, summing every term of a group."""

    def __init__(self, terms: Sequence[PairTerm], state: LoopState):
        self.terms = list(terms)
        self.rows = self.terms[0].rows
        p = state.particles
        consts = [t.constants_for(state) for t in self.terms]
        self.bound = [
            bind(t, k, p, c) for k, (t, c) in enumerate(zip(self.terms, consts, strict=True))
        ]
        self.dim = state.dim
        # the periodic axes are fixed by the scene: an open axis gets a plain difference in the
        # generated loop instead of a minimum-image branch per pair
        self.periodic = periodic_axes(state)
        self._period = state.period  # the array it was read from (compared by identity)
        ck = state.ck
        self.layout = codegen.layout(
            self.bound,
            consts,
            p.fields,
            self.dim,
            self.periodic,
            {"w": ck.w, "dwdq": ck.dwdq, "fq": ck.f},
        )
        generated = codegen.generate(self.layout)
        self.source, self.cacheable = generated.source, generated.cacheable
        self._loop = jit.generated_module(
            f"fused_{self.dim}d", self.source, generated.functions
        ).fused
        self._compiled = False
        self.names = ", ".join(owner_name(t.owner) for t in self.terms)
        self._per_pair = tuple(n for b in self.bound if b.term.per_pair for n in b.term.into)
        #: listed pairs of its rows at the last call, and summed over every call: the pair
        #: interactions this loop evaluated (a count per call, nothing per pair)
        self.last_pairs = 0
        self.pairs = 0
        self._views: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        #: the half loop's chunks of the last neighbour list and the list it visits: (the list,
        #: whether serial, the threads), its bounds, (offsets, indices); made once per list
        self._chunks: (
            tuple[tuple[Any, bool, int], np.ndarray, tuple[np.ndarray, np.ndarray]] | None
        ) = None
        #: whether the last call was a half loop (not ``SPHFRAME_HALF_LOOP=0``)
        self.last_half = False
        #: a loop whose terms all take free neighbours only, and store nothing per pair (which
        #: is written at the listed pair's slot), visits a list of those only: for the last
        #: neighbour list, (the list, whether serial) and (offsets, indices)
        self._free_only = not self.layout.half and all(
            b.term.free_neighbours_only and not b.term.per_pair for b in self.bound
        )
        self._free_list: tuple[tuple[Any, bool], tuple[np.ndarray, np.ndarray]] | None = None
        self._acc: np.ndarray | None = None  # the half loop's sums (_sums)

    # -- calling --------------------------------------------------------------------------
    def arguments(self, state: LoopState, serial: bool = False) -> list[Any]:
        """The loop's arguments, in the order of :meth:`codegen.Layout.signature`; ``serial``:
        for the serial twin (a half loop then needs no more than one chunk)."""
        p, ck, nl, lay = state.particles, state.ck, state.nl, self.layout
        rows = self._rows(state)
        args: list[Any] = [
            ck.h,
            ck.norm,
            ck.radius * ck.radius,
            1e-4 * ck.h * ck.h,
            state.period,
            nl.offsets,
            nl.indices,
            rows.start,
            rows.stop,
            state.free.start,
            state.free.stop,
        ]
        if lay.half:
            chunks, half, visited = self._half_arguments(nl, rows, serial)
            if half:  # the list without the neighbours a half loop skips
                args[5], args[6] = visited
            args += [chunks, half, self._sums(p.n if half else 0)]
        elif self._free_only:  # the list without the neighbours the terms do not take
            args[5], args[6] = self._free_rows(state, rows, serial)
        for name in lay.writable:
            args.append(field_array(p.fields, name, self.bound))
        for name in lay.readonly:
            args.append(self._readonly(name, field_array(p.fields, name, self.bound)))
        consts: dict[int, Mapping[str, Any]] = {}
        for k, name in lay.const_names:
            if k not in consts:
                consts[k] = self.terms[k].constants_for(state)
            value = consts[k][name]
            if isinstance(value, np.ndarray) and value.ndim == 1 and value.size <= 3:
                value = tuple(float(c) for c in value)  # a tuple: no array in the pair loop
            args.append(value)
        return args

    def _half_arguments(
        self, nl: Any, rows: slice, serial: bool
    ) -> tuple[np.ndarray, bool, tuple[np.ndarray, np.ndarray]]:
        """``chunks`` and ``half`` of a half loop (:mod:`.codegen`, *The half loop*), and the
        list it visits when ``half`` is set (:meth:`visited`). The chunks hold every mutual
        pair of this list (:func:`.chunks.half_chunks`) where there are at least
        :data:`CHUNKS_PER_THREAD` of them a thread (or the loop runs serially); else they are
        even, and the pairs further apart in index than a chunk are evaluated from both ends.
        Both are made once per list. ``SPHFRAME_HALF_LOOP=0`` takes the full loop (for
        comparisons)."""
        import numba

        key = (nl, serial, numba.get_num_threads())
        cached = self._chunks
        if cached is None or cached[0][0] is not nl or cached[0][1:] != key[1:]:
            from sphframe.compile.fusion.chunks import even_chunks, half_chunks

            target = max(MIN_CHUNK, (rows.stop - rows.start) // MAX_CHUNKS)
            cut = half_chunks.serial if serial else half_chunks.parallel
            bounds = cut(nl.offsets, nl.indices, rows.start, rows.stop, target)
            if not serial and len(bounds) - 1 < CHUNKS_PER_THREAD * key[2]:
                bounds = even_chunks(rows.start, rows.stop, 2 * CHUNKS_PER_THREAD * key[2])
            self._chunks = cached = (key, bounds, self.visited(nl, bounds, serial))
        self.last_half = os.environ.get("SPHFRAME_HALF_LOOP", "1") != "0"
        return cached[1], self.last_half, cached[2]

    def visited(
        self, nl: Any, chunks: np.ndarray, serial: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """The CSR list ``(offsets, indices)`` that the half loop over ``chunks`` visits:
        ``nl`` without the neighbours it would skip, each row's free ones in ascending order
        (:func:`.visited.sorted_half_rows`), or as listed where the list is not symmetric
        (:func:`.visited.half_rows`)."""
        import numba

        from sphframe.compile.fusion.visited import half_rows, sorted_half_rows

        skip, parts = self.layout.skips_self, 1 if serial else numba.get_num_threads()
        fn = sorted_half_rows.serial if serial else sorted_half_rows.parallel
        offsets, indices, symmetric = fn(nl.offsets, nl.indices, chunks, skip, parts)
        if symmetric:
            return offsets, indices
        fn = half_rows.serial if serial else half_rows.parallel
        return fn(nl.offsets, nl.indices, chunks, skip)

    def _sums(self, rows: int) -> np.ndarray:
        """The half loop's array of every particle's sums, ``rows`` × its columns, kept from
        call to call (the loop sets it to zero): a fresh one at every call came from fresh
        pages of memory, whose faults cost the 10⁶-particle dam break's step a sixth."""
        shape = (rows, self.layout.sum_columns)
        if self._acc is None or self._acc.shape != shape:
            self._acc = np.empty(shape)
        return self._acc

    def _free_rows(self, state: LoopState, rows: slice, serial: bool) -> Any:
        """The list a loop of free-neighbour terms visits (:func:`.visited.free_rows`), made
        once per neighbour list."""
        nl = state.nl
        cached = self._free_list
        if cached is None or cached[0][0] is not nl or cached[0][1] != serial:
            from sphframe.compile.fusion.visited import free_rows

            fn = free_rows.serial if serial else free_rows.parallel
            f = state.free
            lists = fn(nl.offsets, nl.indices, rows.start, rows.stop, f.start, f.stop)
            self._free_list = cached = ((nl, serial), lists)
        return cached[1]

    def _readonly(self, name: str, arr: np.ndarray) -> np.ndarray:
        """A read-only view of field ``name``'s array ``arr``, made again only when the field's
        array is another one (a view and its flag, at every call, cost a rate evaluation of
        12k particles 1 % of its time)."""
        cached = self._views.get(name)
        if cached is None or cached[0] is not arr:
            view = arr.view()
            view.flags.writeable = False
            self._views[name] = cached = (arr, view)
        return cached[1]

    def __call__(self, state: LoopState) -> None:
        if state.period is not self._period and periodic_axes(state) != self.periodic:
            raise PairTermError(
                f"the periodic axes changed from {self.periodic} to "
                f"{periodic_axes(state)} after the loop for {self.names} was "
                "generated; compose a new Simulation for the new domain"
            )
        p, nl = state.particles, state.nl
        for name in self._per_pair:  # the loop writes slot kk unchecked: the array must fit
            if p.fields[name].shape != nl.indices.shape:
                raise PairTermError(
                    f"per-pair output {name!r} has shape "
                    f"{p.fields[name].shape}, the neighbour list "
                    f"{nl.indices.shape} (one entry per listed pair)"
                )
        fn, npairs = self._pick(state)
        args = self.arguments(state, serial=fn is self._loop.serial)
        self.last_pairs = npairs
        self.pairs += npairs
        if self._compiled:
            fn(*args)
            return
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - numba's typing and lowering errors
            raise self._explain(exc) from None
        self._compiled = True

    def prepare(self, state: LoopState) -> None:
        """Derive what the loop visits of the state's neighbour list (a half loop's chunks and
        list, a free-neighbour loop's list), as its first call on that list would. The
        simulation calls it right after each build, so that this work, done once per list, is
        timed with the build and not with the rates (the bench's steadiness measure takes the
        builds out of each block's step time)."""
        fn, _ = self._pick(state)
        serial = fn is self._loop.serial
        rows = self._rows(state)
        if self.layout.half:
            self._half_arguments(state.nl, rows, serial)
        elif self._free_only:
            self._free_rows(state, rows, serial)

    def _rows(self, state: LoopState) -> slice:
        return state.free if self.rows is None else state.particles.group(self.rows)

    def _pick(self, state: LoopState) -> tuple[Any, int]:
        """The compiled twin to run (:meth:`SizedLoop.pick`) and the listed pairs of the rows."""
        rows = self._rows(state)
        offsets = state.nl.offsets
        npairs = int(offsets[rows.stop]) - int(offsets[rows.start])
        return self._loop.pick(rows.stop - rows.start, npairs), npairs

    # -- compile errors -------------------------------------------------------------------
    def _explain(self, exc: Exception) -> Exception:
        """Shorten a numba compile error to the plugin's line."""
        if not type(exc).__module__.startswith("numba"):
            return exc
        text = str(exc)
        sig = [ln.strip()[3:].strip() for ln in text.splitlines() if ln.strip().startswith(">>>")]
        first = (
            f"no implementation of {sig[0]}"
            if sig
            else next(
                (ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("-")),
                text[:200],
            )
        )
        if "readonly" in text or "read-only" in text:
            names = ", ".join(
                sorted(
                    {
                        a
                        for b in self.bound
                        for a, k in [*b.pair_args, *b.finish_args]
                        if k is Arg.FIELD
                    }
                    - set(self.layout.writable)
                )
            )
            first = (
                f"it writes a field its component does not declare in `writes` "
                f"(read-only here: {names}); pair functions never write, finish "
                "functions write only declared fields"
            )
        own = self._plugin_lines(text)
        if own:
            b, fname, file, line = own[-1]
            return PairTermError(
                f"{owner_name(b.term.owner)}: {fname}() does not compile "
                f"({os.path.basename(file)}, line {line}): {first}"
            )
        return PairTermError(f"pair loop of {self.names} does not compile: {first}")

    def _plugin_lines(self, text: str) -> list[tuple[Any, str, str, str]]:
        """(bound term, function name, file, last line) of each pair or finish function that
        the traceback in ``text`` passes through."""
        own = []
        for b in self.bound:
            for fn in (b.term.pair, b.term.finish):
                if fn is None:
                    continue
                py: Callable = getattr(fn, "py_func", fn)  # a term's njit function
                try:
                    file = inspect.getsourcefile(py)
                except TypeError:
                    file = None
                if not file:
                    continue
                # numba names files as given to the interpreter: relative or absolute
                lines = [
                    ln
                    for f, ln in re.findall(r'File "([^"]+)", line (\d+)', text)
                    if os.path.abspath(f) == os.path.abspath(file)
                ]
                if lines:
                    own.append((b, py.__name__, file, lines[-1]))
        return own
