r"""The quantity a run is watched by, measured by an observer from the particles alone.

Each scene gets one curve, computed from the particle arrays and the scene's public parameters
(never from a scene's private recording, which is the scene's business):

* ``dam_break``: the surge front :math:`Z = (\max_{i\in\text{fluid}} x_i + \Delta x/2)/a`
  against :math:`T = t\sqrt{2g/a}`, with Martin & Moyce's (1952) points
  (:mod:`sphframe.reference.dam_break`) and Ritter's bound :math:`Z = 1 + 2T`. A particle
  stands for the square of side :math:`\Delta x` around it, hence the half spacing.
* ``diffusion``: the temperature of the fluid particle nearest to the centre of the fluid's
  bounding box (the square's centre), with the analytic Fourier series there
  (:mod:`sphframe.reference.heat_square`).
* any other scene: the kinetic energy :math:`E_k = \tfrac12\sum_i m_i|\mathbf v_i|^2` of the
  free particles (or, for a scene without velocities, nothing to plot).

Samples are taken a few times per second of wall time (``every`` seconds) and whenever the
simulated time passes the next of ``marks`` evenly spaced times, so a short run still draws a
curve and a long one costs a few array passes per second, not one per step.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class Curve:
    """One plotted series: points (x, y) and how to draw them."""

    label: str
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    style: str = "line"  # "line" or "points"
    colour: str = "red"


@dataclass
class Figure:
    """What the live plot and the result plot draw: axes labels, limits and curves."""

    title: str
    xlabel: str
    ylabel: str
    curves: list[Curve]
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    legend: str = "topleft"  # the corner the curves leave free


class TrackedQuantity:
    """Observer (``on_start``/``on_step``/``on_end``) that samples the scene's tracked quantity.

    Thread-safe: the run calls the hooks from its worker thread while the UI reads
    :meth:`figure` from its own.
    """

    def __init__(self, every: float = 0.2, marks: int = 100):
        self.every, self.marks = every, marks
        self._lock = threading.Lock()
        self._last = -math.inf
        self._next_mark = 0.0
        self._t_end = 1.0
        self.name = "kinetic energy"
        self._measure: Any = None
        self._figure = Figure("", "t [s]", "", [])
        self._sim_curve = Curve("SPH")
        self._ref_curve: Curve | None = None
        self._ref_fn: Any = None

    # ---- per scene ----------------------------------------------------------------------
    def _setup(self, sim: Any) -> None:
        scene, st = sim.scene, sim.state
        kind = scene.kind
        p = st.particles
        if kind == "dam_break":
            from sphframe.reference import dam_break as ref

            a, g = float(scene.a), float(scene.g)
            fluid = p.group("fluid")
            T_unit = math.sqrt(2.0 * g / a)
            dx = st.dx

            def front(sim_: Any) -> tuple[float, float]:
                x = sim_.state.particles["x"][fluid, 0]
                return sim_.state.t * T_unit, (float(x.max()) + 0.5 * dx) / a if x.size else 0.0

            self._measure = front
            self.name = "surge front Z = z/a"
            Tr, Zr = ref.front(ref.DEFAULT_DATASET)
            T_end = sim.t_end * T_unit
            ritter_T = np.linspace(0.0, T_end, 30)
            curves = [Curve("Martin & Moyce", list(map(float, Tr)),
                            list(map(float, Zr)), "points", "cyan"),
                      Curve("Ritter", list(map(float, ritter_T)),
                            list(map(float, ref.ritter_front(ritter_T))), "line", "grey50"),
                      self._sim_curve]
            self._sim_curve.label = f"SPH n={getattr(scene, 'n', '?')}"
            ylim = (0.0, float(getattr(scene, "tank_length", 6.0)) * 1.05)
            self._figure = Figure("dam break: surge front", "T = t sqrt(2g/a)", "Z = z/a",
                                  curves, (0.0, max(T_end, 1e-12)), ylim)
        elif kind == "diffusion" and "T" in p:
            fluid = p.group(scene.free_group())
            x = p["x"][fluid]
            centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
            i = int(np.argmin(((x - centre) ** 2).sum(axis=1)))
            idx = range(p.n)[fluid][i]
            xc, yc = (float(v) for v in p["x"][idx])

            def centre_T(sim_: Any) -> tuple[float, float]:
                return sim_.state.t, float(sim_.state.particles["T"][idx])

            self._measure = centre_T
            self.name = f"centre temperature T({xc:.3g}, {yc:.3g})"
            D, Tb = float(getattr(scene, "D", 1.0)), float(getattr(scene, "T_bottom", 100.0))
            from sphframe.reference import heat_square

            self._ref_fn = lambda t: float(heat_square.transient(
                np.array([xc]), np.array([yc]), t, D, Tb)[0])
            self._ref_curve = Curve("series", style="line", colour="cyan")
            self._figure = Figure("diffusion: centre temperature", "t [s]", "T [K]",
                                  [self._ref_curve, self._sim_curve], None, None,
                                  "bottomright")
        elif "v" in p:
            free = st.free

            def kinetic(sim_: Any) -> tuple[float, float]:
                q = sim_.state.particles
                v = q["v"][free]
                return sim_.state.t, 0.5 * float((q["m"][free] * (v * v).sum(axis=1)).sum())

            self._measure = kinetic
            self.name = "kinetic energy E_k [J/m]"
            self._figure = Figure(f"{kind}: kinetic energy", "t [s]", "E_k",
                                  [self._sim_curve], None, None, "topright")
        else:
            self._measure = None
            self.name = "(nothing to track)"
            self._figure = Figure(kind, "t [s]", "", [], (0.0, sim.t_end), None)

    def _sample(self, sim: Any) -> None:
        if self._measure is None:
            return
        x, y = self._measure(sim)
        with self._lock:
            self._sim_curve.x.append(x)
            self._sim_curve.y.append(y)
            if self._ref_fn is not None and self._ref_curve is not None:
                t = sim.state.t
                self._ref_curve.x.append(t)
                self._ref_curve.y.append(self._ref_fn(t) if t > 0 else 0.0)

    # ---- observer hooks -----------------------------------------------------------------
    def on_start(self, sim: Any) -> None:
        with self._lock:
            self._sim_curve = Curve("SPH")
            self._ref_curve = None
            self._ref_fn = None
            self._setup(sim)
        self._t_end = sim.t_end
        self._next_mark = 0.0
        self._last = -math.inf
        self._sample(sim)

    def on_step(self, sim: Any) -> None:
        now = time.perf_counter()
        t = sim.state.t
        if now - self._last >= self.every or t >= self._next_mark:
            self._last = now
            while self._next_mark <= t:
                self._next_mark += self._t_end / self.marks
            self._sample(sim)

    def on_end(self, sim: Any, result: Any) -> None:
        self._sample(sim)

    # ---- for the UI ---------------------------------------------------------------------
    def figure(self) -> Figure:
        """A copy of the figure as it stands (safe to read while the run goes on)."""
        with self._lock:
            f = self._figure
            return Figure(f.title, f.xlabel, f.ylabel,
                          [Curve(c.label, list(c.x), list(c.y), c.style, c.colour)
                           for c in f.curves], f.xlim, f.ylim, f.legend)

    def last(self) -> tuple[float, float] | None:
        with self._lock:
            c = self._sim_curve
            return (c.x[-1], c.y[-1]) if c.x else None
