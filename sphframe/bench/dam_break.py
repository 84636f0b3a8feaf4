r"""``sphframe bench dam_break``: particle-steps per second of the dam break, and start-up time.

Throughput = (fluid + wall particles) x steps / wall seconds, over ``--steps`` steps taken after
the first one (which compiles or loads numba's cache). The composition is the scene's default
(continuity, Tait, momentum with fused artificial viscosity, delta-SPH, Adami walls, kick-drift-
kick, adaptive dt, cell list with a Verlet skin) with the kernel that PySPH's ``dam_break_2d``
example uses, the Wendland C2 function (PySPH's ``WendlandQuintic``) at h = 1.3 dx, so that
the two can be compared at equal particle count and h/dx. ``--sizes`` are target total particle
counts; the column resolution ``n`` (particles across the column) is chosen to approach them.

Start-up is measured in a fresh Python process (import, config, particles, neighbour list,
first step) with the warm numba cache that the throughput runs leave behind.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


from . import _table

DEFAULT_SIZES = [10**4, 10**5]
KERNEL = {"kind": "wendland_c2", "h_factor": 1.3}


def _config(n: int, T_end: float = 50.0, dim: int = 2) -> dict:
    scene = {"kind": "dam_break", "n": n, "T_end": T_end}
    if dim != 2:
        scene["dim"] = dim  # 3D: the scene's default depth w = a/2, walls across it
    return {"scene": scene, "kernel": dict(KERNEL)}


def particles_for(n: int, dim: int = 2) -> int:
    from ..solver.simulation import Simulation

    sim = Simulation.from_config(_config(n, dim=dim))
    return sim.scene.build(sim.build_context()).n


def resolution_for(target: int, dim: int = 2) -> int:
    """The column resolution n whose particle count is closest to ``target`` (the bracket
    grows from n = 8 by doubling, so that no tank far larger than the target is built: in 3D
    the count grows as n^3)."""
    lo, hi = 4, 8
    while hi < 1000 and particles_for(hi, dim) < target:
        lo, hi = hi, min(2 * hi, 1000)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if particles_for(mid, dim) < target:
            lo = mid
        else:
            hi = mid
    return min((lo, hi), key=lambda k: abs(particles_for(k, dim) - target))


_STARTUP = """
import json, time
t0 = time.perf_counter()
from sphframe import Simulation
sim = Simulation.from_config({cfg})
sim.setup()
t1 = time.perf_counter()
sim.step()
t2 = time.perf_counter()
print(json.dumps({{"setup": t1 - t0, "first_step": t2 - t1}}))
"""


def startup_time(n: int, dim: int = 2) -> dict:
    out = subprocess.run([sys.executable, "-c", _STARTUP.format(cfg=repr(_config(n, dim=dim)))],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(args: argparse.Namespace) -> int:
    from ..solver.simulation import Simulation

    sizes = args.sizes or DEFAULT_SIZES
    steps = getattr(args, "steps", None) or 200
    dim = getattr(args, "dim", None) or 2
    con = _table.console()
    t = _table.table(
        f"dam break{' 3D (depth a/2, walls across it)' if dim == 3 else ''}: particle-steps "
        "per second (wendland_c2, h = 1.3 dx, scene defaults otherwise)",
        [("n (column)", "right"), ("particles", "right"), ("fluid", "right"),
         ("steps", "right"), ("wall (s)", "right"), ("ms/step", "right"),
         ("particle-steps/s", "right"), ("neighbour builds", "right"),
         ("start-up (s)", "right")],
        caption=("after the first step; start-up = fresh process with a warm cache: import, "
                 "setup and first step"))
    for target in sizes:
        n = resolution_for(target, dim)
        sim = Simulation.from_config(_config(n, dim=dim))
        sim.setup()
        sim.step()  # compile / load the cache
        builds0 = sim.state.neighbour_builds
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        wall = time.perf_counter() - t0
        st = sim.state
        su = startup_time(n, dim)
        t.add_row(str(n), f"{st.particles.n:,}", f"{st.n_free:,}", str(steps), f"{wall:.2f}",
                  f"{1e3 * wall / steps:.2f}", _table.rate(st.particles.n * steps / wall),
                  str(st.neighbour_builds - builds0),
                  f"{su['setup'] + su['first_step']:.2f}")
    con.print(_table.machine_line())
    con.print(t)
    return 0
