r"""``sphframe bench gauges``: what one sample of each gauge kind costs, next to a step's work.

The dam break (2D, cubic spline) at the particle counts ``--sizes`` (about 2,000 and 20,000 by
default; :func:`sphframe.bench.dam_break.resolution_for` picks the column resolution), set up
and advanced 20 steps so the column is moving; then, on that state, the best and median of
``--repeat`` samples of each gauge kind (after a warm-up sample, which also compiles the force
gauge's pair loop): a ``probe`` at one point (its k-d tree of the fluid built in each sample, as
at every sampling step), a ``height`` line at x = a/2 (its Δx/4 points up the tank), the
``front`` and the ``force`` on the right wall. The last column compares with one rate
evaluation (the pair loops of one right-hand side, at least one per step). A gauge sampled
every k steps costs the run that sample time over k steps. Prints a table; asserts nothing.
"""

from __future__ import annotations

import argparse

from sphframe.bench import _table

DEFAULT_SIZES = [2000, 20000]


def main(args: argparse.Namespace) -> int:
    from sphframe.bench.dam_break import resolution_for
    from sphframe.solver.simulation import Simulation

    sizes = args.sizes or DEFAULT_SIZES
    C = _table.Column
    report = _table.Report("gauges", as_json=bool(getattr(args, "json", False)))
    t = report.add(
        _table.BenchTable(
            "samples",
            "one gauge sample on the 2D dam break (cubic spline, h = 1.3 dx), after 20 steps",
            [
                C("particles", "particles"),
                C("n", "n"),
                C("what", "what", "left"),
                C("best_s", "best [ms]", unit="s"),
                C("median_s", "median [ms]", unit="s"),
                C("per_rate_evaluation", "/ rate evaluation"),
            ],
            caption=f"best and median of {args.repeat} samples after one warm-up sample",
        )
    )
    for target in sizes:
        n = resolution_for(target, 2)
        a = 0.05715
        cfg = {
            "scene": {"kind": "dam_break", "n": n},
            "gauges": [
                {"kind": "probe", "name": "probe", "point": [a / 2, a / 4], "every": 1.0},
                {"kind": "height", "name": "height", "position": [a / 2], "every": 1.0},
                {"kind": "front", "name": "front", "every": 1.0},
                {"kind": "force", "name": "force", "part": "right", "every": 1.0},
            ],
        }
        sim = Simulation.from_config(cfg)
        st = sim.setup()
        for _ in range(20):
            sim.step()
        record = sim.gauges
        assert record is not None, "the config has gauges"
        rates = _table.timeit(sim.compute_rates, args.repeat)
        rows = [("rate evaluation", rates)]
        for g in record.gauges:

            def sample(g=g, record=record, st=st):
                record._tree = None  # built anew, as at each sampling step
                return record.measure(g, st)

            rows.append((g.kind, _table.timeit(sample, args.repeat)))
        for what, tm in rows:
            t.add_row(
                {
                    "particles": st.particles.n,
                    "n": n,
                    "what": what,
                    "best_s": tm.best,
                    "median_s": tm.median,
                    "per_rate_evaluation": tm.best / rates.best,
                },
                [
                    f"{st.particles.n:,}",
                    str(n),
                    what,
                    _table.ms(tm.best),
                    _table.ms(tm.median),
                    f"{tm.best / rates.best:.2g}",
                ],
            )
    report.emit()
    return 0
