"""Helpers shared by the benchmarks: test clouds, timing after warm-up, rich tables.

Timings are wall-clock (:func:`time.perf_counter`) after one untimed warm-up call (which also
triggers numba's compilation or cache load); the tables report the best and the median of
``--repeat`` timed calls. On a shared machine the best is the better estimate of the cost and
the spread between the two shows the noise.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rich.console import JustifyMethod

#: radius / spacing for about 21 neighbours per particle in 2D: pi * 2.6^2 = 21.2
RADIUS_OVER_DX = 2.6


@dataclass
class Timing:
    """Best and median of the timed calls [s], and the last call's result."""

    best: float
    median: float
    runs: int
    result: Any = None


def timeit(fn: Callable[[], Any], repeat: int, warmup: int = 1) -> Timing:
    """Call ``fn`` ``warmup`` times untimed, then ``repeat`` times timed."""
    for _ in range(max(0, warmup)):
        result = fn()
    times = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return Timing(min(times), statistics.median(times), len(times), result)


def jittered_lattice(
    n: int, dim: int = 2, jitter: float = 0.1, seed: int = 0
) -> tuple[np.ndarray, float]:
    """About ``n`` points on a square lattice of spacing dx in the unit box, each moved by up to
    ``jitter * dx`` along every axis; returns ``(x, dx)`` (``len(x)`` is a perfect power)."""
    side = max(1, int(round(n ** (1.0 / dim))))
    dx = 1.0 / side
    axes = [np.arange(side, dtype=np.float64) for _ in range(dim)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    rng = np.random.default_rng(seed)
    x = (grid + 0.5 + rng.uniform(-jitter, jitter, grid.shape)) * dx
    return np.ascontiguousarray(x), dx


def machine_line() -> str:
    """Thread and core counts, for the header of every table."""
    import numba

    usable: int | None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        usable = os.cpu_count()
    load = ""
    if hasattr(os, "getloadavg"):
        load = f", load average {os.getloadavg()[0]:.2f}"
    return (
        f"numba {numba.__version__}: {numba.get_num_threads()} threads "
        f"({numba.threading_layer() if _layer_ready() else 'layer not started'}); "
        f"machine: {os.cpu_count()} cores ({usable} usable){load}; "
        f"python {platform.python_version()}, numpy {np.__version__}"
    )


def _layer_ready() -> bool:
    import numba

    try:
        numba.threading_layer()
    except ValueError:
        return False
    return True


def console():
    """A rich console; 120 columns when the output is not a terminal (a pipe or a log), so the
    tables are not squeezed to the default 80."""
    from rich.console import Console

    con = Console()
    return con if con.is_terminal else Console(width=120)


def table(title: str, columns: list[tuple[str, JustifyMethod]], caption: str | None = None):
    """A rich table; ``columns`` are ``(header, justify)``."""
    from rich.table import Table

    t = Table(title=title, caption=caption, caption_justify="left")
    for name, justify in columns:
        t.add_column(name, justify=justify)
    return t


def ms(seconds: float) -> str:
    """Milliseconds with three significant figures."""
    return f"{seconds * 1e3:.3g}"


def rate(per_second: float) -> str:
    """A rate in engineering notation, e.g. ``4.5e+08``."""
    return f"{per_second:.2e}"
