r"""``sphframe bench density``: a fused summation-density pass over a CSR list.

.. math::
    \rho_i = \sum_j m_j W(|\mathbf{x}_i - \mathbf{x}_j|, h)

with the cubic spline (``cubic_spline``, h = 1.3 dx, support 2h = 2.6 dx: about 21 neighbours
per particle) compiled into :func:`sphframe.ops.density.summation_density`, over the
``cell_list`` list of a 2D jittered lattice of 10^4, 10^5 and 10^6 particles (``--sizes``).
Each size is timed with all numba threads and with one; pair evaluations/s counts the entries
of the list per second. The list is built once, outside the timing. The median of
:math:`\rho/\rho_0` (about 1, the lattice error of the kernel) checks that the pass did the
work. Prints a table; asserts nothing.
"""

from __future__ import annotations

import argparse
import functools

import numba
import numpy as np

from sphframe import registry
from sphframe.bench import _table

DEFAULT_SIZES = [10**4, 10**5, 10**6]
RHO0 = 1000.0


def main(args: argparse.Namespace) -> int:
    from sphframe.ops.density import summation_density

    sizes = args.sizes or DEFAULT_SIZES
    C = _table.Column
    report = _table.Report("density", as_json=bool(getattr(args, "json", False)))
    threads = numba.get_num_threads()
    kernel = registry.get("kernels", "cubic_spline")()  # type: ignore[call-arg]  # a registered plugin declares its kind
    search = registry.get("neighbour_search", "cell_list")()  # type: ignore[call-arg]  # a registered plugin declares its kind
    t = report.add(
        _table.BenchTable(
            "density",
            "summation density, cubic spline compiled in, CSR list from cell_list (2D lattice)",
            [
                C("threads", "threads"),
                C("particles", "N"),
                C("pairs_per_particle", "pairs/particle"),
                C("best_s", "best [ms]", unit="s"),
                C("median_s", "median [ms]", unit="s"),
                C("pair_evaluations_per_s", "pair evals/s", unit="1/s"),
                C("speed_up", "speed-up"),
                C("median_rho_over_rho0", "median rho/rho0"),
            ],
            caption=(
                f"best and median of {args.repeat} passes after one warm-up pass "
                f"(h = {kernel.h_factor} dx); the list is built once, untimed."
            ),
        )
    )
    for n in sizes:
        x, dx = _table.jittered_lattice(n, 2)
        ck = kernel.compiled(kernel.h_factor * dx, 2)
        nl = search.build(x, ck.radius)
        m = np.full(x.shape[0], RHO0 * dx * dx)
        serial = None
        for nthreads in sorted({threads, 1}):
            numba.set_num_threads(nthreads)
            try:
                tm = _table.timeit(functools.partial(summation_density, ck, x, m, nl), args.repeat)
            finally:
                numba.set_num_threads(threads)
            if serial is None:
                serial = tm.best
            med = float(np.median(tm.result) / RHO0)
            t.add_row(
                {
                    "threads": nthreads,
                    "particles": int(x.shape[0]),
                    "pairs_per_particle": nl.n_pairs / x.shape[0],
                    "best_s": tm.best,
                    "median_s": tm.median,
                    "pair_evaluations_per_s": nl.n_pairs / tm.best,
                    "speed_up": serial / tm.best,
                    "median_rho_over_rho0": med,
                },
                [
                    str(nthreads),
                    f"{x.shape[0]:,}",
                    f"{nl.n_pairs / x.shape[0]:.2f}",
                    _table.ms(tm.best),
                    _table.ms(tm.median),
                    _table.rate(nl.n_pairs / tm.best),
                    f"{serial / tm.best:.2f}x",
                    f"{med:.4f}",
                ],
            )
        t.add_section()
        del nl
    report.emit()
    return 0
