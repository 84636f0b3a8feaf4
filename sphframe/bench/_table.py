"""Helpers shared by the benchmarks: test clouds, timing after warm-up, the tables.

Timings are wall-clock (:func:`time.perf_counter`) after one untimed warm-up call (which also
triggers numba's compilation or cache load); the tables report the best and the median of
``--repeat`` timed calls. On a shared machine the best is the better estimate of the cost and
the spread between the two shows the noise.

A benchmark fills :class:`Report` tables row by row, each row with its raw values (numbers in
SI units, keyed by column) and the text shown; :meth:`Report.emit` prints them as rich tables,
or with ``--json`` as one JSON document on stdout (non-finite numbers as null), with what else
the benchmark has to say on stderr::

    {"bench": "dam_break", "argv": [...], "machine": {...},
     "tables": [{"name": "throughput", "title": ..., "caption": ...,
                 "columns": [{"key": "n", "header": "n (column)", "unit": ""}, ...],
                 "rows": [{"n": 34, ...}, ...]}, ...]}
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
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


def machine_info() -> dict[str, Any]:
    """Thread and core counts, load and versions (the header of every table)."""
    import numba

    usable: int | None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        usable = os.cpu_count()
    return {
        "numba": numba.__version__,
        "numba_threads": numba.get_num_threads(),
        "threading_layer": numba.threading_layer() if _layer_ready() else None,
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def machine_line() -> str:
    """Thread and core counts, for the header of every table."""
    m = machine_info()
    load = f", load average {m['load_average']:.2f}" if m["load_average"] is not None else ""
    return (
        f"numba {m['numba']}: {m['numba_threads']} threads "
        f"({m['threading_layer'] or 'layer not started'}); "
        f"machine: {m['cores']} cores ({m['usable_cores']} usable){load}; "
        f"python {m['python']}, numpy {m['numpy']}"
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


@dataclass
class Column:
    """A column of a :class:`BenchTable`: the row key, the header shown, how it is justified
    and the unit of its raw values (``""`` for a count or a label)."""

    key: str
    header: str
    justify: JustifyMethod = "right"
    unit: str = ""


class BenchTable:
    """A rich table whose rows also keep their raw values, for ``--json``."""

    def __init__(self, name: str, title: str, columns: list[Column], caption: str | None = None):
        self.name, self.title, self.caption = name, title, caption
        self.columns = columns
        self.rows: list[dict[str, Any]] = []
        self.rich = table(title, [(c.header, c.justify) for c in columns], caption)

    def add_row(self, values: dict[str, Any], cells: list[str]) -> None:
        """``values``: the raw value of each column key; ``cells``: the text of each column."""
        keys = [c.key for c in self.columns]
        if sorted(values) != sorted(keys) or len(cells) != len(keys):
            raise ValueError(f"row of {self.name!r}: keys {sorted(values)} for columns {keys}")
        self.rows.append({k: values[k] for k in keys})
        self.rich.add_row(*cells)

    def add_section(self) -> None:
        self.rich.add_section()

    def data(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "title": self.title,
            "caption": self.caption,
            "columns": [{"key": c.key, "header": c.header, "unit": c.unit} for c in self.columns],
            "rows": self.rows,
        }


@dataclass
class Report:
    """The tables of one benchmark run, printed as rich tables or as JSON."""

    bench: str
    as_json: bool = False
    tables: list[BenchTable] = field(default_factory=list)
    #: warnings about the figures (an unsteady machine), printed after the tables: on stderr
    #: with ``--json``, so that stdout stays the document; also in it, under "notes"
    notes: list[str] = field(default_factory=list)

    def add(self, t: BenchTable) -> BenchTable:
        self.tables.append(t)
        return t

    def data(self) -> dict[str, Any]:
        import sys

        from sphframe.io.manifest import jsonable

        return jsonable(
            {
                "bench": self.bench,
                "argv": sys.argv[1:],
                "machine": machine_info(),
                "tables": [t.data() for t in self.tables],
                "notes": list(self.notes),
            }
        )

    def emit(self) -> None:
        """Rich tables on stdout; with ``as_json``, the JSON document on stdout instead."""
        if self.as_json:
            import json
            import sys

            json.dump(self.data(), sys.stdout, indent=1, allow_nan=False)
            sys.stdout.write("\n")
            sys.stdout.flush()
            for note in self.notes:
                print(f"warning: {note}", file=sys.stderr)
            return
        con = console()
        con.print(machine_line())
        for t in self.tables:
            con.print(t.rich)
        for note in self.notes:
            con.print(f"[yellow]warning:[/] {note}", highlight=False)
