r"""Measuring a run's gauges (``[[gauges]]``, :mod:`sphframe.config.gauges`) while it advances.

The :class:`~sphframe.solver.simulation.Simulation` makes a :class:`GaugeRecord` in ``setup``
when its config has gauges, samples it on the initial state, after every step (each gauge when
its interval ``every`` has passed: at the first step that reaches ``k * every``, within a
relative 1e-9) and on the final state, keeps it in its checkpoints (a resumed run's series is
whole) and adds the gauges' errors against their reference series to the run's errors. The
output writer writes each series to ``gauges/NAME.csv`` and draws ``plots/gauge_NAME.png``.

How each kind is measured (no Python call per particle pair):

* ``probe`` and ``height``: kernel sums at points, :math:`\sum_j V_j W(\mathbf x_a - \mathbf
  x_j)` and :math:`\sum_j f_j V_j W(\mathbf x_a - \mathbf x_j)` over the fluid, the neighbours
  of the points found with k-d trees (:class:`scipy.spatial.cKDTree`, one built once per
  sample on the fluid positions; the pairs within the support as arrays, from
  ``sparse_distance_matrix`` against a tree of the points; periodic axes by the points'
  images) and the kernel evaluated over the arrays of pairs
  (:func:`sphframe.compile.kernel_eval.eval_w`);
* ``front``: a maximum over the fluid's coordinates;
* ``force``: minus the momentum rate the part's particles impose on the fluid, evaluated by
  the composed equations' own pair terms (every equation that writes ``dv``: the momentum
  equation, artificial viscosity, a third-party term), in the framework's generated loops,
  over the neighbour list cut down to the pairs (fluid i, part j); the pass with no pairs at
  all gives what the terms add besides the pair sums (the momentum equation's body force),
  which the difference removes. So the gauge is consistent with the momentum equation by
  construction: in a fluid at rest, where every pair force between fluid particles cancels
  in pairs, the force on all the walls is the fluid's weight less its total momentum rate
  :math:`\sum_i m_i\dot{\mathbf v}_i`, to round-off.

Errors against a reference series (:func:`series_errors`): the simulation's samples are
interpolated linearly onto the measured times that lie within the sampled span (the
overlapping times); ``NAME.rms`` is the RMS of the difference, ``NAME.rel_rms`` that over the
RMS of the measured values there, ``NAME.max`` the largest absolute difference and
``NAME.points`` the number of measured times compared.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from sphframe.config.gauges import (
    ForceGauge,
    FrontGauge,
    HeightGauge,
    ProbeGauge,
    vertical_axis,
)
from sphframe.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState

__all__ = ["GaugeRecord", "series_errors"]


def series_errors(
    t_sim: Any, v_sim: Any, t_ref: Any, v_ref: Any
) -> tuple[float, float, float, int]:
    """``(rms, rel_rms, max, points)`` of the simulated series against the reference over the
    overlapping times: the reference times within the span of the finite simulated samples,
    where the simulation is interpolated linearly. NaN (and 0 points) with no overlap."""
    t_sim, v_sim = np.asarray(t_sim, float), np.asarray(v_sim, float)
    ok = np.isfinite(v_sim)
    t_sim, v_sim = t_sim[ok], v_sim[ok]
    t_ref, v_ref = np.asarray(t_ref, float), np.asarray(v_ref, float)
    if t_sim.size == 0:
        return math.nan, math.nan, math.nan, 0
    eps = 1e-9 * max(abs(t_sim[-1]), abs(t_sim[0]), 1e-300)
    inside = (t_ref >= t_sim[0] - eps) & (t_ref <= t_sim[-1] + eps)
    if not inside.any():
        return math.nan, math.nan, math.nan, 0
    tr, vr = t_ref[inside], v_ref[inside]
    d = np.interp(tr, t_sim, v_sim) - vr
    rms = float(np.sqrt(np.mean(d * d)))
    scale = float(np.sqrt(np.mean(vr * vr)))
    rel = rms / scale if scale > 0 else math.nan
    return rms, rel, float(np.max(np.abs(d))), int(tr.size)


class _ForcePass:
    """The composed ``dv`` pair terms, run over the pairs (fluid i, part j) only."""

    def __init__(self, state: SolverState, equations: list[Any]):
        from sphframe.compile.fusion import FusedLoop, plan_groups

        self.writes = sorted({f for e in equations if "dv" in e.writes for f in e.writes})
        pending = [
            (e.stage, dataclasses.replace(t, owner=e))
            for e in sorted(equations, key=lambda e: e.stage)
            if "dv" in e.writes
            for t in e.pair_terms(state)
        ]
        self.loops = [FusedLoop(g, state) for g in plan_groups(pending)] if pending else []

    def rates(self, state: SolverState, part: slice) -> np.ndarray:
        """:math:`\\sum_{j\\in\\mathrm{part}}\\mathbf a_{ij}` for every free particle i."""
        from sphframe.data.neighbours import NeighbourList
        from sphframe.data.particles import ParticleSet

        p, nl, free = state.particles, state.nl, state.free
        assert nl is not None, "a set-up state has a neighbour list"
        n = p.n
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(nl.offsets))
        j = nl.indices
        keep = (j >= part.start) & (j < part.stop) & (rows >= free.start) & (rows < free.stop)
        counts = np.bincount(rows[keep], minlength=n)
        offsets = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        cut = NeighbourList(offsets, j[keep], nl.radius, nl.period)
        none = NeighbourList(np.zeros(n + 1, dtype=np.int64), j[:0], nl.radius, nl.period)
        out = []
        for lst in (cut, none):
            scratch = {f: np.zeros_like(p.fields[f]) for f in self.writes if f in p.fields}
            q = ParticleSet(dim=p.dim, fields={**p.fields, **scratch}, groups=p.groups)
            st = dataclasses.replace(state, particles=q, nl=lst)
            for loop in self.loops:
                loop(st)
            out.append(scratch["dv"][free])
        return out[0] - out[1]


class GaugeRecord:
    """The gauges of one run and their series (``series[name] = (times, values)``)."""

    def __init__(self, gauges: list[Any], scene: Any, state: SolverState, equations: list[Any]):
        self.gauges = list(gauges)
        self.series: dict[str, tuple[list[float], list[float]]] = {
            g.name: ([], []) for g in self.gauges
        }
        self._next: dict[str, float] = {g.name: 0.0 for g in self.gauges}
        self.dim = state.dim
        self.references: dict[str, tuple[np.ndarray, np.ndarray]] = {
            g.name: g.reference.series(g.measures()) for g in self.gauges if g.reference is not None
        }
        self._parts: dict[str, slice] = {}
        self._force: _ForcePass | None = None
        self._up, self._up_sign = vertical_axis(state.constants.get("g"), state.dim)
        self._lines: dict[str, tuple[float, float]] = {}
        self._check(scene, state)
        forces = [k for k, g in enumerate(self.gauges) if isinstance(g, ForceGauge)]
        if forces:
            self._force = _ForcePass(state, equations)
            if not self._force.loops or "dv" not in state.particles:
                k = forces[0]
                raise ConfigError(
                    [
                        f"gauges[{k}]: gauge {self.gauges[k].name!r}: a force gauge needs an "
                        f"equation with pair forces (one that writes 'dv', such as momentum); "
                        f"this composition has none"
                    ]
                )
        self._tree: Any = None
        self._tree_step = -1

    # ---- what needs the particles ---------------------------------------------------------
    def _check(self, scene: Any, state: SolverState) -> None:
        """Refuse (``ConfigError``, exit 2, naming the gauge) what only the particles show:
        an unknown part, a part that is not fixed, a point outside the particles' extent (for
        a scene without a domain box), a field the composition does not have."""
        p, free = state.particles, state.free
        parts = scene.parts(p)
        x = p["x"]
        lo, hi = x.min(axis=0), x.max(axis=0)
        box = scene.box()
        if box is not None:
            lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
        problems = []
        for k, g in enumerate(self.gauges):
            where = f"gauges[{k}]: gauge {g.name!r}"
            if isinstance(g, ForceGauge):
                s = parts.get(g.part)
                if s is None:
                    problems.append(
                        f"{where}: part {g.part!r} is not a part of the scene "
                        f"{scene.kind!r}; its parts: {', '.join(map(repr, parts)) or 'none'}"
                    )
                elif s.start < free.stop and s.stop > free.start:
                    problems.append(
                        f"{where}: part {g.part!r} holds free particles; a force gauge "
                        f"measures the force on a fixed part (a wall, an obstacle)"
                    )
                else:
                    self._parts[g.name] = s
            elif isinstance(g, ProbeGauge):
                if box is None and not np.all((np.asarray(g.point) >= lo) & (g.point <= hi)):
                    span = " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi, strict=True))
                    problems.append(
                        f"{where}: point {g.point} is outside the particles' extent {span}"
                    )
                field = {"p": "p", "rho": "rho"}.get(g.quantity, "v")
                if field not in p:
                    problems.append(
                        f"{where}: quantity {g.quantity!r} needs the field {field!r}, "
                        f"which this composition does not have"
                    )
            elif isinstance(g, HeightGauge):
                up = self._up
                if self._up_sign < 0:
                    problems.append(
                        f"{where}: gravity points up axis {up}; a height gauge needs it "
                        f"pointing down an axis"
                    )
                bottom = g.bottom if g.bottom is not None else float(lo[up])
                top = g.top if g.top is not None else float(hi[up])
                if top <= bottom:
                    problems.append(
                        f"{where}: the line from {bottom:g} to {top:g} m along axis {up} "
                        f"is empty (set bottom < top)"
                    )
                self._lines[g.name] = (bottom, top)
        if problems:
            raise ConfigError(problems)

    # ---- sampling ---------------------------------------------------------------------------
    def sample(self, state: SolverState, final: bool = False) -> None:
        """Take every gauge that is due (all of them on the initial state and, with
        ``final``, on the final one unless just taken)."""
        t = state.t
        for g in self.gauges:
            ts, vs = self.series[g.name]
            if ts and ts[-1] == t:
                continue
            if not final and t < self._next[g.name] * (1 - 1e-9) - 1e-300:
                continue
            ts.append(float(t))
            vs.append(self.measure(g, state))
            nxt = self._next[g.name]
            while nxt <= t * (1 + 1e-9):
                nxt += g.every
            self._next[g.name] = nxt

    def measure(self, g: Any, state: SolverState) -> float:
        """One reading of gauge ``g`` on ``state``."""
        p, free = state.particles, state.free
        if isinstance(g, FrontGauge):
            if free.stop <= free.start:
                return math.nan
            return float(p["x"][free, g.axis].max() + 0.5 * state.dx)
        if isinstance(g, ForceGauge):
            assert self._force is not None, "made with the record when there is a force gauge"
            a = self._force.rates(state, self._parts[g.name])
            force = -(p["m"][free][:, None] * a).sum(axis=0)
            if g.component == "magnitude":
                return float(np.sqrt((force * force).sum()))
            return float(force["xyz".index(g.component)])
        if isinstance(g, ProbeGauge):
            pt = np.asarray(g.point, float)[None, :]
            if g.quantity in ("p", "rho"):
                f = p[g.quantity][free][:, None]
            else:
                f = p["v"][free]
            sw, sf = self._sums(state, pt, f)
            assert sf is not None, "asked for with a field"
            if not sw[0] >= g.min_kernel_sum:
                return math.nan
            val = sf[0] / sw[0]
            if g.quantity in ("p", "rho"):
                return float(val[0])
            if g.quantity == "speed":
                return float(np.sqrt((val * val).sum()))
            return float(val["xyz".index(g.quantity[1])])
        if isinstance(g, HeightGauge):
            return self._height(g, state)
        raise TypeError(f"unknown gauge {g!r}")  # pragma: no cover - the config's union

    def _height(self, g: HeightGauge, state: SolverState) -> float:
        bottom, top = self._lines[g.name]
        step = 0.25 * state.dx
        k = max(2, int(math.ceil((top - bottom) / step)) + 1)
        s = np.linspace(bottom, top, k)
        pts = np.empty((k, self.dim))
        horizontal = [a for a in range(self.dim) if a != self._up]
        for a, c in zip(horizontal, g.position, strict=True):
            pts[:, a] = c
        pts[:, self._up] = s
        sw, _ = self._sums(state, pts, None)
        wet = np.nonzero(sw >= g.threshold)[0]
        if wet.size == 0:
            return 0.0
        i = int(wet[-1])  # the highest sample at or above the threshold
        if i == k - 1:
            return top - bottom
        # S falls through the threshold between samples i and i + 1
        s0, s1 = sw[i], sw[i + 1]
        frac = (s0 - g.threshold) / (s0 - s1) if s0 > s1 else 0.0
        return float(s[i] + frac * (s[i + 1] - s[i]) - bottom)

    def _sums(
        self, state: SolverState, pts: np.ndarray, f: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        r"""At each point a: :math:`\sum_j V_j W_{aj}` and (with ``f``, rows = the free
        particles) :math:`\sum_j f_j V_j W_{aj}` over the fluid."""
        from scipy.spatial import cKDTree

        from sphframe.compile.kernel_eval import eval_w

        p, free = state.particles, state.free
        x = p["x"][free]
        if self._tree is None or self._tree_step != state.step or self._tree.n != len(x):
            self._tree = cKDTree(x)
            self._tree_step = state.step
        R, h, ck = state.radius, state.h, state.ck
        axes = [a for a in range(self.dim) if state.period[a] > 0]
        shifts = [np.zeros(self.dim)]
        for combo in itertools.product((-1.0, 0.0, 1.0), repeat=len(axes)):
            if any(combo):
                s = np.zeros(self.dim)
                s[axes] = np.asarray(combo) * state.period[axes]
                shifts.append(s)
        rows_l, cols_l, d_l = [], [], []
        for s in shifts:  # every (point, particle) pair within R, found in C by the trees
            pairs = cKDTree(pts + s).sparse_distance_matrix(self._tree, R, output_type="ndarray")
            rows_l.append(pairs["i"])
            cols_l.append(pairs["j"])
            d_l.append(pairs["v"])
        rows, cols, r = np.concatenate(rows_l), np.concatenate(cols_l), np.concatenate(d_l)
        vol = p["m"][free][cols] / p["rho"][free][cols]
        w = ck.norm * eval_w(ck.w, r / h) * vol if r.size else np.zeros(0)
        sw = np.bincount(rows, weights=w, minlength=len(pts))
        if f is None:
            return sw, None
        sf = np.stack(
            [
                np.bincount(rows, weights=w * f[cols, c], minlength=len(pts))
                for c in range(f.shape[1])
            ],
            axis=1,
        )
        return sw, sf

    # ---- results ----------------------------------------------------------------------------
    def errors(self) -> dict[str, float]:
        """``NAME.rms``, ``NAME.rel_rms`` and ``NAME.max`` of each gauge with a reference, and
        ``NAME.points``, how many measured times they were taken at (0: none in the run's
        span, and the errors are NaN)."""
        out: dict[str, float] = {}
        for g in self.gauges:
            ref = self.references.get(g.name)
            if ref is None:
                continue
            ts, vs = self.series[g.name]
            rms, rel, mx, points = series_errors(ts, vs, *ref)
            out[f"{g.name}.rms"], out[f"{g.name}.rel_rms"], out[f"{g.name}.max"] = rms, rel, mx
            out[f"{g.name}.points"] = float(points)
        return out

    def arrays(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        ts, vs = self.series[name]
        return np.asarray(ts, float), np.asarray(vs, float)

    # ---- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {"series": copy.deepcopy(self.series), "next": dict(self._next)}

    def load_state_dict(self, data: dict[str, Any]) -> None:
        for name, (ts, vs) in data.get("series", {}).items():
            if name in self.series:
                self.series[name] = (list(ts), list(vs))
        for name, nxt in data.get("next", {}).items():
            if name in self._next:
                self._next[name] = float(nxt)
