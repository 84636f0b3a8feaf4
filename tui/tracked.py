r"""The quantity a run is watched by, sampled by an observer while the run goes on.

The scene says what it is (:meth:`Scene.tracked() <sphframe.interfaces.Scene.tracked>`: a
:class:`~sphframe.interfaces.tracked.Tracked`, measured from the particle arrays, with the
reference curves to draw it against); this module knows no scene by name. The dam break tracks
its surge front against Martin & Moyce, the diffusion scene its centre temperature against the
Fourier series, and a scene that declares nothing of its own the kinetic energy of its free
particles (or, without velocities, nothing to plot).

Samples are taken a few times per second of wall time (``every`` seconds) and whenever the
simulated time passes the next of ``marks`` evenly spaced times, so a short run still draws a
curve and a long one costs a few array passes per second, not one per step.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class Curve:
    """One plotted series: points (x, y) and how to draw them."""

    label: str
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    style: str = "line"  # "line" or "points"
    colour: str = "red"
    marker: str = "o"  # the character of a "points" curve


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
        #: the reference curves computed as the run goes, each with its function of x
        self._live: list[tuple[Callable[[float], float], Curve]] = []
        #: whether ``on_start`` has run (the figure is the scene's from then on)
        self.started = False

    # ---- from the scene's declaration --------------------------------------------------
    def _setup(self, sim: Any) -> None:
        spec = sim.scene.tracked(sim.state, sim.t_end)
        if spec is None:
            self._measure = None
            self.name = "(nothing to track)"
            self._figure = Figure(sim.scene.kind, "t [s]", "", [], (0.0, sim.t_end), None)
            return
        self._measure = spec.measure
        self.name = spec.name
        self._sim_curve.label = spec.label
        curves = []
        for ref in spec.references:
            curve = Curve(
                ref.label, list(map(float, ref.x)), list(map(float, ref.y)), ref.style, ref.colour
            )
            if ref.at is not None:  # computed at each sample, beside the run's point
                self._live.append((ref.at, curve))
            curves.append(curve)
        self._figure = Figure(
            spec.title,
            spec.xlabel,
            spec.ylabel,
            [*curves, self._sim_curve],
            spec.xlim,
            spec.ylim,
            spec.legend,
        )

    def _sample(self, sim: Any) -> None:
        if self._measure is None:
            return
        x, y = self._measure(sim.state)
        with self._lock:
            self._sim_curve.x.append(x)
            self._sim_curve.y.append(y)
            for at, curve in self._live:
                curve.x.append(x)
                curve.y.append(at(x))

    # ---- observer hooks -----------------------------------------------------------------
    def on_start(self, sim: Any) -> None:
        with self._lock:
            self._sim_curve = Curve("SPH")
            self._live = []
            self._setup(sim)
            self.started = True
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
            return Figure(
                f.title,
                f.xlabel,
                f.ylabel,
                [Curve(c.label, list(c.x), list(c.y), c.style, c.colour) for c in f.curves],
                f.xlim,
                f.ylim,
                f.legend,
            )

    def last(self) -> tuple[float, float] | None:
        with self._lock:
            c = self._sim_curve
            return (c.x[-1], c.y[-1]) if c.x else None


#: the colours of the compared runs' curves, in order (the references keep theirs)
RUN_COLOURS = ("red", "green", "magenta", "yellow")


def overlay(figures: list[Figure | None], labels: list[str]) -> Figure | None:
    """Several runs' tracked quantities in one figure: the first figure's reference curves
    once, then each run's own curve (the last of its figure) under ``labels``. Runs that track
    another quantity (another scene: other axes) are left out; ``None`` if none has a curve."""
    base = next((f for f in figures if f is not None and f.curves), None)
    if base is None:
        return None
    curves = [Curve(c.label, list(c.x), list(c.y), c.style, c.colour) for c in base.curves[:-1]]
    xs: list[float] = []
    for i, (fig, label) in enumerate(zip(figures, labels, strict=True)):
        if fig is None or not fig.curves or (fig.xlabel, fig.ylabel) != (base.xlabel, base.ylabel):
            continue
        own = fig.curves[-1]
        colour = RUN_COLOURS[i % len(RUN_COLOURS)]
        curves.append(Curve(label, list(own.x), list(own.y), own.style, colour))
        if fig.xlim is not None:
            xs.extend(fig.xlim)
    xlim = (min(xs), max(xs)) if xs else base.xlim
    return Figure(base.title, base.xlabel, base.ylabel, curves, xlim, base.ylim, base.legend)
