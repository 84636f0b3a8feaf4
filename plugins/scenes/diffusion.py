"""The lecture's 2D heat-diffusion problem on the unit square."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene
from sphframe.interfaces.recorder import Recorder, TimeSamples
from sphframe.interfaces.tracked import ReferenceCurve, Tracked


class DiffusionRecord(Recorder):
    """One run's record: the largest change of T over the last step (the lecture's stop
    criterion) and the errors at the report times."""

    def __init__(self, at_times: TimeSamples):
        self.prev: np.ndarray | None = None
        self.change = np.inf
        self.at_times = at_times

    def record(self, state) -> None:
        T = state.particles["T"]
        if self.prev is not None:
            self.change = float(np.abs(T - self.prev).max())
            self.prev[:] = T
        else:
            self.prev = T.copy()
        self.at_times.update(state)


class Diffusion(Scene):
    r"""Heat diffusion on the unit square, hot bottom edge (the lecture's problem).

    :math:`T = T_b` (100) on :math:`y = 0` and 0 on the other edges, :math:`T = 0` initially,
    :math:`D = 1`, spacing 1/``n`` (n = 50; particles at i/n, the edges on particle lines), kernel
    support 2.5 x spacing, dt = 1e-5, forward Euler, stopped when :math:`\max|T^{k+1} - T^k| <`
    ``steady_tol``. Boundary values are held by layers of fixed particles outside the square
    and on its edges (deep enough to fill the kernel support); those on or below
    :math:`y = 0` carry :math:`T_b`, the others 0.

    Reference: the analytic Fourier series (:mod:`sphframe.reference.heat_square`). Errors are
    reported at interior particles farther than ``corner_exclusion`` from the two discontinuous
    bottom corners: L2 (RMS) and L-infinity, in units of :math:`T_b`, at the stop and at
    ``report_times``.

    Needs no velocity, pressure, equation of state or gravity: its config has none.
    """

    kind: Literal["diffusion"] = "diffusion"
    #: a temperature field on fixed particles: no fluid, so no gauges
    has_fluid: ClassVar[bool] = False
    #: RMS of T - T_exact(t_end) over the interior (hot corners excluded), in units of T_b,
    #: against the transient Fourier series (``@end``: the study's alias of the final time)
    primary_error: ClassVar[str | None] = "L2@end"
    resolution: ClassVar[str | None] = "n"

    dim: Literal[2] = Field(2, description="spatial dimension (this problem is 2D)")
    t_end: float = Field(2.0, gt=0, description="upper bound on the simulated time [s]")
    n: int = Field(
        50, ge=4, le=2000, description="intervals per side of the square: spacing 1/n [-]"
    )
    D: float = Field(1.0, gt=0, description="diffusivity [m^2/s]")
    T_bottom: float = Field(100.0, description="temperature imposed on y = 0 [K]")
    steady_tol: float = Field(
        1e-6,
        ge=0,
        description="stop when max|T^{k+1} - T^k| falls below this (0: run to t_end) [K]",
    )
    corner_exclusion: float = Field(
        0.1,
        ge=0,
        lt=0.5,
        description="errors leave out particles this close to the hot corners [m]",
    )
    report_times: list[float] = Field(
        [0.01, 0.05, 0.1], description="times at which errors are also recorded [s]"
    )

    def defaults(self) -> dict[str, Any]:
        return {
            "kernel": {"kind": "cubic_spline", "h_factor": 1.25},  # support 2.5 dx
            "neighbour_search": {"kind": "cell_list"},
            "equations": [{"kind": "diffusion"}],
            "boundaries": [{"kind": "dirichlet", "group": "boundary", "field": "T"}],
            "integrator": {"kind": "euler"},
            "time_step": {"kind": "fixed", "dt": 1e-5},
        }

    def validate_composition(self, config) -> None:
        if not any(e.kind == "diffusion" for e in config.equations):
            raise ValueError("equations: the diffusion scene needs the 'diffusion' equation")
        if not any(b.kind == "dirichlet" for b in config.boundaries):
            raise ValueError("boundaries: the diffusion scene needs a 'dirichlet' boundary")

    def spacing(self) -> float:
        return 1.0 / self.n

    def constants(self) -> dict[str, float]:
        return {"D": self.D}

    def build(self, ctx) -> ParticleSet:
        dx = ctx.dx
        # lattice i*dx: the edges lie on particle lines, which carry the exact boundary value;
        # the layers beyond them fill the kernel support of the particles next to the edge
        layers = int(np.ceil(ctx.radius / dx))
        idx = np.arange(-layers, self.n + layers + 1)
        X, Y = np.meshgrid(idx * dx, idx * dx, indexing="ij")
        x, y = X.ravel(), Y.ravel()
        eps = 1e-9 * dx
        inside = (x > eps) & (x < 1 - eps) & (y > eps) & (y < 1 - eps)
        pts = np.column_stack([x, y])
        T_edge = np.where(y < eps, self.T_bottom, 0.0)
        parts = {
            "fluid": {"x": pts[inside], "T": np.zeros(inside.sum())},
            "boundary": {"x": pts[~inside], "T": T_edge[~inside]},
        }
        for g in parts.values():
            k = g["x"].shape[0]
            g["m"] = np.full(k, dx * dx)  # rho = 1, so m / rho = dx^2
            g["rho"] = np.ones(k)
        return ParticleSet.from_groups(2, parts)

    def particle_count(self, ctx) -> int:
        """The (n + 1 + 2 layers)² lattice points of :meth:`build`, boundary included."""
        layers = int(np.ceil(ctx.radius / ctx.dx))
        return (self.n + 2 * layers + 1) ** 2

    # ---- reference ------------------------------------------------------------------------
    def _mask(self, x: np.ndarray) -> np.ndarray:
        c = self.corner_exclusion
        d0 = np.hypot(x[:, 0], x[:, 1])
        d1 = np.hypot(x[:, 0] - 1, x[:, 1])
        return (d0 > c) & (d1 > c)

    def reference(self, x: np.ndarray, t: float) -> np.ndarray:
        from sphframe.reference import heat_square

        if np.isinf(t) or t > 50.0 / (self.D * np.pi**2):  # transient below 1e-20
            return heat_square.steady(x[:, 0], x[:, 1], self.T_bottom)
        return heat_square.transient(x[:, 0], x[:, 1], t, self.D, self.T_bottom)

    def _errors_at(self, state, t: float) -> dict[str, float]:
        f = state.free
        x = state.particles["x"][f]
        mask = self._mask(x)
        err = (state.particles["T"][f] - self.reference(x, t))[mask] / self.T_bottom
        return {"L2": float(np.sqrt(np.mean(err**2))), "Linf": float(np.abs(err).max())}

    def recorder(self) -> DiffusionRecord:
        return DiffusionRecord(
            TimeSamples(self.report_times, lambda state: self._errors_at(state, state.t))
        )

    def finished(self, state, record: DiffusionRecord) -> bool:  # type: ignore[override]  # handed the record its own recorder() made
        return self.steady_tol > 0 and record.change < self.steady_tol

    def errors(self, state, record: DiffusionRecord) -> dict[str, float]:  # type: ignore[override]  # handed the record its own recorder() made
        out = {}
        for tr, e in record.at_times.items():
            out.update({f"{k}@t={tr:g}": v for k, v in e.items()})
        now = self._errors_at(state, state.t)
        out.update({f"{k}@t={state.t:.4g}": v for k, v in now.items()})
        steady = self._errors_at(state, np.inf)
        out.update({f"{k}_vs_steady": v for k, v in steady.items()})
        return out

    def tracked(self, state, t_end: float) -> Tracked | None:
        """The temperature of the fluid particle nearest to the centre of the fluid's bounding
        box (the square's centre) against the analytic solution there (:meth:`reference`, 0 at
        t = 0, where the series does not converge)."""
        p = state.particles
        if "T" not in p:  # composed from objects without the diffusion equation
            return super().tracked(state, t_end)
        fluid = p.group(self.free_group())
        x = p["x"][fluid]
        centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
        i = int(np.argmin(((x - centre) ** 2).sum(axis=1)))
        idx = range(p.n)[fluid][i]
        xc, yc = (float(v) for v in p["x"][idx])
        point = np.array([[xc, yc]])

        def centre_T(st) -> tuple[float, float]:
            return st.t, float(st.particles["T"][idx])

        def series(t: float) -> float:
            return float(self.reference(point, t)[0]) if t > 0 else 0.0

        return Tracked(
            f"centre temperature T({xc:.3g}, {yc:.3g})",
            centre_T,
            "diffusion: centre temperature",
            "t [s]",
            "T [K]",
            references=(ReferenceCurve("series", at=series, colour="cyan"),),
            legend="bottomright",
        )

    # ---- figures ------------------------------------------------------------------------------
    def figures(self, state, record: DiffusionRecord) -> list:  # type: ignore[override]  # handed the record its own recorder() made
        r"""Against the analytic solution at the final time: ``diffusion_field`` (SPH
        temperature, the analytic field and their difference over the free particles) and
        ``diffusion_profile`` (:math:`T(y)` along the particle column nearest to x = 0.5, SPH
        markers against the analytic curve on a fine grid)."""
        from sphframe.io.plotting import FieldPanel, Figure, comparison

        f = state.free
        x = np.asarray(state.particles["x"][f], float)
        T = np.asarray(state.particles["T"][f], float)
        t = float(state.t)
        T_ref = np.asarray(self.reference(x, t), float)
        diff = T - T_ref
        lo = float(min(T.min(), T_ref.min()))
        hi = float(max(T.max(), T_ref.max()))
        amp = float(np.abs(diff).max()) or 1.0
        # the free particles as squares of side dx, the fixed boundary rows in grey
        walls = np.delete(np.asarray(state.particles["x"], float), f, axis=0)
        cells: dict[str, Any] = {"marker": "s", "spacing": float(state.dx), "walls": walls}
        field = Figure(
            "diffusion_field",
            size=(13.0, 4.2),
            panels=[
                FieldPanel(x, T, "T [K]", f"SPH, t = {t:.4g} s", vmin=lo, vmax=hi, **cells),
                FieldPanel(
                    x, T_ref, "T [K]", "analytic (Fourier series)", vmin=lo, vmax=hi, **cells
                ),
                FieldPanel(
                    x,
                    diff,
                    "T_SPH - T_ref [K]",
                    f"difference (max |.| = {amp:.3g} K)",
                    cmap="RdBu_r",
                    vmin=-amp,
                    vmax=amp,
                    **cells,
                ),
            ],
        )
        # the particle column nearest to x = 0.5
        xc = x[np.argmin(np.abs(x[:, 0] - 0.5)), 0]
        col = np.abs(x[:, 0] - xc) < 0.25 * float(state.dx)
        y_fine = np.linspace(0.0, 1.0, 201)
        pts = np.column_stack([np.full_like(y_fine, xc), y_fine])
        profile = Figure(
            "diffusion_profile",
            size=(5.5, 4.0),
            panels=[
                comparison(
                    x[col, 1],
                    T[col],
                    self.reference(pts, t),
                    xlabel="y [m]",
                    ylabel="T [K]",
                    title=f"T(y) at x = {xc:.3g} m, t = {t:.4g} s",
                    labels=("SPH", "analytic"),
                    xs_ref=y_fine,
                )
            ],
        )
        return [field, profile]
