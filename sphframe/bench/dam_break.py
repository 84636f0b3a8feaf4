r"""``sphframe bench dam_break``: particle-steps per second of the dam break, and start-up time.

Throughput = (fluid + wall particles) x steps / wall seconds, over ``--steps`` steps taken after
the first one (which compiles or loads numba's cache). The composition is the scene's default
(continuity, Tait, momentum with fused artificial viscosity, delta-SPH, Adami walls, kick-drift-
kick, adaptive dt, cell list with a Verlet skin) with the kernel that PySPH's ``dam_break_2d``
example uses, the Wendland C2 function (PySPH's ``WendlandQuintic``) at h = 1.3 dx, so that
the two can be compared at equal particle count and h/dx. ``--sizes`` are target total particle
counts; the column resolution ``n`` (particles across the column) is chosen to approach them.

``--add-equation KIND`` (repeatable) also times, at each size and in the same session, the
scene's equations plus that one (for example the ``passive_scalar`` of examples/sphframe-scalar),
and the table says how many pair passes each makes.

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


def _config(n: int, T_end: float = 50.0, add: tuple[str, ...] = (), dim: int = 2) -> dict:
    scene = {"kind": "dam_break", "n": n, "T_end": T_end}
    if dim != 2:
        scene["dim"] = dim  # 3D: the scene's default depth w = a/2, walls across it
    cfg = {"scene": scene, "kernel": dict(KERNEL)}
    if add:  # the scene's default equations plus these (with their default parameters)
        from ..config import defaults_for

        eqs = defaults_for("dam_break", cfg["scene"])["equations"]
        cfg["equations"] = [*eqs, *({"kind": k} for k in add)]
    return cfg


def pair_passes(sim) -> int:
    """Generated pair loops per rate evaluation (one per fused group of pair terms)."""
    from ..fusion import FusedLoop

    return sum(isinstance(s, FusedLoop) for s in sim._plan)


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


def startup_time(n: int, add: tuple[str, ...] = (), dim: int = 2) -> dict:
    cfg = repr(_config(n, add=add, dim=dim))
    out = subprocess.run([sys.executable, "-c", _STARTUP.format(cfg=cfg)],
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
        [("n (column)", "right"), ("equations", "left"), ("pair passes", "right"),
         ("particles", "right"), ("fluid", "right"),
         ("steps", "right"), ("wall (s)", "right"), ("ms/step", "right"),
         ("particle-steps/s", "right"), ("neighbour builds", "right"),
         ("start-up (s)", "right")],
        caption=("after the first step; start-up = fresh process with a warm cache: import, "
                 "setup and first step; pair passes = generated pair loops per rate evaluation "
                 "(the wall extrapolation's and the rates')"))
    add = tuple(getattr(args, "add_equations", None) or ())
    if add:
        from .. import registry

        for kind in add:
            registry.get("equations", kind)  # an unknown kind: PluginError, reported by the CLI
    variants = [()] + ([add] if add else [])
    for target, extra in ((t, e) for t in sizes for e in variants):
        n = resolution_for(target, dim)
        sim = Simulation.from_config(_config(n, add=extra, dim=dim))
        sim.setup()
        sim.step()  # compile / load the cache
        builds0 = sim.state.neighbour_builds
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        wall = time.perf_counter() - t0
        st = sim.state
        su = startup_time(n, extra, dim)
        label = "defaults" + "".join(f" + {k}" for k in extra)
        t.add_row(str(n), label, str(pair_passes(sim)), f"{st.particles.n:,}", f"{st.n_free:,}",
                  str(steps), f"{wall:.2f}",
                  f"{1e3 * wall / steps:.2f}", _table.rate(st.particles.n * steps / wall),
                  str(st.neighbour_builds - builds0),
                  f"{su['setup'] + su['first_step']:.2f}")
    con.print(_table.machine_line())
    con.print(t)
    return 0
