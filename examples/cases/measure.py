"""Measure two example cases against their references until the gauges can (their gauge
blocks are commented out until the gauges' schema is on main).

::

    python examples/cases/measure.py hydrostatic     # p at depths H/4, H/2, 3H/4 vs rho0 g d
    python examples/cases/measure.py koshizuka_oka   # the front vs the measured tip positions

* ``hydrostatic``: the pressure Shepard-interpolated from the fluid (as a probe gauge reads it)
  on the centre line at depths d = H/4, H/2, 3H/4 below the surface H of the compressed column
  (the rows of ``_tank.hydrostatic_rows``: 0.99513 m for H0 = 1 m, c0 = 10 sqrt(g H0)), after
  the run (t_end = 1 s), against rho0 g d.
* ``koshizuka_oka``: the recorded front (the largest x of the fluid plus dx/2) against
  ``data/koshizuka_oka_1996_tip.csv`` at its times, while the front is short of the far wall
  (x < 4 m): relative RMS, largest relative error, RMS in metres.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

from sphframe import Simulation
from sphframe.config.read import read_toml

HERE = Path(__file__).resolve().parent


def hydrostatic() -> None:
    from sphframe_plugins.equations.eos import Tait
    from sphframe_plugins.scenes._tank import hydrostatic_rows, shepard

    sim = Simulation.from_config(read_toml(HERE / "hydrostatic.toml"))
    sim.run()
    c0 = 10 * math.sqrt(9.81 * 1.0)
    tait = Tait(gamma=7.0)
    H = hydrostatic_rows(40, 0.025, 1000.0, 9.81, lambda p: tait.density(p, 1000.0, c0))[3]
    d = np.array([0.25, 0.5, 0.75]) * H
    p = shepard(sim.state, np.column_stack([np.full(3, 0.5), H - d]), "p", sim.state.free)
    for di, rel in zip(d, p / (1000.0 * 9.81 * d) - 1.0, strict=True):
        print(f"depth {di:.4f} m: p / (rho0 g d) - 1 = {rel:+.4%}")


def koshizuka_oka() -> None:
    sim = Simulation.from_config(read_toml(HERE / "koshizuka_oka.toml"))
    sim.run()
    rec = sim.recorder
    t, x = np.asarray(rec.t), np.asarray(rec.front)
    with open(HERE / "data" / "koshizuka_oka_1996_tip.csv") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    tm = np.array([float(r["t"]) for r in rows])
    xm = np.array([float(r["x_tip"]) for r in rows])
    sel = (tm >= t.min()) & (tm <= t.max()) & (xm < 4.0)
    sim_x = np.interp(tm[sel], t, x)
    rel = sim_x / xm[sel] - 1.0
    print(
        f"{int(sel.sum())} measured points: relative RMS {np.sqrt(np.mean(rel**2)):.2%}, "
        f"max {np.abs(rel).max():.2%}, RMS {np.sqrt(np.mean((sim_x - xm[sel]) ** 2)):.4f} m"
    )


if __name__ == "__main__":
    {"hydrostatic": hydrostatic, "koshizuka_oka": koshizuka_oka}[sys.argv[1]]()
