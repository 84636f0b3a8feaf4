"""Declared particle fields: what a component adds to the particle set, and how it evolves.

An equation or boundary lists the fields it introduces in ``fields`` (a tuple of
:class:`FieldSpec`); the solver allocates every declared field that the composition uses and
integrates every declared field whose rate some component writes. There is no closed table of
field names: a third-party equation that declares ``c`` with rate ``dc`` gets ``c`` allocated
and integrated like the density.

Two components may declare the same field (the continuity equation and summation density both
declare ``rho``) as long as the declarations agree on components and unit and do not name two
different rates; otherwise the composition is refused before the run, naming both.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["FieldSpec", "CORE_FIELDS", "FieldConflict", "merge_fields", "rate_spec"]


@dataclass(frozen=True)
class FieldSpec:
    """One particle field.

    ``vector``: one component per spatial dimension (else a scalar); ``unit``: SI unit as text;
    ``initial``: value given to particles the scene does not set; ``rate``: name of the field
    that is its time derivative (``"drho"`` for ``rho``), for an evolved field.
    """

    name: str
    vector: bool = False
    unit: str = "-"
    initial: float = 0.0
    rate: str | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"field name {self.name!r} is not an identifier")
        if self.rate is not None and (not self.rate.isidentifier() or self.rate == self.name):
            raise ValueError(f"field {self.name!r}: rate {self.rate!r} is not a valid field name")

    def shape(self, n: int, dim: int) -> tuple[int, ...]:
        return (n, dim) if self.vector else (n,)


#: fields every particle set has: positions (evolved by the velocity when something moves
#: them) and masses
CORE_FIELDS = (
    FieldSpec("x", vector=True, unit="m", rate="v", description="position"),
    FieldSpec("m", unit="kg", description="mass"),
)


def rate_spec(spec: FieldSpec) -> FieldSpec:
    """The declaration implied for the rate of an evolved field (same components, unit/s)."""
    assert spec.rate is not None, f"{spec.name!r} is an evolved field (it names its rate)"
    return FieldSpec(
        spec.rate, vector=spec.vector, unit=f"({spec.unit})/s", description=f"rate of {spec.name}"
    )


class FieldConflict(ValueError):
    """Two components declare the same field incompatibly."""


def _owner(comp: Any) -> str:
    group = getattr(comp, "group", "component")
    label = {"equations": "equation", "boundaries": "boundary"}.get(group, group)
    return f"{label} {getattr(comp, 'kind', type(comp).__name__)!r}"


def merge_fields(components: Iterable[Any]) -> tuple[dict[str, FieldSpec], dict[str, str]]:
    """All declarations of the composition (core fields first), merged by name.

    Returns ``(specs, declared_by)``. A rate named by an evolved field is declared implicitly.
    Raises :class:`FieldConflict` naming both components for incompatible declarations.
    """
    specs: dict[str, FieldSpec] = {}
    owner: dict[str, str] = {}

    def add(spec: FieldSpec, who: str) -> None:
        old = specs.get(spec.name)
        if old is None:
            specs[spec.name], owner[spec.name] = spec, who
            return
        problems = []
        if old.vector != spec.vector:
            problems.append("a vector" if old.vector else "a scalar")
        if old.unit != spec.unit:
            problems.append(f"unit {old.unit!r} vs {spec.unit!r}")
        if old.rate and spec.rate and old.rate != spec.rate:
            problems.append(f"rate {old.rate!r} vs {spec.rate!r}")
        if problems:
            raise FieldConflict(
                f"field {spec.name!r} is declared incompatibly by {owner[spec.name]} and {who}: "
                + "; ".join(problems)
            )
        if spec.rate and not old.rate:  # one declares it evolved: it is
            specs[spec.name] = FieldSpec(
                old.name, old.vector, old.unit, old.initial, spec.rate, old.description
            )

    for spec in CORE_FIELDS:
        add(spec, "sphframe (core field)")
    for comp in components:
        for spec in getattr(comp, "fields", ()):
            add(spec, _owner(comp))
    for spec in list(specs.values()):
        if spec.rate and spec.rate not in specs and spec.name != "x":
            add(rate_spec(spec), owner[spec.name])
    return specs, owner
