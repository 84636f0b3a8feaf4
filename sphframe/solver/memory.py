r"""The memory a run will take, estimated before anything is allocated, against what is free.

A run's memory is, to within the estimate's 25 %, linear in its particle count N: the fields
(8 bytes a component) with the solver's copies of the integrated ones, and the neighbour list
(an index per listed pair, with the slack the cell-list build keeps). Measured by the resident
set of a fresh process over set-up and three steps, less that of a tiny run of the same
composition (``sphframe bench dam_break`` reports the same quantity as "peak MB"), on the
dam break with Wendland C2 (December 2026, this repository):

=====  ========  ==========  ==========  ============
dim    h / dx    neighbours  N           bytes / N
=====  ========  ==========  ==========  ============
2      1.3       20          317,517     479
2      2.0       44          321,964     790
3      1.3       80          419,582     1,020
3      1.8       178         322,256     2,185
=====  ========  ==========  ==========  ============

so :data:`BYTES_BASE` + :data:`BYTES_PER_NEIGHBOUR` × (neighbours on the lattice) per
particle, a fit rounded up: it over-estimates the four measurements by 2 %, 1 %, 17 % and 2 %.
The fluid pair loop visits each pair once and keeps every particle's sums in one array while
it does (:mod:`sphframe.compile.fusion.codegen`, *The half loop*): 6 sums in 2D, 8 in 3D, 48
and 64 bytes a particle, measured as such (2D at h = 1.3 dx: 431 bytes a particle before,
3D at 1.8 dx: 2,116), and included in :data:`BYTES_BASE`.

What is free is the smallest of the memory the kernel reports available (``MemAvailable``),
a control group's limit less its usage, and the address-space limit (``ulimit -v``) less the
process's current size, over :data:`ADDRESS_SPACE_FACTOR`.
"""

from __future__ import annotations

import math
import os
import resource
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: bytes per particle besides its neighbours, by dimension (see the module's table; 1D, not
#: measured again, has 32 added for a half loop of four sums)
BYTES_BASE = {1: 182.0, 2: 228.0, 3: 354.0}
#: bytes per listed neighbour of a particle, by dimension
BYTES_PER_NEIGHBOUR = {1: 13.0, 2: 13.0, 3: 10.5}
#: a run's address space (what ``ulimit -v`` limits) over its resident memory (what the
#: estimate is of): 520 against 418 bytes a particle at 740k particles in 2D, and a 2D dam
#: break estimated at 3.34 GiB failed to allocate under a 3.35 GiB address-space limit
ADDRESS_SPACE_FACTOR = 1.25
#: the largest resolution suggested takes at most this fraction of the free memory (the
#: estimate's spread, and what the process holds besides the run)
FIT_FRACTION = 0.8
#: warn when a run would take more than this fraction of the free memory
WARN_FRACTION = 0.5


def bytes_per_particle(dim: int, neighbours: int) -> float:
    """The estimated bytes a particle takes with ``neighbours`` in its kernel support."""
    return BYTES_BASE[dim] + BYTES_PER_NEIGHBOUR[dim] * neighbours


@dataclass(frozen=True)
class Available:
    """Free memory in bytes, and what limits it (for the message)."""

    bytes: float
    limit: str


def _meminfo_available(path: Path = Path("/proc/meminfo")) -> float | None:
    try:
        for line in path.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _cgroup_available(root: Path = Path("/sys/fs/cgroup")) -> float | None:
    try:
        limit = (root / "memory.max").read_text().strip()
        if limit == "max":
            return None
        return float(limit) - float((root / "memory.current").read_text())
    except (OSError, ValueError):
        return None


def _address_space_available() -> float | None:
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return None
    try:
        with open("/proc/self/statm") as f:
            size = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        size = 0
    # the estimate is of resident memory; the address space a run maps is larger
    return float(soft - size) / ADDRESS_SPACE_FACTOR


def available() -> Available | None:
    """The free memory this process can use, or None where nothing can be read."""
    found = [
        Available(b, limit)
        for b, limit in (
            (_meminfo_available(), "of the system's available memory"),
            (_cgroup_available(), "under the control group's memory limit"),
            (_address_space_available(), "under the address-space limit, ulimit -v"),
        )
        if b is not None
    ]
    return min(found, key=lambda a: a.bytes) if found else None


def gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


@dataclass(frozen=True)
class Estimate:
    """A run's estimated memory: ``particles`` at ``per_particle`` bytes each."""

    particles: int
    per_particle: float

    @property
    def bytes(self) -> float:
        return self.particles * self.per_particle


def largest_fitting(
    count: Callable[[int], int | None], lo: int, hi: int, per_particle: float, free: float
) -> int | None:
    """The largest resolution r in [lo, hi] whose ``count(r)`` particles fit in ``free``
    bytes (``count`` increasing in r), or None when not even ``lo`` fits."""

    def fits(r: int) -> bool:
        n = count(r)
        return n is not None and n * per_particle <= free

    if not fits(lo):
        return None
    while lo < hi:  # invariant: fits(lo)
        mid = (lo + hi + 1) // 2
        if fits(mid):
            lo = mid
        else:
            hi = mid - 1
    return lo


def resolution_bounds(scene: Any, name: str) -> tuple[int, int]:
    """The smallest value the scene's resolution field accepts, and its current value."""
    lo = 1
    for m in type(scene).model_fields[name].metadata:
        lo = max(lo, int(math.ceil(getattr(m, "ge", getattr(m, "gt", 0) + 1))))
    return lo, int(getattr(scene, name))
