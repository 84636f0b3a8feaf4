"""Benchmarks behind ``sphframe bench``: each prints a table, none asserts a timing."""

from __future__ import annotations

import argparse

BENCHES = {
    "neighbours": "sphframe.bench.neighbours",
    "density": "sphframe.bench.density",
    "dam_break": "sphframe.bench.dam_break",
    "gauges": "sphframe.bench.gauges",
}


def add_bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("which", choices=list(BENCHES), help="what to time")
    p.add_argument(
        "--sizes",
        type=lambda s: [int(float(v)) for v in s.split(",")],
        default=None,
        help="comma-separated particle counts (default depends on the benchmark)",
    )
    p.add_argument("--repeat", type=int, default=5, help="timed repetitions after warm-up")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    p.add_argument(
        "--steps", type=int, default=None, help="time steps timed per size (dam_break; default 200)"
    )
    p.add_argument(
        "--add-equation",
        dest="add_equations",
        action="append",
        default=[],
        metavar="KIND",
        help="dam_break: also time the scene's equations plus this "
        "one (default parameters; repeatable), next to the defaults",
    )
    p.add_argument(
        "--front",
        action="store_true",
        help="dam_break: also run each size to T = 3 and report its front error "
        "against Martin & Moyce (slow at large sizes)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="dam_break: override a setting of every configuration timed (as in "
        "`sphframe run`), e.g. --set neighbour_search.reorder=1",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print the tables as one JSON document on stdout (raw values in SI units, "
        "null for none), anything else on stderr",
    )
    p.add_argument(
        "--dim",
        type=int,
        choices=(2, 3),
        default=2,
        help="spatial dimension (dam_break: 3 = the column a x 2a x w, w = a/2, "
        "walls across the depth)",
    )


def run_benchmark(args: argparse.Namespace) -> int:
    import importlib

    if args.threads:
        import numba

        numba.set_num_threads(args.threads)
    mod = importlib.import_module(BENCHES[args.which])
    return int(mod.main(args) or 0)
