"""Binding a term's functions to one particle set: what each parameter name stands for.

A parameter of a pair, prepare or finish function is matched by name (:mod:`.term`) and gets
one :class:`Arg` kind, which says how the generated loop passes it. A name that is none of them
is refused here, naming the plugin, before anything is compiled.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphframe.compile.fusion.term import (
    CONTEXT_NAMES,
    PairTerm,
    PairTermError,
    component_fields,
    is_jit_function,
    owner_name,
    parameters,
)

__all__ = ["Arg", "BoundTerm", "bind", "field_array"]


class Arg(enum.Enum):
    """How the generated loop passes one parameter of a term's function."""

    #: a pair quantity of :data:`~.term.CONTEXT_NAMES`, computed by the loop
    CONTEXT = "context"
    #: a field's value: ``<f>_i`` / ``<f>_j`` in a pair function, ``f`` in a prepare function
    VALUE = "value"
    #: ``<name>_i`` / ``<name>_j`` of a quantity the term's prepare function computes
    PREPARED = "prepared"
    #: a whole field array (finish functions only): writable when the component writes it
    FIELD = "field"
    #: one of the term's constants
    CONST = "const"
    #: the row's sum of one of the term's ``into`` names (finish functions only)
    SUM = "sum"


@dataclass
class BoundTerm:
    """A term with its parameters resolved against one particle set."""

    term: PairTerm
    index: int  # its place in the loop: its generated names start with ``t<index>_``
    pair_args: list[tuple[str, Arg]]
    finish_args: list[tuple[str, Arg]]
    prepare_args: list[tuple[str, Arg]]
    vector: dict[str, bool]  # into name -> is a 3-vector
    fields_read: set[str]
    fields_written: set[str]

    def local(self, name: str) -> str:
        """The generated name of this term's ``name`` (a sum, a constant, a prepared array)."""
        return f"t{self.index}_{name}"

    def args(self) -> list[tuple[str, Arg]]:
        """The parameters of all its functions."""
        return [*self.pair_args, *self.finish_args, *self.prepare_args]


def has_field(name: str, comp: Any, particles: Any) -> bool:
    """Whether ``comp`` may see field ``name`` and the particles have it (or, for an optional
    read, the field read in its place)."""
    if name not in component_fields(comp):
        return False
    alt = getattr(comp, "optional_reads", {}).get(name)
    return name in particles.fields or (alt is not None and alt in particles.fields)


def field_array(
    fields: Mapping[str, np.ndarray], name: str, bound: Sequence[BoundTerm]
) -> np.ndarray:
    """The array of field ``name``, or of the field that an optional read of one of the terms'
    components takes in its place."""
    arr = fields.get(name)
    if arr is None:
        for b in bound:
            alt = getattr(b.term.owner, "optional_reads", {}).get(name)
            if alt is not None and alt in fields:
                return fields[alt]
        raise PairTermError(f"field {name!r} is not allocated")
    return arr


def bind(term: PairTerm, index: int, particles: Any, constants: Mapping[str, Any]) -> BoundTerm:
    """Resolve the names of a term's functions; refuse what cannot be composed."""
    b = _Binder(term, particles, constants)
    if not is_jit_function(term.pair):
        raise PairTermError(f"{b.who}: pair function {b.fname}() must be a numba @njit function")
    vector = b.targets()
    pair_args = b.resolve(term.pair, (), f"pair function {b.fname}()", arrays=False)
    prepare_args = b.prepare_args()
    finish_args = b.finish_args()
    b.mirror_weight()
    written = {n for n in term.into if n in particles.fields}
    if term.finish is not None:
        written |= set(term.owner.writes) & {a for a, k in finish_args if k is Arg.FIELD}
    return BoundTerm(term, index, pair_args, finish_args, prepare_args, vector, b.reads, written)


class _Binder:
    """The resolution of one term's names; collects the fields they read."""

    def __init__(self, term: PairTerm, particles: Any, constants: Mapping[str, Any]):
        self.term = term
        self.comp = term.owner
        self.particles = particles
        self.constants = constants
        self.who = owner_name(self.comp)
        self.fname = getattr(getattr(term.pair, "py_func", term.pair), "__name__", "pair")
        self.reads: set[str] = set()

    def targets(self) -> dict[str, bool]:
        """Check where the sums go; for each name in ``into``, whether it is a 3-vector."""
        term, fields = self.term, self.particles.fields
        writes = set(self.comp.writes)
        vector: dict[str, bool] = {}
        for name in term.into:
            if name in fields:
                if name not in writes:
                    raise PairTermError(
                        f"{self.who}: pair term {self.fname}() writes field {name!r}, which the "
                        "component does not declare in `writes` (it writes: "
                        f"{', '.join(sorted(writes)) or 'nothing'})"
                    )
                vector[name] = fields[name].ndim == 2
            elif term.finish is None:
                raise PairTermError(
                    f"{self.who}: pair term {self.fname}() sums into {name!r}, which is not an "
                    "allocated field; give a `finish` function for local sums"
                )
            else:
                vector[name] = name in term.vectors
        return vector

    def resolve(
        self, fn: Callable, sums: Iterable[str], what: str, arrays: bool
    ) -> list[tuple[str, Arg]]:
        """The kinds of the parameters of a pair (``arrays=False``) or finish function."""
        return [(p, self._kind(p, sums, what, arrays)) for p in parameters(fn)]

    def _kind(self, p: str, sums: Iterable[str], what: str, arrays: bool) -> Arg:
        if p in sums:
            return Arg.SUM
        if p in self.constants:  # a constant may stand in for a pair quantity (eta2)
            return Arg.CONST
        if p in CONTEXT_NAMES:
            if p == "vij":
                if "v" not in self.particles.fields:
                    raise PairTermError(
                        f"{self.who}: {what} asks for 'vij' but the particles "
                        "have no velocity field 'v'"
                    )
                self.reads.add("v")
            if p in ("vol_i", "vol_j"):
                self.reads.update(("m", "rho"))
            return Arg.CONTEXT
        if p[-2:] in ("_i", "_j") and p[:-2] in self.term.prepared:
            return Arg.PREPARED
        if p[-2:] in ("_i", "_j") and has_field(p[:-2], self.comp, self.particles):
            self.reads.add(p[:-2])
            return Arg.VALUE
        if arrays and has_field(p, self.comp, self.particles):
            self.reads.add(p)
            return Arg.FIELD
        known = sorted(component_fields(self.comp) & set(self.particles.fields))
        hint = (
            ""
            if arrays
            else "; a pair function gets field values as <field>_i / <field>_j, never whole arrays"
        )
        raise PairTermError(
            f"{self.who}: {what} asks for {p!r}, which is neither a pair quantity "
            f"({', '.join(CONTEXT_NAMES)}), a field the component declares and the "
            f"particles have ({', '.join(known) or 'none'}), nor one of its constants "
            f"({', '.join(sorted(self.constants)) or 'none'}){hint}"
        )

    def mirror_weight(self) -> None:
        """Check the field a mirrored term weighs its mirrored value by (``mirror_weight``)."""
        w = self.term.mirror_weight
        if self.term.mirror is None:
            return
        if w == "vol":
            self.reads.update(("m", "rho"))
        elif has_field(w, self.comp, self.particles):
            self.reads.add(w)
        else:
            raise PairTermError(
                f"{self.who}: pair term {self.fname}() mirrors by {w!r} "
                "(`mirror_weight`), which is neither 'vol' nor a field the component "
                "declares and the particles have"
            )

    def prepare_args(self) -> list[tuple[str, Arg]]:
        """The parameters of the term's prepare function: constants and field values."""
        prepare = self.term.prepare
        if prepare is None:
            return []
        if not is_jit_function(prepare) or not self.term.prepared:
            raise PairTermError(
                f"{self.who}: `prepare` of {self.fname}() must be a numba @njit "
                "function and `prepared` must name what it returns"
            )
        out = []
        for p in parameters(prepare):
            if p in self.constants:
                out.append((p, Arg.CONST))
            elif has_field(p, self.comp, self.particles):
                self.reads.add(p)
                out.append((p, Arg.VALUE))
            else:
                raise PairTermError(
                    f"{self.who}: the prepare function of {self.fname}() asks "
                    f"for {p!r}, which is neither a field the component "
                    "declares nor one of its constants"
                )
        return out

    def finish_args(self) -> list[tuple[str, Arg]]:
        """The parameters of the term's finish function, which must take ``i``."""
        finish = self.term.finish
        if finish is None:
            return []
        if not is_jit_function(finish):
            raise PairTermError(
                f"{self.who}: finish function of {self.fname}() must be a numba @njit function"
            )
        args = self.resolve(finish, self.term.into, "its finish function", arrays=True)
        if not any(a == "i" for a, _ in args):
            raise PairTermError(f"{self.who}: the finish function of {self.fname}() must take `i`")
        return args
