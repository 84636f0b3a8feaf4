r"""The pair-term contract: what an equation (or boundary) declares to sum over neighbours.

An equation (or boundary) that sums over neighbours does not write a loop. It returns
:class:`PairTerm` objects from ``pair_terms(state)``: a small ``@numba.njit`` function that gives
the contribution of one pair (i, j), plus where the contributions go.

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

A term with ``per_pair=True`` keeps each pair's value instead of summing it: the value of the
pair (i, ``indices[kk]``) is stored at the pair's slot ``kk`` of the neighbour list, into an
array with one entry per listed pair (:func:`sphframe.ops.run.run_terms` allocates one for an
output of kind ``"pairs"``). With the list's ``offsets`` and ``indices`` that array is a sparse
matrix in CSR form: the coefficients of a linear operator (the diffusion equation's, for the
implicit integrators), assembled by a generated loop from the same pair weight as its rate.
Slots the loop skips keep their value (the pair (i, i) without ``include_self``, pairs beyond
the support); such a term gives scalars, and has no ``finish``.

Each pair once
-------------
The framework's loops visit each pair of free particles once (the *half loop*,
:mod:`sphframe.compile.fusion.codegen`): the pair quantities are computed for (i, j) with
i < j, and the value of the pair (j, i) is added to j's sums in the same visit. A term says how
that value follows from the value of (i, j) with ``mirror``:

- ``mirror=-1`` or ``+1``: :math:`c_{ji} = \pm (q_i / q_j)\,c_{ij}`, with :math:`q` the field
  ``mirror_weight`` (the mass ``m`` by default, or ``"vol"`` for the volume :math:`m/\rho`).
  The symmetric pressure gradient is antisymmetric in this sense (``-1``: :math:`m_i` instead
  of :math:`m_j`, and :math:`\nabla_j W_{ji} = -\nabla_i W_{ij}`), Monaghan's continuity
  symmetric (``+1``). Its pair function is called once per pair. A term with several
  names in ``into`` may give one sign per name, ``mirror=(-1, 1)``: delta-SPH's density
  diffusion sums the odd and the even part of its hydrostatic correction apart, so that
  each is mirrored exactly.
- ``mirror=None`` (the default): nothing is assumed; the loop calls the pair function a second
  time with i and j exchanged (``xij``, ``gradW`` and ``vij`` negated, ``<f>_i`` and
  ``<f>_j`` exchanged, ``j_free`` True). Any term is correct so; a declared mirror saves the
  second call. A wrong declaration gives wrong physics: ``tests/unit/test_half_loop.py`` checks
  every declared mirror of sphframe's plugins against the exchanged call.

Pairs with a wall or fixed particle are visited from the free side only, as before.

No term knows another: continuity, delta-SPH, artificial viscosity, momentum and a third-party
passive scalar each give their own term, and the framework fuses them into one pass.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "CONTEXT_NAMES",
    "PairTerm",
    "PairTermError",
    "component_fields",
    "is_jit_function",
    "owner_name",
    "parameters",
]

#: pair quantities a pair function may ask for by name
CONTEXT_NAMES = (
    "i",
    "j",
    "xij",
    "r2",
    "r",
    "W",
    "F",
    "gradW",
    "vij",
    "vol_i",
    "vol_j",
    "h",
    "eta2",
    "dim",
    "j_free",
)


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
    #: a function of the solver state (whatever state the loop is called with: the
    #: simulation's, or the operators' stand-in) returning the mapping
    constants: Mapping[str, Any] | Callable[[Any], Mapping[str, Any]] = field(default_factory=dict)
    #: optional njit function of one particle's field values (by field name) and constants,
    #: returning per-particle quantities named ``prepared``, computed once per particle per
    #: evaluation and offered to ``pair`` as ``<name>_i`` / ``<name>_j`` (e.g. p/rho^2)
    prepare: Callable | None = None
    prepared: tuple[str, ...] = ()
    #: sum over the free (integrated) neighbours only: the loop skips the others before any
    #: pair quantity is computed (a wall's extrapolation from the fluid)
    free_neighbours_only: bool = False
    #: store each pair's value at its slot of the neighbour list instead of summing over the
    #: row (the names in ``into`` are then arrays of one entry per listed pair; see the module
    #: docstring): the coefficients of a sparse operator
    per_pair: bool = False
    #: c_ji = mirror * (q_i / q_j) * c_ij with q the field ``mirror_weight`` ("vol": m/rho):
    #: the half loop then adds the mirrored value to j instead of calling ``pair`` again
    mirror: int | tuple[int, ...] | None = None
    mirror_weight: str = "m"
    #: the component that owns the term (set by the framework)
    owner: Any = None

    def __post_init__(self):
        if isinstance(self.into, str):
            object.__setattr__(self, "into", (self.into,))
        if not self.into:
            raise ValueError("a pair term needs at least one name in `into`")
        if self.per_pair and (self.finish is not None or self.assign or self.vectors):
            raise ValueError(
                "a per-pair term stores scalars, one per pair: no `finish`, `assign` or `vectors`"
            )
        signs = self.mirror if isinstance(self.mirror, tuple) else (self.mirror,)
        if self.mirror is not None and (
            any(s not in (1, -1) for s in signs)
            or (isinstance(self.mirror, tuple) and len(signs) != len(self.into))
        ):
            raise ValueError(
                f"`mirror` is +1, -1, None, or one of +1 and -1 for each name in `into` "
                f"{self.into}, not {self.mirror!r}"
            )
        if self.mirror is not None and self.per_pair:
            raise ValueError("a per-pair term stores each pair's own value: no `mirror`")

    def mirror_signs(self) -> tuple[int, ...]:
        """The mirror's sign for each name in ``into`` (a mirrored term only)."""
        assert self.mirror is not None, "only a mirrored term has signs"
        if isinstance(self.mirror, tuple):
            return self.mirror
        return (self.mirror,) * len(self.into)

    def constants_for(self, state: Any) -> Mapping[str, Any]:
        c = self.constants
        return dict(c(state)) if callable(c) else dict(c)


def owner_name(comp: Any) -> str:
    """How messages name a term's component: ``equation 'momentum'``, ``boundary 'adami'``."""
    group = getattr(comp, "group", "")
    label = {"equations": "equation", "boundaries": "boundary"}.get(group, "component")
    return f"{label} {getattr(comp, 'kind', type(comp).__name__)!r}"


def component_fields(comp: Any) -> set[str]:
    """The fields a component may see: those it reads, writes or declares."""
    return {*comp.reads, *comp.writes, *(s.name for s in getattr(comp, "fields", ()))} | set(
        getattr(comp, "optional_reads", {})
    )


def parameters(fn: Callable) -> list[str]:
    """The parameter names of a (numba-compiled) function, in order."""
    py = getattr(fn, "py_func", fn)
    return list(inspect.signature(py).parameters)


def is_jit_function(v: Any) -> bool:
    """Whether ``v`` is a numba-compiled function (a dispatcher with its ``py_func``)."""
    return hasattr(v, "py_func") and callable(v)
