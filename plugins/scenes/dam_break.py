r"""The lecture's dam break: a water column collapsing over a dry bed (Martin & Moyce 1952)."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from sphframe.data.particles import ParticleSet
from sphframe.interfaces.recorder import Recorder
from sphframe.interfaces.tracked import ReferenceCurve, Tracked

from ._depth import depth_boundary_field
from ._tank import TankScene


def volume_change(state, rho0: float) -> float:
    """:math:`\\sum_i m_i/\\rho_i` of the free particles over their incompressible volume
    :math:`M/\\rho_0`, minus 1."""
    p, f = state.particles, state.free
    vol = float((p["m"][f] / p["rho"][f]).sum()) / (float(p["m"][f].sum()) / rho0)
    return vol - 1.0


class DamBreakRecord(Recorder):
    """One dam-break run's record: the front :math:`z` and the column height :math:`\\eta` at
    the back wall after every step, the volume change every 20 steps, and which fluid particles
    ever left the tank :math:`[0, L]\\times[0, \\infty)`.

    In 3D (``depth`` given: the tank's depth D along z, in ``layers`` bins of one spacing) the
    front is the mean over the depth bins of each bin's front (the front averaged across the
    width), and ``spread`` records the largest minus the smallest bin front; with
    ``depth_walls`` a particle also leaves the tank through z < 0 or z > D."""

    def __init__(
        self,
        length: float,
        rho0: float,
        depth: float | None = None,
        layers: int = 1,
        depth_walls: bool = True,
    ):
        self.length, self.rho0 = float(length), float(rho0)
        self.depth = None if depth is None else float(depth)
        self.layers, self.depth_walls = int(layers), bool(depth_walls)
        self.t: list[float] = []
        self.front: list[float] = []
        self.height: list[float] = []
        self.volume: list[float] = []
        self.spread: list[float] = []
        self.left: np.ndarray | None = None

    def start(self, state) -> None:
        self.left = np.zeros(state.n_free, dtype=bool)

    def record(self, state) -> None:
        from ._probes import front_probe

        x = state.particles["x"][state.free]
        dx = state.dx
        if self.left is None or self.left.shape[0] != x.shape[0]:
            self.left = np.zeros(x.shape[0], dtype=bool)
        if self.depth is not None:
            xmax, ymax = self._probe_3d(x, dx)
        else:
            xmax, ymax = front_probe(x, 2.0 * dx, self.length, self.left)
        self.t.append(state.t)
        self.front.append(xmax + 0.5 * dx)
        self.height.append(ymax + 0.5 * dx if ymax > -np.inf else 0.0)
        if state.step % 20 == 0:
            self.volume.append(volume_change(state, self.rho0))

    def _probe_3d(self, x, dx) -> tuple[float, float]:
        """The depth-averaged front (its bins' spread recorded) and the back-wall height."""
        from ._probes import front_probe_3d

        assert self.depth is not None, "the 3D probe is used only when a depth is given"
        bins = np.empty(self.layers)
        ymax = front_probe_3d(
            x,
            2.0 * dx,
            self.length,
            self.depth,
            self.depth / self.layers,
            self.depth_walls,
            self.left,
            bins,
        )
        seen = bins[np.isfinite(bins)]
        if seen.size == 0:
            self.spread.append(0.0)
            return -np.inf, ymax
        self.spread.append(float(seen.max() - seen.min()))
        return float(seen.mean()), ymax


class DamBreak(TankScene):
    r"""Collapse of a water column of width :math:`a` and height :math:`2a` over a dry bed.

    **Geometry.** The column :math:`[0, a]\times[0, 2a]` rests against the back wall of an
    open tank :math:`[0, L]\times[0, H_t]` (:math:`L` = ``tank_length`` a = 5.366 a, the ratio
    of the SPHERIC/Koshizuka tank, so the front runs free until :math:`T \approx 4`;
    :math:`H_t` = ``tank_height`` a). Fluid particles sit on the lattice
    :math:`(i + \tfrac12)\Delta x`, :math:`\Delta x = a/n`, with the rows compressed
    hydrostatically (mass :math:`\rho_0\Delta x^2`, :math:`p = \rho_0 g(2a - y^0)`, density
    from the inverse equation of state: :func:`._tank.hydrostatic_rows`), so the column starts
    at rest under its own weight. Walls: ``layers`` = :math:`\lceil\kappa h/\Delta x\rceil`
    rows of fixed particles (3 for the default kernel) with the generalised wall boundary of
    Adami, Hu & Adams (2012, J. Comput. Phys. 231, 7057), free-slip.

    **Equations** (the lecture's, exactly): continuity form 3
    :math:`\dot\rho_i = \sum_j m_j\mathbf v_{ij}\cdot\nabla_i W_{ij}`, Tait's equation of state
    (:math:`\gamma = 7`, :math:`c_0 = c_f\sqrt{2g\cdot 2a}`, :math:`c_f` = 10, i.e. ten times the
    free-fall speed from the column top), the momentum equation with the symmetric pressure
    gradient, Morris viscosity (water, :math:`\nu = 10^{-6}` m²/s) and gravity. **Added for
    stability** (defaults, each removable from the config): Monaghan's (1992) artificial
    viscosity with :math:`\alpha` = 0.05 (fused into the momentum loop) and the density
    diffusion of Molteni & Colagrossi (2009) with :math:`\delta` = 0.1 and the hydrostatic
    correction of Fourtakas et al. (2019), which cuts the particle-to-particle pressure noise
    of weakly compressible SPH five-fold. At the walls
    the fluid may not pull: the extrapolated wall pressure is clamped at 0
    (``adami_wall.negative_pressure = false``) and the fluid-wall pressure term of the
    momentum equation only repels (``momentum.wall_suction = false``). Without these, a few
    free-surface particles with a slightly negative pressure stick to the back wall above the
    collapsing column (the wall's hydrostatic extrapolation holds them up) and are drawn into
    it (2 of 3,200 at a/dx = 40 and 4 of 5,000 at 50 without either; 27 of 1,250 at 25 with
    the lecture's equations alone). Kick-drift-kick leapfrog (one rate evaluation per step),
    adaptive time step (acoustic CFL 0.25 of the support radius, force limit), cell list with
    a Verlet skin of 0.2 (the fastest of 0-0.4 on one thread at 10^4 particles; 0.1-0.3 are
    alike on two).

    **Reference.** Martin & Moyce (1952), dataset ``mm_a2.25in`` of
    :mod:`sphframe.reference.dam_break`: :math:`Z = z/a` against :math:`T = t\sqrt{2g/a}`.
    The front :math:`z(t)` is the largest x of the fluid particles plus :math:`\Delta x/2`:
    a particle stands for the square of side :math:`\Delta x` around it, so the water ends
    half a spacing beyond the last particle (and :math:`Z(0) = 1` exactly). Errors:

    * ``front_rms``: relative RMS of :math:`Z` at the experiment's times
      :math:`T_k \le \min(3, T_\mathrm{end})` (no time shift; ``front_points`` says how many
      there are: 4 when :math:`T_\mathrm{end} \ge 3`); ``front_rms_all``: over every
      :math:`T_k` in the simulated range; ``front_max``: the largest relative error there;
    * ``ritter_margin``: :math:`\min_t (1 + 2T - Z)` over the run (Ritter's 1892 front, an
      upper bound; negative means the front outran it); ``ritter_violations``: the number of
      steps at which :math:`Z > 1 + 2T`;
    * ``height_rms``: relative RMS of the residual column height at the back wall,
      :math:`H^* = \eta/2a` against :math:`\tau = t\sqrt{g/a}` (Martin & Moyce), with
      :math:`\eta` the top of the fluid within :math:`2\Delta x` of the back wall (plus
      :math:`\Delta x/2`);
    * ``volume_change``: :math:`\sum_i m_i/\rho_i` over the incompressible volume
      :math:`M/\rho_0 = 2a^2`, minus 1 (the weakly compressible fluid is compressed by its
      own weight, :math:`O(gH/c_0^2)`), and ``volume_change_max`` its largest magnitude over
      the run; ``density_mean``: :math:`\bar\rho/\rho_0 - 1` at the end;
    * ``wall_crossings``: the number of fluid particles that ever left the tank
      (:math:`x < 0`, :math:`x > L` or :math:`y < 0`); must be 0.

    ``t_end`` follows from ``T_end`` (:math:`t = T\sqrt{a/2g}`) unless it is given.

    **3D** (``dim = 3``). x along the tank, y up (gravity :math:`(0, -g, 0)`), z across it:
    the column :math:`a\times 2a\times w` (width a along x, height 2a, depth
    :math:`w` = ``depth`` a, default a/2: 12 layers at a/dx = 25) in a tank
    :math:`L\times H_t\times w` of the same depth, mass :math:`\rho_0\Delta x^3`. Walls
    (:func:`._tank.tank_walls_3d`): the bottom, the back and far walls and, by default
    (``depth_boundary = 'walls'``), the two side walls at z = 0 and z = w, free-slip like the
    others — the experiment's channel had side walls, and they are what a 3D run adds to the
    2D one. ``depth_boundary = 'periodic'`` leaves them out and makes z periodic (the
    defaults add ``{kind = 'periodic', axes = [2]}``; at least two support radii deep): the
    plane flow, which stays exactly uniform across the depth. The front is averaged across
    the depth: the largest x of the fluid in each depth bin of one spacing (plus
    :math:`\Delta x/2`), averaged over the bins; ``front_spread_max`` is the largest spread
    of the bins' fronts over the run in units of a (the fluid beside the side walls lags:
    0.24 a at T = 2 for a/dx = 8). ``wall_crossings`` also counts z < 0 and z > w. Measured at
    a/dx = 8, w = a/2, to T = 2: ``front_rms`` 3.8 % (2D: 4.5 %), no crossings.
    """

    kind: Literal["dam_break"] = "dam_break"
    #: relative RMS of the surge front Z(T) against Martin & Moyce (1952) at the measured
    #: times T <= min(3, T_end)
    primary_error: ClassVar[str | None] = "front_rms"
    resolution: ClassVar[str | None] = "n"

    dim: Literal[2, 3] = Field(
        2, description="spatial dimension: 2 (x-y, y up) or 3 (z is the tank's depth) [-]"
    )
    # None only until the validator derives it from T_end
    t_end: float | None = Field(  # type: ignore[assignment]
        None, gt=0, description="simulated time [s]; when not given, T_end sqrt(a / 2g)"
    )
    T_end: float = Field(
        3.5,
        gt=0,
        le=50,
        description="simulated time in units of sqrt(a / 2g): T = t sqrt(2g/a) [-]",
    )
    a: float = Field(
        0.05715,
        gt=0,
        le=100,
        description="column width a (height 2a) [m] (Martin & Moyce: 2.25 in)",
    )
    n: int = Field(
        25, ge=4, le=4000, description="particles across the column width: dx = a / n [-]"
    )
    tank_length: float = Field(5.366, ge=1.5, le=100, description="tank length in units of a [-]")
    tank_height: float = Field(3.0, ge=2, le=100, description="wall height in units of a [-]")
    rho0: float = Field(1000.0, gt=0, description="reference density rho0 [kg/m^3]")
    g: float = Field(9.81, gt=0, description="gravitational acceleration (pointing -y) [m/s^2]")
    c0_factor: float = Field(
        10.0,
        gt=0,
        le=1000,
        description="artificial sound speed c0 = c0_factor sqrt(2 g 2a) (the free-fall speed) [-]",
    )
    nu: float = Field(1e-6, ge=0, description="kinematic viscosity nu [m^2/s] (water: 1e-6)")
    depth: float = Field(
        0.5,
        gt=0,
        le=100,
        description="3D only: depth w of the column and "
        "the tank along z, in units of a [-] "
        "(ignored in 2D)",
    )
    depth_boundary: Literal["walls", "periodic"] = depth_boundary_field("w")

    @model_validator(mode="after")
    def _end_time(self):
        if "t_end" not in self.model_fields_set or self.t_end is None:
            # derived, not set: bypass assignment validation (and keep it out of fields_set)
            self.__dict__["t_end"] = self.T_end * math.sqrt(self.a / (2.0 * self.g))
        return self

    def parameters(self) -> dict[str, Any]:
        out = super().parameters()
        if "t_end" not in self.model_fields_set:
            out.pop("t_end", None)  # derived from T_end: do not freeze it into a saved config
        return out

    # ---- composition ------------------------------------------------------------------------
    def defaults(self) -> dict[str, Any]:
        from ._tank import tank_defaults

        # C_a = 0.25: the front error of 0.125 to 0.03 % with half the steps, stable to
        # T = 3 at a/dx = 25, 50, 100 and 200; 0.3 fails at 50 and 100 (performance.md)
        return tank_defaults(
            self,
            kernel={"kind": "cubic_spline", "h_factor": 1.3},
            alpha=0.05,
            cfl=0.25,
            momentum={"wall_suction": False},
            wall={"negative_pressure": False},
        )

    def validate_composition(self, config) -> None:
        from ._tank import check_tank_composition

        check_tank_composition(self, config, "the dam break", density_equation=True)

    @property
    def c0(self) -> float:
        return self.c0_factor * math.sqrt(2.0 * self.g * 2.0 * self.a)

    @property
    def time_unit(self) -> float:
        """:math:`\\sqrt{a/2g}` [s]: T = t / time_unit."""
        return math.sqrt(self.a / (2.0 * self.g))

    def spacing(self) -> float:
        return self.a / self.n

    def tank(self) -> tuple[int, int]:
        """Tank size in particle spacings (nx, ny); L is rounded to a multiple of dx."""
        return (
            max(self.n + 1, int(round(self.tank_length * self.n))),
            int(math.ceil(self.tank_height * self.n)),
        )

    def layers_z(self) -> int:
        r"""Particle layers across the depth (3D): :math:`\max(1, \mathrm{round}(w/\Delta x))`."""
        return max(1, round(self.depth * self.n))

    def box(self):
        nx, ny = self.tank()
        dx = self.spacing()
        if self.dim == 3:
            return np.zeros(3), np.array([nx * dx, ny * dx, self.layers_z() * dx])
        return np.zeros(2), np.array([nx * dx, ny * dx])

    def build(self, ctx) -> ParticleSet:
        r"""The column of :math:`n \times 2n` compressed rows (:func:`._tank.hydrostatic_rows`)
        at the back wall of the tank, on an n by nz plan in 3D (z the depth); walls from
        :func:`._tank.tank_walls` (:func:`._tank.tank_walls_3d`) on the lattice; mass
        :math:`\rho_0\Delta x^d`."""
        from ._lattice import wall_layers
        from ._tank import column_fluid, hydrostatic_rows, tank_particles, tank_walls, tank_walls_3d

        eos = ctx.require_eos("the dam break")
        dx = ctx.dx
        y, rho, p, _ = hydrostatic_rows(
            2 * self.n, dx, self.rho0, self.g, lambda q: eos.density(q, self.rho0, self.c0)
        )
        nx, ny = self.tank()
        nz = self.layers_z() if self.dim == 3 else 0
        if nz:
            xw, _ = tank_walls_3d(
                dx,
                nx,
                nz,
                wall_layers(ctx),
                (np.arange(ny) + 0.5) * dx,
                depth_walls=self.depth_boundary == "walls",
            )
        else:
            xw = tank_walls(dx, nx, ny, wall_layers(ctx))
        return tank_particles(column_fluid(dx, self.n, y, rho, p, nz), xw, self.rho0, dx)

    def particle_count(self, ctx) -> int:
        """The column's n by 2n (by nz) fluid particles and the tank's walls
        (:func:`._tank.tank_wall_count`)."""
        from ._lattice import wall_layers
        from ._tank import tank_wall_count

        nx, ny = self.tank()
        nz = self.layers_z() if self.dim == 3 else 0
        walls = tank_wall_count(
            nx, wall_layers(ctx), ny, nz, depth_walls=self.depth_boundary == "walls"
        )
        return self.n * 2 * self.n * max(nz, 1) + walls

    # ---- measurements -------------------------------------------------------------------------
    def recorder(self) -> DamBreakRecord:
        if self.dim == 3:
            return DamBreakRecord(
                length=self.box()[1][0],
                rho0=self.rho0,
                depth=self.box()[1][2],
                layers=self.layers_z(),
                depth_walls=self.depth_boundary == "walls",
            )
        return DamBreakRecord(length=self.box()[1][0], rho0=self.rho0)

    def history(self, record: DamBreakRecord) -> dict[str, np.ndarray]:
        """A run's recorded curves in the experiment's units: T, Z, tau, H*."""
        t = np.asarray(record.t)
        return {
            "T": t / self.time_unit,
            "Z": np.asarray(record.front) / self.a,
            "tau": t * math.sqrt(self.g / self.a),
            "Hstar": np.asarray(record.height) / (2.0 * self.a),
        }

    def errors(self, state, record: DamBreakRecord) -> dict[str, float]:  # type: ignore[override]  # handed the record its own recorder() made
        from sphframe.reference import dam_break as ref

        h = self.history(record)
        out: dict[str, float] = {}
        Tr, Zr = ref.front(ref.DEFAULT_DATASET)
        out["front_rms"], used = ref.relative_rms(h["T"], h["Z"], Tr, Zr, T_max=3.0)
        out["front_points"] = float(used)
        out["front_rms_all"], used_all = ref.relative_rms(h["T"], h["Z"], Tr, Zr)
        if used_all:
            sel = (Tr <= h["T"].max()) & (Tr >= h["T"].min())
            rel = (np.interp(Tr[sel], h["T"], h["Z"]) - Zr[sel]) / Zr[sel]
            out["front_max"] = float(np.abs(rel).max())
        else:
            out["front_max"] = math.nan
        if h["T"].size:
            margin = ref.ritter_front(h["T"]) - h["Z"]
            out["ritter_margin"] = float(margin.min())
            out["ritter_violations"] = float((margin < -1e-9).sum())
        tr, hr = ref.column_height()
        out["height_rms"], _ = ref.relative_rms(h["tau"], h["Hstar"], tr, hr)
        p, f = state.particles, state.free
        dvol = volume_change(state, self.rho0)
        out["volume_change"] = dvol
        out["volume_change_max"] = float(np.abs(np.asarray(record.volume + [dvol])).max())
        out["density_mean"] = float(p["rho"][f].mean()) / self.rho0 - 1.0
        out["wall_crossings"] = float(record.left.sum()) if record.left is not None else 0.0
        if self.dim == 3:
            out["front_spread_max"] = max(record.spread) / self.a if record.spread else math.nan
        return out

    def tracked(self, state, t_end: float) -> Tracked:
        r"""The surge front :math:`Z = (\max_{i\in\text{fluid}} x_i + \Delta x/2)/a` against
        :math:`T = t\sqrt{2g/a}`, with Martin & Moyce's points (the reference of ``front_rms``)
        and Ritter's bound :math:`Z = 1 + 2T`: the recorded front in 2D; in 3D the largest x
        over the whole depth (the record averages the depth bins' fronts)."""
        from sphframe.reference import dam_break as ref

        a, dx = float(self.a), state.dx
        fluid = state.particles.group("fluid")
        T_unit = math.sqrt(2.0 * float(self.g) / a)

        def front(st) -> tuple[float, float]:
            x = st.particles["x"][fluid, 0]
            return st.t * T_unit, (float(x.max()) + 0.5 * dx) / a if x.size else 0.0

        Tr, Zr = ref.front(ref.DEFAULT_DATASET)
        T_end = t_end * T_unit
        ritter_T = np.linspace(0.0, T_end, 30)
        return Tracked(
            "surge front Z = z/a",
            front,
            "dam break: surge front",
            "T = t sqrt(2g/a)",
            "Z = z/a",
            label=f"SPH n={self.n}",
            references=(
                ReferenceCurve(
                    "Martin & Moyce",
                    tuple(map(float, Tr)),
                    tuple(map(float, Zr)),
                    style="points",
                    colour="cyan",
                ),
                ReferenceCurve(
                    "Ritter",
                    tuple(map(float, ritter_T)),
                    tuple(map(float, ref.ritter_front(ritter_T))),
                    colour="grey50",
                ),
            ),
            xlim=(0.0, max(T_end, 1e-12)),
            ylim=(0.0, float(self.tank_length) * 1.05),
        )

    # ---- figures ------------------------------------------------------------------------------
    def figures(self, state, record: DamBreakRecord) -> list:  # type: ignore[override]  # handed the record its own recorder() made
        """Front Z(T) and column height H*(tau) against the experiments; the final particles."""
        from sphframe.io.plotting import Curve, FieldPanel, Figure, LinePanel
        from sphframe.reference import dam_break as ref

        h = self.history(record)
        front = [
            Curve(*ref.front(name), label=name, style=mk, hollow=True, reference=True)
            for name, mk in zip(ref.FRONT_DATASETS, ("o", "s", "^"), strict=True)
        ]
        T = np.linspace(0, max(3.5, float(h["T"].max()) if h["T"].size else 3.5), 50)
        front.append(
            Curve(T, ref.ritter_front(T), label="Ritter 1 + 2T", style="k:", reference=True)
        )
        label = f"SPH, a/dx = {self.n}" + (", 3D: mean over the depth" if self.dim == 3 else "")
        front.append(Curve(h["T"], h["Z"], label=label, style="C3-", width=2))
        tr, hr = ref.column_height()
        height = [
            Curve(tr, hr, label="Martin & Moyce (1952)", style="o", hollow=True, reference=True),
            Curve(h["tau"], h["Hstar"], label="SPH", style="C3-", width=2),
        ]
        tau_max = max(float(h["tau"].max()) if h["tau"].size else 1.0, 0.1) * 1.05
        p, f = state.particles, state.free
        x, values, sliced = p["x"][f], p["p"][f] / (self.rho0 * self.g * 2 * self.a), False
        walls = np.delete(p["x"], f, axis=0)  # the fixed particles (f: a slice)
        if self.dim == 3:
            from ._depth import mid_depth_layer

            keep = mid_depth_layer(self, x, state.dx)
            x, values = x[keep][:, :2], values[keep]
            walls = walls[mid_depth_layer(self, walls, state.dx)][:, :2]
            sliced = True
        return [
            Figure(
                "dam_break_front",
                size=(11, 4.5),
                panels=[
                    LinePanel(
                        front,
                        title="surge front",
                        xlabel=r"$T = t\sqrt{2g/a}$",
                        ylabel=r"$Z = z/a$",
                        xlim=(0, T.max()),
                        ylim=(0, self.tank_length * 1.05),
                        legend_size=8,
                    ),
                    LinePanel(
                        height,
                        title="residual column height at the back wall",
                        xlabel=r"$\tau = t\sqrt{g/a}$",
                        ylabel=r"$H^* = \eta / 2a$",
                        xlim=(0, tau_max),
                        ylim=(0, 1.05),
                        legend_size=8,
                    ),
                ],
            ),
            Figure(
                "dam_break_particles",
                size=(10.0, 4.0),  # the height follows the tank's aspect
                panels=[
                    FieldPanel(
                        x,
                        values,
                        label=r"pressure $p\,/\,\rho_0 g\,2a$ [-]",
                        spacing=state.dx,
                        walls=walls,
                        title=(
                            f"dam break, mid-depth slice, T = {state.t / self.time_unit:.2f}"
                            if sliced
                            else f"dam break at T = {state.t / self.time_unit:.2f} "
                            f"(a = {self.a:g} m)"
                        ),
                    )
                ],
            ),
        ]
