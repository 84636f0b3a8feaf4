r"""Pair terms, fused by the framework into one generated loop per group.

An equation (or boundary) that sums over neighbours does not write a loop. It returns
:class:`PairTerm` objects from ``pair_terms(state)``: a small ``@numba.njit`` function that gives
the contribution of one pair (i, j), plus where the contributions go. The framework groups the
composed terms that can run together (same stage, same rows, none reading what another writes)
and generates **one** loop per group, in the manner of PySPH's ``Group`` and its precomputed
symbols: the pair geometry and the kernel are evaluated once per pair and handed to every term
of the group, the kernel's shape functions compiled in. The generated module is written to
:func:`sphframe.compile.jit.cache_dir` and cached on disk by numba, like the kernel-specialised loops.

The pair function
-----------------
Its parameters are matched **by name**, so a term asks for exactly what it uses:

==============  ===========================================================================
name            value (computed once per pair, only when some term of the group asks)
==============  ===========================================================================
``i``, ``j``    the particle indices (i: the row, j: its neighbour)
``xij``         :math:`\mathbf x_i - \mathbf x_j` (minimum image), a 3-tuple (zeros past dim)
``r2``, ``r``   :math:`|\mathbf x_{ij}|^2` and :math:`|\mathbf x_{ij}|`
``W``           :math:`W(r_{ij}, h)` (normalised)
``F``           :math:`F = \frac{1}{r}\frac{\partial W}{\partial r}`, so that
                :math:`\nabla_i W_{ij} = F\,\mathbf x_{ij}` (finite at r = 0)
``gradW``       :math:`\nabla_i W_{ij}`, a 3-tuple
``vij``         :math:`\mathbf v_i - \mathbf v_j`, a 3-tuple (needs the field ``v``)
``vol_i/_j``    the particle volumes :math:`V = m/\rho` of i and j (once per particle)
``h``, ``eta2`` the smoothing length and :math:`\eta^2 = 10^{-4}h^2`
``dim``         the spatial dimension (a compile-time constant of the generated loop)
``j_free``      True when j is a free (integrated) particle, False for walls and fixed ones
``<f>_i/_j``    the values at i and j of any field ``f`` the component declares in
                ``reads``, ``writes`` or ``fields`` (a float, or a 3-tuple for a vector field):
                ``rho_j``, ``v_i`` ...; the i-values are loaded once per row
(a constant)    any name the term's ``constants`` provides (numbers, arrays, njit functions)
==============  ===========================================================================

Pair functions take numbers and tuples only, never arrays: they are inlined into the loop,
where a per-pair array argument would cost reference counting. It returns one value per name in
``into``: a float for a scalar, a 3-tuple for a vector (a
field declared ``vector=True``, or a name listed in ``vectors``). With one name it returns the
value itself. The framework sums the values over the row of i.

Where the sums go
-----------------
By default each sum is added to the field of the same name at i (``dv[i] += sum``), or assigned
(``assign=True``, as summation density does). A ``finish`` function instead receives ``i``, the
sums by name and any fields and constants by name, and writes the result: only into the fields
its component declares in ``writes`` (the others are read-only, so writing one fails to compile
and is reported). Pair functions never write.

No term knows another: continuity, delta-SPH, artificial viscosity, momentum and a third-party
passive scalar each give their own term, and the framework fuses them into one pass.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import re
import types
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from sphframe.compile import jit
if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState

__all__ = ["PairTerm", "PairTermError", "FusedLoop", "plan_groups", "CONTEXT_NAMES"]

#: pair quantities a pair function may ask for by name
CONTEXT_NAMES = ("i", "j", "xij", "r2", "r", "W", "F", "gradW", "vij", "vol_i", "vol_j", "h",
                 "eta2", "dim", "j_free")
_TUPLE_CONTEXT = ("xij", "gradW", "vij")


class PairTermError(ValueError):
    """A pair term that cannot be composed or compiled; the message names the plugin."""


@dataclass(frozen=True)
class PairTerm:
    """One component's contribution to a fused pair loop (see the module docstring).

    ``pair``: njit function of named pair quantities, fields and constants; ``into``: where its
    return values go (fields written by the component, or local sums for ``finish``);
    ``finish``: optional njit function writing the sums of row i; ``assign``: assign the sums
    instead of adding them (default finish only); ``vectors``: names in ``into`` that are
    3-vectors but not vector fields; ``include_self``: also evaluate the pair (i, i);
    ``rows``: particle group whose rows are summed (default: the free particles);
    ``constants``: a mapping, or a function of the solver state returning one (evaluated at
    every rate evaluation); ``prepare``/``prepared``: per-particle quantities computed once
    per particle instead of once per pair.
    """

    pair: Callable
    into: tuple[str, ...]
    finish: Callable | None = None
    assign: bool = False
    vectors: tuple[str, ...] = ()
    include_self: bool = False
    rows: str | None = None
    constants: Mapping[str, Any] | Callable[["SolverState"], Mapping[str, Any]] = field(
        default_factory=dict)
    #: optional njit function of one particle's field values (by field name) and constants,
    #: returning per-particle quantities named ``prepared``, computed once per particle per
    #: evaluation and offered to ``pair`` as ``<name>_i`` / ``<name>_j`` (e.g. p/rho^2)
    prepare: Callable | None = None
    prepared: tuple[str, ...] = ()
    #: sum over the free (integrated) neighbours only: the loop skips the others before any
    #: pair quantity is computed (a wall's extrapolation from the fluid)
    free_neighbours_only: bool = False
    #: the component that owns the term (set by the framework)
    owner: Any = None

    def __post_init__(self):
        if isinstance(self.into, str):
            object.__setattr__(self, "into", (self.into,))
        if not self.into:
            raise ValueError("a pair term needs at least one name in `into`")

    def constants_for(self, state) -> Mapping[str, Any]:
        c = self.constants
        return dict(c(state)) if callable(c) else dict(c)


# ---- helpers ---------------------------------------------------------------------------------
def owner_name(comp: Any) -> str:
    group = getattr(comp, "group", "")
    label = {"equations": "equation", "boundaries": "boundary"}.get(group, "component")
    return f"{label} {getattr(comp, 'kind', type(comp).__name__)!r}"


def _params(fn: Callable) -> list[str]:
    py = getattr(fn, "py_func", fn)
    return list(inspect.signature(py).parameters)


def _periodic_axes(state: Any) -> tuple[bool, ...]:
    """Which of the state's axes are periodic (period > 0)."""
    return tuple(bool(float(state.period[k]) > 0.0) for k in range(state.dim))


def _is_jit_function(v: Any) -> bool:
    return hasattr(v, "py_func") and callable(v)


def component_fields(comp: Any) -> set[str]:
    """The fields a component may see: those it reads, writes or declares."""
    return ({*comp.reads, *comp.writes, *(s.name for s in getattr(comp, "fields", ()))}
            | set(getattr(comp, "optional_reads", {})))


@dataclass
class _Bound:
    """A term with its parameters resolved against one particle set."""

    term: PairTerm
    index: int
    #: (parameter, kind), kind one of context, value, prepared, field, const, sum
    pair_args: list[tuple[str, str]]
    finish_args: list[tuple[str, str]]
    prepare_args: list[tuple[str, str]]
    vector: dict[str, bool]  # into name -> is a 3-vector
    fields_read: set[str]
    fields_written: set[str]


def _has_field(name: str, comp: Any, particles: Any) -> bool:
    """Whether ``comp`` may see field ``name`` and the particles have it (or, for an optional
    read, the field read in its place)."""
    if name not in component_fields(comp):
        return False
    alt = getattr(comp, "optional_reads", {}).get(name)
    return name in particles.fields or (alt is not None and alt in particles.fields)


def bind(term: PairTerm, index: int, particles: Any, constants: Mapping[str, Any]) -> _Bound:
    """Resolve the names of a term's functions; refuse what cannot be composed."""
    comp = term.owner
    who = owner_name(comp)
    fname = getattr(getattr(term.pair, "py_func", term.pair), "__name__", "pair")
    if not _is_jit_function(term.pair):
        raise PairTermError(f"{who}: pair function {fname}() must be a numba @njit function")
    vector: dict[str, bool] = {}
    writes = set(comp.writes)
    for name in term.into:
        if name in particles.fields:
            if name not in writes:
                raise PairTermError(
                    f"{who}: pair term {fname}() writes field {name!r}, which the component "
                    "does not declare in `writes` (it writes: "
                    f"{', '.join(sorted(writes)) or 'nothing'})")
            vector[name] = particles.fields[name].ndim == 2
        elif term.finish is None:
            raise PairTermError(
                f"{who}: pair term {fname}() sums into {name!r}, which is not an allocated "
                "field; give a `finish` function for local sums")
        else:
            vector[name] = name in term.vectors
    reads: set[str] = set()

    def resolve(fn: Callable, extra: Iterable[str], what: str,
                arrays: bool) -> list[tuple[str, str]]:
        out = []
        for p in _params(fn):
            if p in extra:
                out.append((p, "sum"))
            elif p in constants:  # a constant may stand in for a pair quantity (eta2)
                out.append((p, "const"))
            elif p in CONTEXT_NAMES:
                if p == "vij":
                    if "v" not in particles.fields:
                        raise PairTermError(f"{who}: {what} asks for 'vij' but the particles "
                                            "have no velocity field 'v'")
                    reads.add("v")
                if p in ("vol_i", "vol_j"):
                    reads.update(("m", "rho"))
                out.append((p, "context"))
            elif p in constants:
                out.append((p, "const"))
            elif p[-2:] in ("_i", "_j") and p[:-2] in term.prepared:
                out.append((p, "prepared"))
            elif p[-2:] in ("_i", "_j") and _has_field(p[:-2], comp, particles):
                reads.add(p[:-2])
                out.append((p, "value"))
            elif arrays and _has_field(p, comp, particles):
                reads.add(p)
                out.append((p, "field"))
            else:
                known = sorted(component_fields(comp) & set(particles.fields))
                hint = ("" if arrays else "; a pair function gets field values as "
                        "<field>_i / <field>_j, never whole arrays")
                raise PairTermError(
                    f"{who}: {what} asks for {p!r}, which is neither a pair quantity "
                    f"({', '.join(CONTEXT_NAMES)}), a field the component declares and the "
                    f"particles have ({', '.join(known) or 'none'}), nor one of its constants "
                    f"({', '.join(sorted(constants)) or 'none'}){hint}")
        return out

    pair_args = resolve(term.pair, (), f"pair function {fname}()", arrays=False)
    prepare_args: list[tuple[str, str]] = []
    if term.prepare is not None:
        if not _is_jit_function(term.prepare) or not term.prepared:
            raise PairTermError(f"{who}: `prepare` of {fname}() must be a numba @njit function "
                                "and `prepared` must name what it returns")
        for p in _params(term.prepare):
            if p in constants:
                prepare_args.append((p, "const"))
            elif _has_field(p, comp, particles):
                reads.add(p)
                prepare_args.append((p, "value"))
            else:
                raise PairTermError(f"{who}: the prepare function of {fname}() asks for {p!r}, "
                                    "which is neither a field the component declares nor one "
                                    "of its constants")
    finish_args: list[tuple[str, str]] = []
    if term.finish is not None:
        if not _is_jit_function(term.finish):
            raise PairTermError(f"{who}: finish function of {fname}() must be a numba @njit "
                                "function")
        finish_args = resolve(term.finish, term.into, "its finish function", arrays=True)
        if not any(a == "i" for a, _ in finish_args):
            raise PairTermError(f"{who}: the finish function of {fname}() must take `i`")
    written = {n for n in term.into if n in particles.fields}
    if term.finish is not None:
        written |= writes & {a for a, k in finish_args if k == "field"}
    return _Bound(term, index, pair_args, finish_args, prepare_args, vector, reads, written)


def term_reads(term: PairTerm) -> set[str]:
    """The fields a term's functions read: ``<f>_i``/``<f>_j`` values, ``vij``, volumes, and
    the arrays its finish function takes that its component does not write."""
    names: set[str] = set()
    for fn in (term.pair, term.prepare):
        if fn is None:
            continue
        for p in _params(fn):
            if p[-2:] in ("_i", "_j"):
                names.add(p[:-2])
            elif p == "vij":
                names.add("v")
            elif p in ("vol_i", "vol_j"):
                names |= {"m", "rho"}
            else:
                names.add(p)  # a plain field name (prepare functions take them so)
    if term.finish is not None:
        names |= set(_params(term.finish)) - set(term.into) - set(term.owner.writes)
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


# ---- code generation ---------------------------------------------------------------------------
def _ro(name: str) -> str:
    return f"{name}__ro"


class FusedLoop:
    """One generated loop over the rows of a particle group, summing every term of a group."""

    def __init__(self, terms: Sequence[PairTerm], state: "SolverState"):
        self.terms = list(terms)
        self.rows = self.terms[0].rows
        p = state.particles
        consts = [t.constants_for(state) for t in self.terms]
        self.bound = [bind(t, k, p, c) for k, (t, c) in enumerate(zip(self.terms, consts))]
        self.dim = state.dim
        # the periodic axes are fixed by the scene: an open axis gets a plain difference in the
        # generated loop instead of a minimum-image branch per pair
        self.periodic = _periodic_axes(state)
        self._period = state.period  # the array it was read from (compared by identity)
        self._funcs: dict[str, Callable] = {}  # global name -> njit function
        self._const_names: list[tuple[int, str]] = []
        for k, (b, c) in enumerate(zip(self.bound, consts)):
            for name in sorted({a for a, kind in [*b.pair_args, *b.finish_args,
                                                   *b.prepare_args] if kind == "const"}):
                if _is_jit_function(c[name]):
                    self._funcs[f"t{k}_{name}"] = c[name]
                else:
                    self._const_names.append((k, name))
        self._func_ids = {g: id(f) for g, f in self._funcs.items()}
        self.uses = {a for b in self.bound for a, kind in [*b.pair_args, *b.finish_args]
                     if kind == "context"}
        self.writable = sorted(set().union(*(b.fields_written for b in self.bound)))
        self.readonly = sorted(set().union(*(b.fields_read for b in self.bound)) | {"x"})
        if "vij" in self.uses:
            self.readonly = sorted(set(self.readonly) | {"v"})
        if self.uses & {"vol_i", "vol_j"}:
            self.readonly = sorted(set(self.readonly) | {"m", "rho"})
        values = {a for b in self.bound for a, kind in [*b.pair_args, *b.finish_args]
                  if kind == "value"}
        if "vij" in self.uses:
            values |= {"v_i", "v_j"}
        self.values_i = sorted(a[:-2] for a in values if a.endswith("_i"))
        self.values_j = sorted(a[:-2] for a in values if a.endswith("_j"))
        self._vector = {}
        for name in {*self.values_i, *self.values_j,
                     *(a for b in self.bound for a, k in b.prepare_args if k == "value")}:
            self._vector[name] = self._array(p, name).ndim == 2
        ck = state.ck
        self._kernel_funcs = {"w": ck.w, "dwdq": ck.dwdq, "fq": ck.f}
        self.source, self.cacheable = self._source()
        self._fn, self._serial = self._load()
        self._compiled = False
        self.names = ", ".join(owner_name(t.owner) for t in self.terms)

    # -- source ---------------------------------------------------------------------------
    def _term_call(self, b: _Bound, fn: str, args: list[tuple[str, str]], sums: dict) -> str:
        parts = []
        for a, kind in args:
            if kind == "context":
                parts.append(a)
            elif kind == "field":
                parts.append(a if a in self.writable else _ro(a))
            elif kind == "value":
                parts.append(a)
            elif kind == "prepared":
                parts.append(f"t{b.index}_{a}")
            elif kind == "const":
                parts.append(f"t{b.index}_{a}")
            elif kind == "sum":
                parts.append(sums[a])
        return f"{fn}({', '.join(parts)})"

    def _source(self) -> tuple[str, bool]:
        dim = self.dim
        uses = self.uses
        need_r = bool(uses & {"r", "W", "F", "gradW"})
        lines_import = ["import numba", "import numpy as np",
                        "from sphframe.ops.pairs import min_image, grad_factor"]
        cacheable = True
        globals_needed: dict[str, Callable] = {}
        if "W" in uses:
            globals_needed["w"] = self._kernel_funcs["w"]
        fq = self._kernel_funcs["fq"]  # the kernel's w'(q)/q, if it gives one: no division
        if "F" in uses or "gradW" in uses:
            if fq is not None:
                globals_needed["fq"] = fq
            else:
                globals_needed["dwdq"] = self._kernel_funcs["dwdq"]
        for b in self.bound:
            globals_needed[f"t{b.index}_pair"] = b.term.pair
            if b.term.finish is not None:
                globals_needed[f"t{b.index}_finish"] = b.term.finish
            if b.term.prepare is not None:
                globals_needed[f"t{b.index}_prepare"] = b.term.prepare
        globals_needed.update(self._funcs)
        self._globals = globals_needed
        # the terms and the function constants they call (an equation of state's inverse)
        inlined = {n for n in globals_needed if n.endswith(("_pair", "_finish", "_prepare"))}
        inlined |= set(self._funcs)
        self._inlined = inlined
        for gname, f in globals_needed.items():
            path = jit._import_path(f)
            src_name = f"_{gname}" if gname in inlined else gname
            if path is None:  # defined in __main__ or a notebook: bound at exec, not cached
                cacheable = False
                lines_import.append(f"{src_name} = _bound[{gname!r}]")
            else:
                lines_import.append(f"from {path[0]} import {path[1]} as {src_name}")
            if gname in inlined:
                # inlined into the loop at numba's IR level: the per-pair call, its tuple
                # return and its argument checks vanish (a called function constant left as a
                # call cost the 12k dam break's pair loop 20 %: it was the delta-SPH term's
                # inverse equation of state)
                lines_import.append(f"{gname} = numba.njit(inline='always')({src_name}.py_func)")
        arrays = [*self.writable, *[_ro(a) for a in self.readonly]]
        consts = [f"t{k}_{n}" for k, n in self._const_names]
        sig = ", ".join(["h", "norm", "r2max", "eta2", "period", "offsets", "indices", "i0",
                         "i1", "f0", "f1", *arrays, *consts])
        X = _ro("x")
        pad = ["0.0"] * (3 - dim)

        def load(name: str, idx: str) -> str:
            arr = _ro(name)
            if self._vector[name]:
                return "(" + ", ".join([f"{arr}[{idx}, {k}]" for k in range(dim)] + pad) + ")"
            return f"{arr}[{idx}]"

        body = [f"def fused({sig}):", f"    dim = {dim}"]
        # per-particle quantities, all in one parallel region (one wake-up of the threads)
        prep = [b for b in self.bound if b.term.prepare is not None]
        need_vol = bool(uses & {"vol_i", "vol_j"})
        if prep or need_vol:
            body.append(f"    n = {X}.shape[0]")
            if need_vol:
                body.append("    vol = np.empty(n)")
            for b in prep:
                for name in b.term.prepared:
                    body.append(f"    t{b.index}_{name} = np.empty(n)")
            body.append("    for j in numba.prange(n):")
            if need_vol:
                body.append(f"        vol[j] = {_ro('m')}[j] / {_ro('rho')}[j]")
            for b in prep:
                args = []
                for a, kind in b.prepare_args:
                    if kind == "const":
                        args.append(f"t{b.index}_{a}")
                    else:
                        args.append(load(a, "j"))
                outs = [f"t{b.index}_{name}[j]" for name in b.term.prepared]
                call = f"t{b.index}_prepare({', '.join(args)})"
                if len(outs) == 1:
                    body.append(f"        {outs[0]} = {call}")
                else:
                    body.append(f"        _p{b.index} = {call}")
                    body += [f"        {o} = _p{b.index}[{k}]" for k, o in enumerate(outs)]
        body.append("    for i in numba.prange(i0, i1):")
        sums: dict[int, dict[str, str]] = {}
        for b in self.bound:
            sums[b.index] = {}
            for name in b.term.into:
                var = f"t{b.index}_{name}"
                if b.vector[name]:
                    comps = [f"{var}_{k}" for k in range(dim)]
                    body += [f"        {c} = 0.0" for c in comps]
                    sums[b.index][name] = "(" + ", ".join(
                        comps + ["0.0"] * (3 - dim)) + ")"
                else:
                    body.append(f"        {var} = 0.0")
                    sums[b.index][name] = var
        for k in range(dim):
            body.append(f"        xi{k} = {X}[i, {k}]")
        for name in self.values_i:
            body.append(f"        {name}_i = {load(name, 'i')}")
        if "vol_i" in uses:
            body.append("        vol_i = vol[i]")
        prepared_used = sorted({(b.index, a) for b in self.bound for a, kind in b.pair_args
                                if kind == "prepared"})
        for k, a in prepared_used:
            if a.endswith("_i"):
                body.append(f"        t{k}_{a} = t{k}_{a[:-2]}[i]")
        body.append("        for kk in range(offsets[i], offsets[i + 1]):")
        body.append("            j = indices[kk]")
        if all(b.term.free_neighbours_only for b in self.bound):
            body += ["            if j < f0 or j >= f1:", "                continue"]
        all_exclude = not any(b.term.include_self for b in self.bound)
        if all_exclude:
            body += ["            if j == i:", "                continue"]
        for k in range(dim):
            if self.periodic[k]:
                body.append(f"            d{k} = min_image(xi{k} - {X}[j, {k}], period[{k}])")
            else:
                body.append(f"            d{k} = xi{k} - {X}[j, {k}]")
        body.append("            r2 = " + " + ".join(f"d{k} * d{k}" for k in range(dim)))
        body += ["            if r2 >= r2max:", "                continue"]
        for name in self.values_j:
            body.append(f"            {name}_j = {load(name, 'j')}")
        if "vol_j" in uses:
            body.append("            vol_j = vol[j]")
        for k, a in prepared_used:
            if a.endswith("_j"):
                body.append(f"            t{k}_{a} = t{k}_{a[:-2]}[j]")
        if "xij" in uses:
            body.append("            xij = (" + ", ".join([f"d{k}" for k in range(dim)] + pad)
                        + ")")
        if need_r:
            body.append("            r = np.sqrt(r2)")
        if "W" in uses:
            body.append("            W = norm * w(r / h)")
        if "F" in uses or "gradW" in uses:
            if fq is not None:
                body.append("            F = norm / (h * h) * fq(r / h)")
            else:
                body.append("            F = grad_factor(dwdq, r, h, norm)")
        if "gradW" in uses:
            body.append("            gradW = (" + ", ".join([f"F * d{k}" for k in range(dim)]
                                                            + pad) + ")")
        if "vij" in uses:
            body.append("            vij = (" + ", ".join(
                [f"v_i[{k}] - v_j[{k}]" for k in range(dim)] + pad) + ")")
        if "j_free" in uses:
            body.append("            j_free = j >= f0 and j < f1")
        for b in self.bound:
            ind = "            "
            if not all_exclude and not b.term.include_self:
                body.append(ind + "if j != i:")
                ind += "    "
            call = self._term_call(b, f"t{b.index}_pair", b.pair_args, {})
            into = b.term.into
            body.append(f"{ind}c{b.index} = {call}")
            for n_k, name in enumerate(into):
                ref = f"c{b.index}" if len(into) == 1 else f"c{b.index}[{n_k}]"
                var = f"t{b.index}_{name}"
                if b.vector[name]:
                    for k in range(dim):
                        body.append(f"{ind}{var}_{k} += {ref}[{k}]")
                else:
                    body.append(f"{ind}{var} += {ref}")
        for b in self.bound:
            if b.term.finish is not None:
                body.append("        " + self._term_call(b, f"t{b.index}_finish", b.finish_args,
                                                         sums[b.index]))
                continue
            op = "=" if b.term.assign else "+="
            for name in b.term.into:
                var = f"t{b.index}_{name}"
                if b.vector[name]:
                    for k in range(dim):
                        body.append(f"        {name}[i, {k}] {op} {var}_{k}")
                else:
                    body.append(f"        {name}[i] {op} {var}")
        fn_src = "\n".join(body)
        head = "\n".join(["# generated by sphframe.fusion for: "
                          + ", ".join(owner_name(t.owner) for t in self.terms), *lines_import])
        src = (head + "\n\n@numba.njit(cache={cache}, parallel=True, fastmath=True)\n" + fn_src
               + "\n\n\n@numba.njit(cache={cache}, fastmath=True)\n"
               + fn_src.replace("def fused(", "def fused__serial(", 1).replace(
                   "numba.prange", "range") + "\n")
        return src.replace("{cache}", str(cacheable)), cacheable

    def _load(self) -> tuple[Callable, Callable]:
        import numba

        if not self.cacheable:
            mod = types.ModuleType(f"{jit._PACKAGE}.uncached_fused")
            mod.__dict__["_bound"] = self._globals
            exec(compile(self.source, "<sphframe.fusion>", "exec"), mod.__dict__)
            return mod.fused, mod.fused__serial
        modules = sorted({jit._import_path(f)[0] for f in self._globals.values()})
        digest = hashlib.sha1("\n".join(
            [self.source, numba.__version__, jit._module_source_hash("sphframe.ops.pairs"),
             *[m + jit._module_source_hash(m) for m in modules]]).encode()).hexdigest()[:16]
        mod = jit.import_generated(f"fused_{self.dim}d_{digest}", self.source)
        return mod.fused, mod.fused__serial

    # -- calling --------------------------------------------------------------------------
    def _array(self, p: Any, name: str, comp_for: Any = None) -> np.ndarray:
        arr = p.fields.get(name)
        if arr is None:
            for b in self.bound:
                alt = getattr(b.term.owner, "optional_reads", {}).get(name)
                if alt is not None and alt in p.fields:
                    return p.fields[alt]
            raise PairTermError(f"field {name!r} is not allocated")
        return arr

    def arguments(self, state) -> list[Any]:
        p, ck, nl = state.particles, state.ck, state.nl
        rows = state.free if self.rows is None else p.group(self.rows)
        args: list[Any] = [ck.h, ck.norm, ck.radius * ck.radius, 1e-4 * ck.h * ck.h,
                           state.period, nl.offsets, nl.indices, rows.start, rows.stop,
                           state.free.start, state.free.stop]
        for name in self.writable:
            args.append(self._array(p, name))
        for name in self.readonly:
            view = self._array(p, name).view()
            view.flags.writeable = False
            args.append(view)
        consts = {}
        for k, name in self._const_names:
            if k not in consts:
                consts[k] = self.terms[k].constants_for(state)
            value = consts[k][name]
            if isinstance(value, np.ndarray) and value.ndim == 1 and value.size <= 3:
                value = tuple(float(c) for c in value)  # a tuple: no array in the pair loop
            args.append(value)
        return args

    def __call__(self, state) -> None:
        if state.period is not self._period and _periodic_axes(state) != self.periodic:
            raise PairTermError(f"the periodic axes changed from {self.periodic} to "
                                f"{_periodic_axes(state)} after the loop for {self.names} was "
                                "generated; compose a new Simulation for the new domain")
        args = self.arguments(state)
        rows = state.free if self.rows is None else state.particles.group(self.rows)
        serial = jit.runs_serial(rows.stop - rows.start,
                                 int(state.nl.offsets[rows.stop]) - int(state.nl.offsets[rows.start]))
        fn = self._serial if serial else self._fn
        if self._compiled:
            fn(*args)
            return
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - numba's typing and lowering errors
            raise self._explain(exc) from None
        self._compiled = True

    def _explain(self, exc: Exception) -> Exception:
        """Shorten a numba compile error to the plugin's line."""
        text = str(exc)
        if not type(exc).__module__.startswith("numba"):
            return exc
        own = []
        for b in self.bound:
            for fn in (b.term.pair, b.term.finish):
                if fn is None:
                    continue
                py = fn.py_func
                try:
                    file = inspect.getsourcefile(py)
                except TypeError:
                    file = None
                if not file:
                    continue
                # numba names files as given to the interpreter: relative or absolute
                lines = [ln for f, ln in re.findall(r'File "([^"]+)", line (\d+)', text)
                         if os.path.abspath(f) == os.path.abspath(file)]
                if lines:
                    own.append((b, py.__name__, file, lines[-1]))
        sig = [ln.strip()[3:].strip() for ln in text.splitlines() if ln.strip().startswith(">>>")]
        first = (f"no implementation of {sig[0]}" if sig else
                 next((ln.strip() for ln in text.splitlines() if ln.strip()
                       and not ln.startswith("-")), text[:200]))
        if "readonly" in text or "read-only" in text:
            names = ", ".join(sorted({a for b in self.bound for a, k in
                                      [*b.pair_args, *b.finish_args] if k == "field"}
                                     - set(self.writable)))
            first = (f"it writes a field its component does not declare in `writes` "
                     f"(read-only here: {names}); pair functions never write, finish "
                     "functions write only declared fields")
        if own:
            b, fname, file, line = own[-1]
            return PairTermError(f"{owner_name(b.term.owner)}: {fname}() does not compile "
                                 f"({os.path.basename(file)}, line {line}): {first}")
        return PairTermError(f"pair loop of {self.names} does not compile: {first}")
