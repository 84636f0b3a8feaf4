"""``sphframe bench neighbours``: build time of the neighbour searches.

2D jittered lattices of 10^4, 10^5 and 10^6 particles (``--sizes``) with the search radius
r = 2.6 dx, about 21 neighbours per particle (pi 2.6^2 = 21.2, self included, fewer at the
edges). Each registered search that is timed builds the full CSR list: ``cell_list`` with all
numba threads and with one, ``kdtree`` at every size, and ``all_pairs`` (O(N^2)) only up to
10^4. Pairs/s counts the entries of the list (ordered pairs, self pairs included) per second of
build. Prints a table; asserts nothing.
"""

from __future__ import annotations

import argparse
import functools

import numba

from sphframe import registry
from sphframe.bench import _table

DEFAULT_SIZES = [10**4, 10**5, 10**6]
#: the all-pairs reference is timed only up to this many particles
ALL_PAIRS_MAX = 10**4


def _runs(n: int) -> list[tuple[str, str, int | None]]:
    """(row label, plugin name, threads or None for all) timed at n particles."""
    runs = [
        ("cell_list", "cell_list", None),
        ("cell_list (1 thread)", "cell_list", 1),
        ("kdtree", "kdtree", None),
    ]
    if n <= ALL_PAIRS_MAX:
        runs.append(("all_pairs", "all_pairs", None))
    return runs


def main(args: argparse.Namespace) -> int:
    sizes = args.sizes or DEFAULT_SIZES
    C = _table.Column
    report = _table.Report("neighbours", as_json=bool(getattr(args, "json", False)))
    threads = numba.get_num_threads()
    t = report.add(
        _table.BenchTable(
            "build",
            "neighbour search: full CSR build, 2D jittered lattice, r = 2.6 dx",
            [
                C("search", "search", "left"),
                C("particles", "N"),
                C("pairs_per_particle", "pairs/particle"),
                C("best_s", "best [ms]", unit="s"),
                C("median_s", "median [ms]", unit="s"),
                C("pairs_per_s", "pairs/s", unit="1/s"),
                C("vs_cell_list", "vs cell_list"),
                C("same_count", "same count", "center"),
            ],
            caption=(
                f"best and median of {args.repeat} builds after one warm-up build; pairs = "
                "entries of the CSR list. kdtree is scipy's cKDTree (single-threaded)."
            ),
        )
    )
    for n in sizes:
        x, dx = _table.jittered_lattice(n, 2)
        radius = _table.RADIUS_OVER_DX * dx
        base = None
        ref_pairs = None
        for label, name, nthreads in _runs(x.shape[0]):
            search = registry.get("neighbour_search", name)()  # type: ignore[call-arg]  # a registered plugin declares its kind
            numba.set_num_threads(nthreads or threads)
            try:
                tm = _table.timeit(functools.partial(search.build, x, radius), args.repeat)
            finally:
                numba.set_num_threads(threads)
            nl = tm.result
            pairs = nl.n_pairs
            if base is None:
                base, ref_pairs = tm.best, pairs
            t.add_row(
                {
                    "search": label,
                    "particles": int(x.shape[0]),
                    "pairs_per_particle": pairs / x.shape[0],
                    "best_s": tm.best,
                    "median_s": tm.median,
                    "pairs_per_s": pairs / tm.best,
                    "vs_cell_list": tm.best / base,
                    "same_count": pairs == ref_pairs,
                },
                [
                    label,
                    f"{x.shape[0]:,}",
                    f"{pairs / x.shape[0]:.2f}",
                    _table.ms(tm.best),
                    _table.ms(tm.median),
                    _table.rate(pairs / tm.best),
                    f"{tm.best / base:.2f}x",
                    "yes" if pairs == ref_pairs else "NO",
                ],
            )
            del nl, tm
        t.add_section()
    report.emit()
    return 0
