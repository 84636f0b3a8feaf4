"""ParticleSet: structure-of-arrays particle storage with named, contiguous groups.

Only the fields that the composed equations, boundaries and scene need are allocated (the
diffusion scene has no velocity): the components declare their fields
(:class:`~sphframe.data.fields.FieldSpec`) and the solver allocates them with :meth:`allocate`.
Groups (``fluid``, ``wall``, ``dirichlet`` ...) are contiguous index ranges, so a loop over one
group is a loop over a slice.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.data.fields import FieldSpec


@dataclass
class ParticleSet:
    """Particle arrays. ``x`` has shape (n, dim); scalar fields have shape (n,)."""

    dim: int
    fields: dict[str, np.ndarray]
    groups: dict[str, slice] = field(default_factory=dict)
    #: the original index of each particle, once the particles have been reordered
    #: (:meth:`permute`); None while they are in the order they were built in
    _ids: np.ndarray | None = field(default=None, repr=False)

    @property
    def ids(self) -> np.ndarray:
        """Each particle's index in the set as built: row k of every field belongs to the
        particle built as row ``ids[k]``. The solver re-sorts the free particles into
        spatial order at neighbour rebuilds (``neighbour_search.reorder``); what follows a
        particle through a run (its initial position, a tracer) is looked up by id."""
        return np.arange(self.n) if self._ids is None else self._ids

    @property
    def reordered(self) -> bool:
        return self._ids is not None

    def permute(self, rows: slice, order: np.ndarray) -> None:
        """Reorder the particles of ``rows`` (a group's slice): new row ``rows.start + k``
        is old row ``rows.start + order[k]``. Every field and the ids follow, in place (the
        arrays stay the same objects: plugins may hold them)."""
        if self._ids is None:
            self._ids = np.arange(self.n)
        for arr in (*self.fields.values(), self._ids):
            arr[rows] = arr[rows][order]

    @property
    def n(self) -> int:
        return int(self.fields["x"].shape[0])

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.fields[name]
        except KeyError:
            raise KeyError(
                f"particle field {name!r} is not allocated "
                f"(present: {', '.join(sorted(self.fields))})"
            ) from None

    def __contains__(self, name: str) -> bool:
        return name in self.fields

    def allocate(self, spec: FieldSpec) -> np.ndarray:
        """The field declared by ``spec``: allocated with its initial value if absent; if the
        scene provided it, checked to have the declared shape."""
        shape = spec.shape(self.n, self.dim)
        have = self.fields.get(spec.name)
        if have is None:
            self.fields[spec.name] = np.full(shape, spec.initial, dtype=np.float64)
        elif have.shape != shape:
            kind = f"a vector ({self.dim} components)" if spec.vector else "a scalar"
            raise ValueError(f"declared {kind}, but the scene gives it shape {have.shape}")
        return self.fields[spec.name]

    def group(self, name: str) -> slice:
        return self.groups.get(name, slice(0, 0))

    def count(self, name: str) -> int:
        s = self.group(name)
        return max(0, s.stop - s.start)

    @classmethod
    def from_groups(cls, dim: int, parts: dict[str, dict[str, np.ndarray]]) -> ParticleSet:
        """Concatenate per-group field dicts (same field names in each) into one set."""
        names = None
        for g, f in parts.items():
            keys = set(f)
            if names is None:
                names = keys
            elif keys != names:
                raise ValueError(f"group {g!r} has fields {sorted(keys)}, expected {sorted(names)}")
        groups, start, fields = {}, 0, {}
        for g, f in parts.items():
            n = f["x"].shape[0]
            groups[g] = slice(start, start + n)
            start += n
        for name in names or ():
            fields[name] = np.ascontiguousarray(
                np.concatenate([np.asarray(parts[g][name], dtype=np.float64) for g in parts])
            )
        return cls(dim=dim, fields=fields, groups=groups)
