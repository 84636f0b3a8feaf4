"""The source of a fused loop, written section by section.

:func:`layout` decides what the loop is made of (its arrays, constants, the pair quantities its
terms use); :func:`generate` writes the module. The loop it writes, for the rows ``i`` of one
particle group::

    def fused(h, norm, r2max, eta2, period, offsets, indices, i0, i1, f0, f1, <fields>,
              <constants>):
        <per-particle pass: volumes, prepared quantities>         _particle_pass
        for i in prange(i0, i1):                                  _row_open
            <zero the sums, load x_i and the i-values>
            for kk in range(offsets[i], offsets[i + 1]):          _neighbour_open
                j = indices[kk]   <skip j: not free, j == i>
                <d_k, r2; skip past the support>                  _geometry
                <the j-values>                                    _neighbour_values
                <xij, r; W, F, gradW; vij, j_free>                _pair_quantities, _kernel,
                                                                  _motion
                <each term's call, added to its sums>             _term_calls
            <each term's finish, or its sums stored>              _row_close

Every pair quantity is computed once per pair and only when a term asks for it; open axes get a
plain difference instead of the minimum image. The module decorates ``fused`` with
:func:`sphframe.compile.jit.sized_loop`, which compiles its serial twin; the terms' functions
(and the njit functions among their constants) are inlined at numba's IR level.

The half loop
-------------
A loop over the free particles whose terms all sum (none stores per pair, none skips the free
neighbours) is written as a *half loop* (:attr:`Layout.half`): it takes two more arguments,
``chunks`` (row bounds) and ``half`` (a flag), and when ``half`` is set it visits a pair of free
particles once, from the lower index, adding the value of the pair (j, i) to j's sums at the
same visit (the term's ``mirror``, or its pair function called again with i and j exchanged:
:mod:`.term`, *Each pair once*)::

    for phase in range(2):                              # even chunks, then odd ones
        for cc in prange(...):                          # the chunks of one phase, in parallel
            lo, hi = <start of the chunk before>, <end of the chunk after>
            for i in range(chunks[ch], chunks[ch + 1]):  # ch = 2 cc + phase
                ... as above, over row i of the list without the free j in [lo, i) (their
                rows gave i its value); a free j in (i, hi) also gets its value here
                acc[i] += <the row's sums>
    for i in prange(i0, i1):                            # then each row's finish
        <finish, or the sums stored, from acc[i]>

A row writes only its own chunk and the next, so two chunks of one phase (never neighbours)
never write the same particle: no atomics, no per-thread copies. A pair of free particles
further apart in index than that (across a periodic wrap, or in a shuffled order) is
evaluated from both rows, each adding only its own value, as in the full loop. Both rows
apply the same rule (i and j in the same or neighbouring chunks), so each pair is counted
once. :func:`.chunks.half_chunks` stretches the chunks until every mutual pair of the list
lies within that reach. The list the loop is given has, when ``half`` is set, each row
without the neighbours it skips (:func:`.visited.half_rows`, made once per list by
:class:`~.loop.FusedLoop`), so the pair loop tests no entry for it. Per pair, the shared
work (the loads, the square root, the kernel, the mirrored terms) is done once instead of
twice. With ``half`` False the same function is the full loop (one phase; every row sums
every neighbour; ``SPHFRAME_HALF_LOOP=0``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from sphframe.compile import jit
from sphframe.compile.fusion.binding import Arg, BoundTerm, field_array
from sphframe.compile.fusion.term import is_jit_function, owner_name

__all__ = ["Generated", "Layout", "generate", "layout", "readonly_name"]

ROW = " " * 8  # the body of the row loop
PAIR = " " * 12  # the body of the neighbour loop

#: the loop's arguments before its field arrays and constants (FusedLoop.arguments)
LEADING_ARGS = (
    "h",
    "norm",
    "r2max",
    "eta2",
    "period",
    "offsets",
    "indices",
    "i0",
    "i1",
    "f0",
    "f1",
)


#: the half loop's three more (FusedLoop.arguments): its row bounds, whether to visit pairs
#: once, and its array of every particle's sums (:func:`_accumulators`)
HALF_ARGS = ("chunks", "half", "acc__")

#: what a pair quantity becomes when i and j are exchanged (the exchanged call of a term)
SWAPPED = {
    "i": "j",
    "j": "i",
    "xij": "xji",
    "gradW": "gradWji",
    "vij": "vji",
    "vol_i": "vol_j",
    "vol_j": "vol_i",
    "j_free": "True",  # i is a free particle: the half loop's rows are the free ones
}


def other_end(name: str) -> str:
    """``rho_i`` <-> ``rho_j``: the same value at the pair's other particle."""
    return name[:-2] + ("_j" if name.endswith("_i") else "_i")


def half_eligible(bound: Sequence[BoundTerm]) -> bool:
    """Whether the loop of ``bound`` can visit each pair once: its rows are the free particles,
    and every term sums over them (none stores per pair or skips the free neighbours)."""
    return all(
        b.term.rows is None and not b.term.per_pair and not b.term.free_neighbours_only
        for b in bound
    )


def readonly_name(name: str) -> str:
    """The loop's name for a field passed read-only (a pair function never writes)."""
    return f"{name}__ro"


@dataclass
class Layout:
    """What a fused loop is made of, decided before a line of it is written."""

    bound: list[BoundTerm]
    dim: int
    periodic: tuple[bool, ...]  # per axis: minimum image, or a plain difference
    kernel: dict[str, Callable | None]  # the kernel's w, dwdq and (if it gives one) fq = w'/q
    funcs: dict[str, Callable]  # t<k>_<name> -> an njit function among a term's constants
    const_names: list[tuple[int, str]]  # (term index, name) of the constants passed in
    uses: set[str]  # the pair quantities some term asks for
    writable: list[str]  # fields the loop writes
    readonly: list[str]  # fields it reads (passed read-only)
    values_i: list[str]  # fields whose value at i (per row) some term asks for
    values_j: list[str]  # ... and at j (per pair)
    vector: dict[str, bool]  # field -> whether its values are 3-tuples
    half: bool = False  # written as a half loop (the module docstring)
    swap_i: list[str] = dc_field(default_factory=list)  # values at i only the exchanged calls take
    swap_j: list[str] = dc_field(default_factory=list)  # ... and at j (loaded for mutual pairs)

    def signature(self) -> list[str]:
        return [
            *LEADING_ARGS,
            *(HALF_ARGS if self.half else ()),
            *self.writable,
            *map(readonly_name, self.readonly),
            *(f"t{k}_{n}" for k, n in self.const_names),
        ]

    @property
    def needs_r(self) -> bool:
        return bool(self.uses & {"r", "W", "F", "gradW"})

    @property
    def needs_f(self) -> bool:
        return bool(self.uses & {"F", "gradW"})

    @property
    def skips_self(self) -> bool:
        """Whether no term takes the pair (i, i), so the neighbour loop skips it for all."""
        return not any(b.term.include_self for b in self.bound)

    @property
    def sum_columns(self) -> int:
        """The columns of a half loop's array of every particle's sums (0 for another loop):
        what it allocates per particle and evaluation, 8 bytes each."""
        return len(_columns(self)) if self.half else 0

    @property
    def mirror_weights(self) -> list[str]:
        """The weights q of the mirrored terms (``c_ji = mirror * q_i/q_j * c_ij``), sorted."""
        if not self.half:
            return []
        return sorted({b.term.mirror_weight for b in self.bound if b.term.mirror is not None})

    @property
    def volume_ratio_from_mass(self) -> bool:
        r"""Whether a mutual pair takes :math:`V_i/V_j` as :math:`(m_i/m_j)\,\rho_j/\rho_i`
        (both weights mirrored): the mass ratio is divided out anyway and :math:`1/\rho_i` once a
        row, one division a pair fewer (2 % of the 12k dam break's fluid loop)."""
        return {"m", "vol"} <= set(self.mirror_weights)

    def prepared_used(self) -> list[tuple[int, str]]:
        """(term index, ``<name>_i`` / ``<name>_j``) of the prepared values the terms take (in a
        half loop, with the other ends the exchanged calls take)."""
        used = {(b.index, a) for b in self.bound for a, kind in b.pair_args if kind is Arg.PREPARED}
        if self.half:
            used |= {(k, other_end(a)) for k, a in used if self.bound[k].term.mirror is None}
        return sorted(used)


def layout(
    bound: Sequence[BoundTerm],
    consts: Sequence[Mapping[str, Any]],
    fields: Mapping[str, np.ndarray],
    dim: int,
    periodic: tuple[bool, ...],
    kernel: dict[str, Callable | None],
) -> Layout:
    """The layout of the loop for the bound terms, their constants (njit functions among them
    are compiled in, the rest passed as arguments) and the particles' ``fields``."""
    funcs: dict[str, Callable] = {}
    const_names: list[tuple[int, str]] = []
    for b, c in zip(bound, consts, strict=True):
        for name in sorted({a for a, kind in b.args() if kind is Arg.CONST}):
            if is_jit_function(c[name]):
                funcs[b.local(name)] = c[name]
            else:
                const_names.append((b.index, name))
    loop_args = [arg for b in bound for arg in [*b.pair_args, *b.finish_args]]
    uses = {a for a, kind in loop_args if kind is Arg.CONTEXT}
    values = {a for a, kind in loop_args if kind is Arg.VALUE}
    if "vij" in uses:
        values |= {"v_i", "v_j"}
    values_i = sorted(a[:-2] for a in values if a.endswith("_i"))
    values_j = sorted(a[:-2] for a in values if a.endswith("_j"))
    loaded = {
        *values_i,
        *values_j,
        *(a for b in bound for a, kind in b.prepare_args if kind is Arg.VALUE),
    }
    half = half_eligible(bound)
    swap_i: set[str] = set()
    swap_j: set[str] = set()
    if half:
        for b in bound:
            if b.term.mirror is not None:
                w = b.term.mirror_weight
                if w == "vol":
                    uses |= {"vol_i", "vol_j"}
                else:
                    swap_i.add(w)
                    swap_j.add(w)
                continue
            for a, kind in b.pair_args:
                if kind is Arg.VALUE:  # the exchanged call takes f_j where it took f_i
                    (swap_j if a.endswith("_i") else swap_i).add(a[:-2])
                elif kind is Arg.CONTEXT and a in ("vol_i", "vol_j"):
                    uses |= {"vol_i", "vol_j"}
        swap_i -= set(values_i)
        swap_j -= set(values_j)
        loaded |= swap_i | swap_j
    vector = {name: field_array(fields, name, bound).ndim == 2 for name in loaded}
    return Layout(
        bound=list(bound),
        dim=dim,
        periodic=periodic,
        kernel=kernel,
        funcs=funcs,
        const_names=const_names,
        uses=uses,
        writable=sorted(set().union(*(b.fields_written for b in bound))),
        readonly=sorted(set().union(*(b.fields_read for b in bound)) | {"x"}),
        values_i=values_i,
        values_j=values_j,
        vector=vector,
        half=half,
        swap_i=sorted(swap_i),
        swap_j=sorted(swap_j),
    )


@dataclass
class Generated:
    """A fused loop's module source and the njit functions it imports by name."""

    source: str
    functions: dict[str, Callable]  # name in the source -> njit function
    cacheable: bool  # every function importable by name: numba caches the module on disk


def generate(lay: Layout) -> Generated:
    """The module source of the loop of ``lay``."""
    functions = _functions(lay)
    imports, cacheable = jit.function_imports(functions)
    head = [
        "# generated by sphframe.compile.fusion for: "
        + ", ".join(owner_name(b.term.owner) for b in lay.bound),
        "import numba",
        "import numpy as np",
        "from sphframe.compile.jit import sized_loop",
        *imports,
        *_inline(functions),
    ]
    if lay.needs_f and lay.kernel["fq"] is None:
        # the F of a kernel without fq (_kernel); kernel_eval imports numba, which importing
        # this package (plugin discovery does) must not
        from sphframe.compile.kernel_eval import Q_TINY

        head.append(f"Q_TINY = {Q_TINY!r}")
    row = [
        *_row_open(lay),
        *_neighbour_open(lay),
        *_geometry(lay),
        *_neighbour_values(lay),
        *_pair_quantities(lay),
        *_kernel(lay),
        *_motion(lay),
        *_term_calls(lay),
        *_mirrored(lay),
    ]
    if lay.half:
        body = [
            *_signature(lay),
            *_particle_pass(lay),
            *_accumulators(lay),
            *_chunk_loops(lay),
            *("        " + ln for ln in [*row, *_row_store(lay)]),
            *_finish_pass(lay),
        ]
    else:
        body = [
            *_signature(lay),
            *_particle_pass(lay),
            "    for i in numba.prange(i0, i1):",
            *row,
            *_row_close(lay),
        ]
    source = "\n".join([*head, "", "", f"@sized_loop(cache={cacheable}, fastmath=True)", *body, ""])
    return Generated(source, functions, cacheable)


# ---- the module's functions ---------------------------------------------------------------------
def _functions(lay: Layout) -> dict[str, Callable]:
    """The njit functions the loop calls, by their names in the source: the kernel's, and the
    terms' and their function constants' under ``_<name>`` (inlined as ``<name>``)."""
    out: dict[str, Callable] = {}
    w, dwdq, fq = lay.kernel["w"], lay.kernel["dwdq"], lay.kernel["fq"]
    assert w is not None and dwdq is not None, "every kernel gives w and dwdq"
    if "W" in lay.uses:
        out["w"] = w
    if lay.needs_f and fq is not None:
        out["fq"] = fq  # the kernel's own w'(q)/q: no division
    elif lay.needs_f:
        out["dwdq"] = dwdq
    for b in lay.bound:
        for role in ("pair", "finish", "prepare"):
            fn = getattr(b.term, role)
            if fn is not None:
                out[f"_{b.local(role)}"] = fn
    out.update({f"_{name}": f for name, f in lay.funcs.items()})
    return out


def _inline(functions: Mapping[str, Callable]) -> list[str]:
    # inlined into the loop at numba's IR level: the per-pair call, its tuple return and its
    # argument checks vanish (a called function constant left as a call cost the 12k dam
    # break's pair loop 20 %: it was the delta-SPH term's inverse equation of state)
    return [
        f"{name[1:]} = numba.njit(inline='always')({name}.py_func)"
        for name in functions
        if name.startswith("_")
    ]


# ---- helpers of the sections ----------------------------------------------------------------
def _tuple(lay: Layout, items: Sequence[str]) -> str:
    """A 3-tuple of the ``dim`` components ``items``, padded with zeros."""
    return "(" + ", ".join([*items, *["0.0"] * (3 - lay.dim)]) + ")"


def _load(lay: Layout, name: str, idx: str) -> str:
    """The value of field ``name`` at particle ``idx``: a float, or a 3-tuple for a vector."""
    arr = readonly_name(name)
    if lay.vector[name]:
        return _tuple(lay, [f"{arr}[{idx}, {k}]" for k in range(lay.dim)])
    return f"{arr}[{idx}]"


def _sum(lay: Layout, b: BoundTerm, name: str) -> list[str]:
    """The local variables holding the row's sum of ``name`` (one per component)."""
    var = b.local(name)
    return [f"{var}_{k}" for k in range(lay.dim)] if b.vector[name] else [var]


def _call(lay: Layout, b: BoundTerm, role: str, args: list[tuple[str, Arg]]) -> str:
    """The call of a term's function (``role``: pair, finish or prepare) inside the loop."""
    parts = []
    for a, kind in args:
        if kind is Arg.FIELD:
            parts.append(a if a in lay.writable else readonly_name(a))
        elif kind in (Arg.PREPARED, Arg.CONST):
            parts.append(b.local(a))
        elif kind is Arg.SUM:
            var = _sum(lay, b, a)
            parts.append(_tuple(lay, var) if b.vector[a] else var[0])
        else:  # a pair quantity or a value, loaded under its own name
            parts.append(a)
    return f"{b.local(role)}({', '.join(parts)})"


# ---- the sections ---------------------------------------------------------------------------
def _signature(lay: Layout) -> list[str]:
    return [
        f"def fused({', '.join(lay.signature())}):",
        f"    dim = {lay.dim}",
        f"    n__ = {readonly_name('x')}.shape[0]",  # the particles (the rows are i0..i1)
    ]


def _has_particle_pass(lay: Layout) -> bool:
    """Whether the loop computes per-particle quantities first: volumes or prepared values."""
    return bool(lay.uses & {"vol_i", "vol_j"}) or any(b.term.prepare is not None for b in lay.bound)


def _particle_pass(lay: Layout) -> list[str]:
    """Per-particle quantities, all in one parallel region (one wake-up of the threads)."""
    if not _has_particle_pass(lay):
        return []
    prep = [b for b in lay.bound if b.term.prepare is not None]
    need_vol = bool(lay.uses & {"vol_i", "vol_j"})
    out = []
    if need_vol:
        out.append("    vol = np.empty(n__)")
    out += [f"    {b.local(name)} = np.empty(n__)" for b in prep for name in b.term.prepared]
    out.append("    for j in numba.prange(n__):")
    if lay.half:
        out += _zero_sums(lay, "j")
    if need_vol:
        out.append(f"        vol[j] = {readonly_name('m')}[j] / {readonly_name('rho')}[j]")
    for b in prep:
        args = [
            b.local(a) if kind is Arg.CONST else _load(lay, a, "j") for a, kind in b.prepare_args
        ]
        outs = [f"{b.local(name)}[j]" for name in b.term.prepared]
        call = f"{b.local('prepare')}({', '.join(args)})"
        if len(outs) == 1:
            out.append(f"        {outs[0]} = {call}")
        else:
            out.append(f"        _p{b.index} = {call}")
            out += [f"        {o} = _p{b.index}[{k}]" for k, o in enumerate(outs)]
    return out


def _row_open(lay: Layout) -> list[str]:
    """The row loop's body: the sums set to zero, the position and the i-values loaded."""
    out = [
        f"{ROW}{var} = 0.0"
        for b in lay.bound
        if not b.term.per_pair  # stored per pair
        for name in b.term.into
        for var in _sum(lay, b, name)
    ]
    out += [f"{ROW}xi{k} = {readonly_name('x')}[i, {k}]" for k in range(lay.dim)]
    out += [f"{ROW}{name}_i = {_load(lay, name, 'i')}" for name in [*lay.values_i, *lay.swap_i]]
    if "vol_i" in lay.uses:
        out.append(f"{ROW}vol_i = vol[i]")
    if lay.volume_ratio_from_mass:
        out.append(f"{ROW}irho_i__ = 1.0 / {_load(lay, 'rho', 'i')}")
    out += [f"{ROW}t{k}_{a} = t{k}_{a[:-2]}[i]" for k, a in lay.prepared_used() if a.endswith("_i")]
    return out


def _neighbour_open(lay: Layout) -> list[str]:
    """The neighbour loop, skipping before any pair quantity the neighbours no term takes."""
    out = [f"{ROW}for kk in range(offsets[i], offsets[i + 1]):", f"{PAIR}j = indices[kk]"]
    if all(b.term.free_neighbours_only for b in lay.bound):
        out += [f"{PAIR}if j < f0 or j >= f1:", f"{PAIR}    continue"]
    if lay.skips_self:
        out += [f"{PAIR}if j == i:", f"{PAIR}    continue"]
    # the half loop's list holds no free j below i in the chunk before i's or in i's own (their
    # rows give i the pair's value): FusedLoop passes it without them (visited.py)
    return out


def _geometry(lay: Layout) -> list[str]:
    """The separation and its square; pairs past the support are skipped. A periodic axis
    takes the minimum image, d - L floor(d / L + 1/2), where its period L is set."""
    x = readonly_name("x")
    out = []
    for k in range(lay.dim):
        out.append(f"{PAIR}d{k} = xi{k} - {x}[j, {k}]")
        if lay.periodic[k]:
            out += [
                f"{PAIR}if period[{k}] > 0.0:",
                f"{PAIR}    d{k} -= period[{k}] * np.floor(d{k} / period[{k}] + 0.5)",
            ]
    out.append(f"{PAIR}r2 = " + " + ".join(f"d{k} * d{k}" for k in range(lay.dim)))
    return out + [f"{PAIR}if r2 >= r2max:", f"{PAIR}    continue"]


def _neighbour_values(lay: Layout) -> list[str]:
    out = [f"{PAIR}{name}_j = {_load(lay, name, 'j')}" for name in lay.values_j]
    if "vol_j" in lay.uses:
        out.append(f"{PAIR}vol_j = vol[j]")
    return out + [
        f"{PAIR}t{k}_{a} = t{k}_{a[:-2]}[j]" for k, a in lay.prepared_used() if a.endswith("_j")
    ]


def _pair_quantities(lay: Layout) -> list[str]:
    out = []
    if "xij" in lay.uses:
        out.append(f"{PAIR}xij = " + _tuple(lay, [f"d{k}" for k in range(lay.dim)]))
    if lay.needs_r:
        out.append(f"{PAIR}r = np.sqrt(r2)")
    return out


def _kernel(lay: Layout) -> list[str]:
    r"""W, and :math:`F = \frac{1}{r}\frac{\partial W}{\partial r} = \frac{\sigma}{h^2}
    \frac{w'(q)}{q}`: from the kernel's own w'(q)/q, or else with the limit q -> 0 taken at
    ``Q_TINY`` (finite at r = 0); then :math:`\nabla_i W_{ij} = F\,\mathbf x_{ij}`."""
    out = []
    if "W" in lay.uses:
        out.append(f"{PAIR}W = norm * w(r / h)")
    if lay.needs_f and lay.kernel["fq"] is not None:
        out.append(f"{PAIR}F = norm / (h * h) * fq(r / h)")
    elif lay.needs_f:
        out += [
            f"{PAIR}q__ = r / h",
            f"{PAIR}qe__ = q__ if q__ > Q_TINY else Q_TINY",
            f"{PAIR}F = norm / (h * h) * dwdq(qe__) / qe__",
        ]
    if "gradW" in lay.uses:
        out.append(f"{PAIR}gradW = " + _tuple(lay, [f"F * d{k}" for k in range(lay.dim)]))
    return out


def _motion(lay: Layout) -> list[str]:
    out = []
    if "vij" in lay.uses:
        out.append(f"{PAIR}vij = " + _tuple(lay, [f"v_i[{k}] - v_j[{k}]" for k in range(lay.dim)]))
    if "j_free" in lay.uses:
        out.append(f"{PAIR}j_free = j >= f0 and j < f1")
    return out


def _term_calls(lay: Layout) -> list[str]:
    """Each term's pair call, its values added to the row's sums."""
    out = []
    for b in lay.bound:
        ind = PAIR
        if not lay.skips_self and not b.term.include_self:
            out.append(f"{ind}if j != i:")
            ind += "    "
        out.append(f"{ind}c{b.index} = {_call(lay, b, 'pair', b.pair_args)}")
        for n_k, name in enumerate(b.term.into):
            ref = f"c{b.index}" if len(b.term.into) == 1 else f"c{b.index}[{n_k}]"
            if b.term.per_pair:
                out.append(f"{ind}{name}[kk] = {ref}")
                continue
            values = [f"{ref}[{k}]" for k in range(lay.dim)] if b.vector[name] else [ref]
            out += [f"{ind}{v} += {c}" for v, c in zip(_sum(lay, b, name), values, strict=True)]
    return out


def _row_close(lay: Layout) -> list[str]:
    """Each term's finish call, or its sums added to (or assigned to) its fields at i."""
    out = []
    for b in lay.bound:
        if b.term.per_pair:  # written at each pair's slot, nothing left for the row
            continue
        if b.term.finish is not None:
            out.append(f"{ROW}{_call(lay, b, 'finish', b.finish_args)}")
            continue
        op = "=" if b.term.assign else "+="
        for name in b.term.into:
            at_i = [f"{name}[i, {k}]" for k in range(lay.dim)] if b.vector[name] else [f"{name}[i]"]
            out += [f"{ROW}{f} {op} {v}" for f, v in zip(at_i, _sum(lay, b, name), strict=True)]
    return out


# ---- the half loop's sections (Layout.half) -----------------------------------------------------
def _columns(lay: Layout) -> dict[str, int]:
    """The column of each sum variable in the half loop's one array of sums, ``acc__`` (n,
    columns): one row per particle, so a pair's additions to j fall in one cache line (one
    array per sum cost the 12k dam break's loop a fifth more)."""
    names = [v for b in lay.bound for name in b.term.into for v in _sum(lay, b, name)]
    return {v: k for k, v in enumerate(names)}


def _zero_sums(lay: Layout, idx: str) -> list[str]:
    """Row ``idx`` of the sums set to zero, in the half loop (body of a loop over particles)."""
    return ["        if half:"] + [
        f"            acc__[{idx}, {k}] = 0.0" for k in _columns(lay).values()
    ]


def _accumulators(lay: Layout) -> list[str]:
    """The sums of every particle set to zero, where the particle pass (which does it, one
    pass over the particles fewer) is absent. ``acc__`` (n, columns) is kept by the loop from
    call to call (:meth:`FusedLoop.arguments`), for the half loop, and has no rows for the
    full one. Allocated at every call, the 10⁶-particle dam break's 56 MB of it came from
    fresh pages each time, and their faults cost a sixth of the step."""
    if _has_particle_pass(lay):
        return []
    return ["    for j in numba.prange(acc__.shape[0]):", *_zero_sums(lay, "j")]


def _chunk_loops(lay: Layout) -> list[str]:
    """The rows by chunk: even chunks in parallel, then odd ones; one phase for the full loop."""
    return [
        "    nchunk__ = chunks.shape[0] - 1",
        "    nphase__ = 2 if half else 1",
        "    for phase__ in range(nphase__):",
        "        for cc__ in numba.prange((nchunk__ - phase__ + nphase__ - 1) // nphase__):",
        "            ch__ = cc__ * nphase__ + phase__",
        # the rows past this chunk that it shares its pairs with: the next chunk's
        "            hi__ = chunks[ch__ + 2] if ch__ + 2 <= nchunk__ else chunks[nchunk__]",
        "            for i in range(chunks[ch__], chunks[ch__ + 1]):",
    ]


def _swapped_call(lay: Layout, b: BoundTerm) -> str:
    """The term's pair call for the pair (j, i), from the names of the pair (i, j)."""
    parts = []
    for a, kind in b.pair_args:
        if kind is Arg.CONTEXT:
            parts.append(SWAPPED.get(a, a))
        elif kind is Arg.VALUE:
            parts.append(other_end(a))
        elif kind is Arg.PREPARED:
            parts.append(b.local(other_end(a)))
        else:  # a constant (pair functions take no arrays or sums)
            parts.append(b.local(a))
    return f"{b.local('pair')}({', '.join(parts)})"


def _mirrored(lay: Layout) -> list[str]:
    """For a mutual pair (both free, j > i): each term's value of the pair (j, i), added to j's
    sums: the mirrored value ``mirror * q_i / q_j * c_ij``, or the exchanged call."""
    if not lay.half:
        return []
    ind = PAIR + "    "
    exchanged = [b for b in lay.bound if b.term.mirror is None]
    args = {a for b in exchanged for a, kind in b.pair_args if kind is Arg.CONTEXT}
    out = [f"{PAIR}if half and j > i and j < hi__:"]
    out += [f"{ind}{name}_j = {_load(lay, name, 'j')}" for name in lay.swap_j]
    if "xij" in args:
        out.append(f"{ind}xji = " + _tuple(lay, [f"-d{k}" for k in range(lay.dim)]))
    if "gradW" in args:
        out.append(f"{ind}gradWji = " + _tuple(lay, [f"-F * d{k}" for k in range(lay.dim)]))
    if "vij" in args:
        out.append(f"{ind}vji = " + _tuple(lay, [f"-vij[{k}]" for k in range(lay.dim)]))
    cols = _columns(lay)
    for w in lay.mirror_weights:  # "m" before "vol"
        if w == "vol" and lay.volume_ratio_from_mass:
            out.append(f"{ind}q__vol = q__m * {_load(lay, 'rho', 'j')} * irho_i__")
        else:
            out.append(f"{ind}q__{w} = {w}_i / {w}_j")
    for b in lay.bound:
        if b.term.mirror is None:
            value = f"s{b.index}"
            out.append(f"{ind}{value} = {_swapped_call(lay, b)}")
            scale = ""
        else:
            value = f"c{b.index}"
        for n_k, name in enumerate(b.term.into):
            if b.term.mirror is not None:
                sign = "-" if b.term.mirror_signs()[n_k] < 0 else ""
                scale = f"{sign}q__{b.term.mirror_weight} * "
            ref = value if len(b.term.into) == 1 else f"{value}[{n_k}]"
            refs = [f"{ref}[{k}]" for k in range(lay.dim)] if b.vector[name] else [ref]
            for v, r in zip(_sum(lay, b, name), refs, strict=True):
                out.append(f"{ind}acc__[j, {cols[v]}] += {scale}{r}")
    return out


def _row_store(lay: Layout) -> list[str]:
    """The end of a row of the half loop: its sums added to its particle's (the full loop
    closes the row there instead)."""
    out = [f"{ROW}if half:"]
    out += [f"{ROW}    acc__[i, {k}] += {v}" for v, k in _columns(lay).items()]
    out.append(f"{ROW}else:")
    out += ["    " + ln for ln in _row_close(lay)]
    return out


def _finish_pass(lay: Layout) -> list[str]:
    """After every pair: each row's finish (or store) from the sums of its particle."""
    out = ["    if half:", "        for i in numba.prange(i0, i1):"]
    out += [f"{ROW}    {v} = acc__[i, {k}]" for v, k in _columns(lay).items()]
    loads: dict[str, str] = {}  # what the finish functions take of row i, loaded again here
    for b in lay.bound:
        for a, kind in b.finish_args:
            if kind is Arg.VALUE:
                loads[a] = _load(lay, a[:-2], "i")
            elif kind is Arg.PREPARED:
                loads[b.local(a)] = f"{b.local(a[:-2])}[i]"
            elif kind is Arg.CONTEXT and a == "vol_i":
                loads[a] = "vol[i]"
    out += [f"{ROW}    {name} = {value}" for name, value in loads.items()]
    out += ["    " + ln for ln in _row_close(lay)]
    return out
