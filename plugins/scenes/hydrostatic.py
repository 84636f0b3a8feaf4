r"""The lecture's liquid at rest in an open reservoir: a weakly compressible hydrostatic column."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import EquationOfState
from sphframe.interfaces.recorder import Recorder

from ._depth import depth_boundary_field
from ._tank import TankScene


class HydrostaticRecord(Recorder):
    """One run's record: the fluid particles' initial positions (for their drift), by id
    (row ``k`` belongs to the particle of id ``free.start + k``: the solver may re-sort)."""

    def __init__(self) -> None:
        self.x0: np.ndarray | None = None

    def start(self, state) -> None:
        p, f = state.particles, state.free
        self.x0 = np.empty_like(p["x"][f])
        self.x0[p.ids[f] - f.start] = p["x"][f]

    def drift(self, state) -> np.ndarray | None:
        """Each fluid particle's displacement since the start (in the current row order)."""
        p, f = state.particles, state.free
        if self.x0 is None or self.x0.shape != p["x"][f].shape:
            return None
        return p["x"][f] - self.x0[p.ids[f] - f.start]


class Hydrostatic(TankScene):
    r"""Water at rest in an open tank: a column of height :math:`H_0` and width :math:`W`.

    **Model.** Weakly compressible SPH: continuity (form 3), Tait's equation of state
    (:math:`\gamma = 7`, :math:`c_0 = c_f\sqrt{g H_0}`, :math:`c_f` = 10), the momentum
    equation with the symmetric pressure gradient, Morris viscosity (water,
    :math:`\nu = 10^{-6}` m²/s) and gravity :math:`\mathbf g = (0, -g)`; kick-drift-kick
    leapfrog with the adaptive time step. The bottom and side walls are ``layers`` =
    :math:`\lceil\kappa h/\Delta x\rceil` rows of fixed particles (3 with the default
    kernel: the full support of the fluid next to the wall) carrying the generalised wall
    pressure of Adami, Hu & Adams (2012, J. Comput. Phys. 231, 7057),
    :math:`p_w = (\sum_f p_f W_{wf} + \mathbf g\cdot\sum_f \rho_f\mathbf x_{wf}W_{wf}) /
    \sum_f W_{wf}`, free-slip.

    **Kernel.** The quintic spline with :math:`h = \Delta x` (support :math:`3\Delta x`): on
    the square lattice its discrete gradient of a linear field is exact to 0.08 %
    (:math:`-\sum_j V_j y_{ji}\partial_y W_{ij} = 1.0008`), against 1 % for the cubic spline
    with :math:`h = 1.3\Delta x`, so the lattice is itself (almost) in discrete equilibrium.

    **Initial state (at equilibrium).** Particles of mass :math:`\rho_0\Delta x^2` on a square
    lattice whose rows are compressed hydrostatically (:func:`._tank.hydrostatic_rows`): row k
    from the top has pressure :math:`p_k = \rho_0 g\Delta x(k + \tfrac12) = \rho_0 g(H_0 -
    y_k^0)` (:math:`y^0` its uncompressed lattice height), density :math:`\rho_k = \rho_0(1 +
    p_k/B)^{1/\gamma}` and thickness :math:`\Delta x\rho_0/\rho_k`. So the column weighs exactly
    :math:`\rho_0 g H_0` per unit width, every particle's volume :math:`m/\rho` is the space it
    fills, and it starts at rest; its height is :math:`H \approx H_0(1 - gH_0/2c_0^2)`, 0.5 %
    lower for :math:`c_f = 10`. The side-wall particles stand beside the fluid rows, with the
    same volumes (a wall lattice offset from the rows leaves a net vertical force of ~0.1 % g on
    the fluid next to the wall, which then slides down a free-slip wall unopposed).

    **Damping.** What is left out of balance (the free surface's truncated kernel, the
    corners) rings acoustically (period :math:`\sim 4H_0/c_0`), and the square lattice of the
    compressed bottom rows is only metastable: with :math:`\alpha` = 0.1 it starts to
    rearrange after about 1.2 s (n = 40), and by 3 s the drift is 0.66 dx and the speeds
    :math:`5\times10^{-3}\sqrt{gH_0}`, with any time step or integrator. The default damps
    both with Monaghan's (1992) artificial viscosity, :math:`\alpha` = 0.3 (drift 0.016 dx at
    2 s, 0.5 dx at 5 s; it acts on approaching pairs only, so the resting state is
    unchanged), and with Molteni & Colagrossi's (2009) density diffusion (:math:`\delta` =
    0.1) with the hydrostatic correction of Fourtakas et al. (2019, Comput. Fluids 190, 346),
    which leaves the hydrostatic density gradient alone (without it the diffusion slowly
    flattens :math:`\rho(y)` and so the pressure profile). Physical viscosity (water) is
    kept; at this scale it damps nothing (:math:`\nu = 10^{-2}` would damp like
    :math:`\alpha = 0.3`).

    **Reference.** :math:`p(y) = p_0 + \rho_0 g(H_0 - y)`, :math:`p_0 = 0`. Errors, relative to
    :math:`\rho_0 g H_0`:

    * ``p_profile_rms`` / ``p_profile_max``: the pressure Shepard-interpolated from the fluid
      particles, :math:`\sum_j p_j V_j W / \sum_j V_j W`, at ``probes`` points on the centre
      line :math:`x = W/2` between one kernel support above the bottom and one below the
      surface (where the kernel is complete); ``p_profile_max_full``: the same from
      :math:`y = \Delta x/2` to :math:`H_0 - \Delta x/2`, where the truncated kernel biases
      Shepard's average by up to :math:`\pm\rho_0 g\,\Delta x/2`. Most of this error is the
      model's, not the discretisation's: the weakly compressible column is :math:`gH_0/2c_0^2`
      shorter than :math:`H_0`, so its pressure near the top is lower by that fraction of
      :math:`\rho_0 g H_0`; ``p_profile_max_wc`` compares instead with the exact hydrostatic
      profile of the weakly compressible column (:meth:`reference_wc`);
    * ``p_bottom``: the signed error of the bottom pressure at :math:`(W/2, 0)` estimated by a
      kernel-weighted least-squares plane through the fluid pressures (first-order consistent,
      so not biased by the wall cutting the kernel); ``p_bottom_shepard``: Shepard
      interpolation at the same point over fluid and wall particles (the Adami wall pressures
      are the hydrostatic extrapolation of the fluid, so the kernel is complete there);
    * ``kinetic_energy``: :math:`\sum_i \tfrac12 m_i|\mathbf v_i|^2` at the end, in units of
      :math:`\rho_0 g H_0^2 W`; ``kinetic_energy_J``: the same in J per metre of depth;
    * ``max_drift``: the largest displacement of a fluid particle from its start, in units of
      :math:`\Delta x`; ``max_speed``: the largest speed in units of :math:`\sqrt{g H_0}`.

    Filho's (2019) modified pressure: ``momentum.modified_pressure = true`` (docs/validation.md
    compares both; the particles then drift 0.002 dx in 5 s instead of 0.5 dx).

    **3D** (``dim = 3``). x across the tank (width W), y up (gravity :math:`(0, -g, 0)`), z
    the depth D (``depth``, in metres: 0.25 m, 10 layers at the default n). The column
    :math:`W\times H_0\times D` has the same compressed rows in every (x, z) column, mass
    :math:`\rho_0\Delta x^3`; the walls (:func:`._tank.tank_walls_3d`) lie under the whole
    plan and outside all four sides, vertical edges included, so every fluid particle sees a
    full support (``depth_boundary = 'walls'``, the default: a real tank). With
    ``depth_boundary = 'periodic'`` the side walls in z are left out and z is periodic (the
    defaults add ``{kind = 'periodic', axes = [2]}``; the depth must be at least two support
    radii): the 2D column extruded, at a third of the wall particles. The probes lie on the
    line :math:`(W/2, y, D/2)`; ``kinetic_energy`` is per :math:`\rho_0 g H_0^2 W D` and
    ``kinetic_energy_J`` in J. Measured: ``p_bottom`` +0.005 % at n = 12 (W = 0.5 m, D = 0.25 m,
    0.5 s), -0.07 % at n = 16 (1 s).
    """

    kind: Literal["hydrostatic"] = "hydrostatic"
    #: largest centre-line pressure error against the exact profile of the weakly
    #: compressible column, in units of rho0 g H0 (``p_profile_rms`` compares with the
    #: incompressible rho0 g (H0 - y), whose g H0 / 2 c0^2 model error does not converge away)
    primary_error: ClassVar[str | None] = "p_profile_max_wc"
    resolution: ClassVar[str | None] = "n"

    dim: Literal[2, 3] = Field(
        2, description="spatial dimension: 2 (x-y, y up) or 3 (z is the tank's depth) [-]"
    )
    t_end: float = Field(
        1.0, gt=0, description="simulated time [s] (about 3 sqrt(H0/g) for the default H0)"
    )
    H0: float = Field(1.0, gt=0, le=1e3, description="column height H0 at rest [m]")
    width: float = Field(1.0, gt=0, le=1e3, description="tank (and column) width W [m]")
    n: int = Field(40, ge=4, le=2000, description="particles across the height: dx = H0/n [-]")
    rho0: float = Field(1000.0, gt=0, description="reference density rho0 [kg/m^3]")
    g: float = Field(9.81, gt=0, description="gravitational acceleration (pointing -y) [m/s^2]")
    c0_factor: float = Field(
        10.0, gt=0, le=1000, description="artificial sound speed c0 = c0_factor sqrt(g H0) [-]"
    )
    nu: float = Field(1e-6, ge=0, description="kinematic viscosity nu [m^2/s] (water: 1e-6)")
    wall_height: float = Field(1.2, ge=1, le=10, description="side-wall height in units of H0 [-]")
    probes: int = Field(40, ge=2, le=10000, description="probe points on the centre line [-]")
    depth: float = Field(
        0.25,
        gt=0,
        le=1e3,
        description="3D only: tank (and column) depth D along z [m] (ignored in 2D)",
    )
    depth_boundary: Literal["walls", "periodic"] = depth_boundary_field("D")

    # ---- composition ------------------------------------------------------------------------
    def defaults(self) -> dict[str, Any]:
        from ._tank import tank_defaults

        return tank_defaults(
            self, kernel={"kind": "quintic_spline", "h_factor": 1.0}, alpha=0.3, cfl=0.125
        )

    def validate_composition(self, config) -> None:
        from ._tank import check_tank_composition

        check_tank_composition(self, config, "the hydrostatic scene", density_equation=False)

    @property
    def c0(self) -> float:
        return self.c0_factor * math.sqrt(self.g * self.H0)

    def spacing(self) -> float:
        return self.H0 / self.n

    def layers_z(self) -> int:
        r"""Particle layers across the depth (3D): :math:`\max(1, \mathrm{round}(D/\Delta x))`."""
        return max(1, round(self.depth / self.spacing()))

    def rows(self, eos: EquationOfState) -> tuple:
        """The compressed fluid rows ``(y, rho, p, H)`` under ``eos``
        (:func:`._tank.hydrostatic_rows`)."""
        from ._tank import hydrostatic_rows

        return hydrostatic_rows(
            self.n, self.spacing(), self.rho0, self.g, lambda q: eos.density(q, self.rho0, self.c0)
        )

    def build(self, ctx) -> ParticleSet:
        from ._lattice import wall_layers
        from ._tank import column_fluid, tank_particles, tank_walls

        dx = ctx.dx
        nx = max(1, int(round(self.width / dx)))
        y, rho, p, H = self.rows(ctx.require_eos("the hydrostatic scene"))
        # side walls follow the compressed fluid rows, then continue at dx above the surface:
        # a wall lattice offset from the rows leaves a small net vertical force on the fluid
        # next to the wall, which slides along a free-slip wall with nothing to stop it
        above = H + (np.arange(max(0, math.ceil(self.wall_height * self.n) - self.n)) + 0.5) * dx
        side_y = np.concatenate([y, above])
        layers = wall_layers(ctx)
        side_rho = np.concatenate([rho, np.full(len(above), self.rho0)])
        if self.dim == 3:
            return self._build_3d(dx, nx, y, rho, p, side_y, side_rho, layers)
        xw = tank_walls(dx, nx, len(side_y), layers, side_y)
        # wall particles stand for the volume of their lattice cell (the Adami boundary keeps
        # V = m / rho fixed): the side walls beside row k for dx by the row's thickness
        rho_w = np.full(len(xw), self.rho0)
        n_bottom = (nx + 2 * layers) * layers
        rho_w[n_bottom:] = np.tile(side_rho, 2 * layers)
        return tank_particles(column_fluid(dx, nx, y, rho, p), xw, self.rho0, dx, rho_w)

    def particle_count(self, ctx) -> int:
        """The n rows of the column on its nx (by nz) plan and the tank's walls, whose side
        walls stand beside the rows and then continue up to ``wall_height``."""
        from ._lattice import wall_layers
        from ._tank import tank_wall_count

        nx = max(1, int(round(self.width / ctx.dx)))
        side = self.n + max(0, math.ceil(self.wall_height * self.n) - self.n)
        nz = self.layers_z() if self.dim == 3 else 0
        walls = tank_wall_count(
            nx, wall_layers(ctx), side, nz, depth_walls=self.depth_boundary == "walls"
        )
        return nx * self.n * max(nz, 1) + walls

    def _build_3d(self, dx, nx, y, rho, p, side_y, side_rho, layers) -> ParticleSet:
        r"""The 3D tank: the compressed rows of :meth:`rows` on an nx by nz plan, walls from
        :func:`._tank.tank_walls_3d` (side walls beside the rows, as in 2D); mass
        :math:`\rho_0\Delta x^3`."""
        from ._tank import column_fluid, tank_particles, tank_walls_3d

        nz = self.layers_z()
        xw, row = tank_walls_3d(
            dx, nx, nz, layers, side_y, depth_walls=self.depth_boundary == "walls"
        )
        rho_w = np.where(row < 0, self.rho0, side_rho[np.maximum(row, 0)])
        return tank_particles(column_fluid(dx, nx, y, rho, p, nz), xw, self.rho0, dx, rho_w)

    def box(self):
        dx = self.spacing()
        nx = max(1, int(round(self.width / dx)))
        if self.dim == 3:
            return np.zeros(3), np.array(
                [nx * dx, self.wall_height * self.H0, self.layers_z() * dx]
            )
        return np.zeros(2), np.array([nx * dx, self.wall_height * self.H0])

    # ---- reference and errors -----------------------------------------------------------------
    def reference(self, y: np.ndarray) -> np.ndarray:
        """Hydrostatic pressure :math:`\\rho_0 g (H_0 - y)` [Pa]."""
        return self.rho0 * self.g * (self.H0 - np.asarray(y, dtype=float))

    def reference_wc(self, y: np.ndarray, eos: EquationOfState) -> np.ndarray:
        r"""The exact hydrostatic pressure of the weakly compressible column under ``eos``
        (same mass, height :math:`H` from :meth:`rows`), from :math:`dp/dy = -\rho(p) g`,
        :math:`p(H) = 0`, integrated with the equation of state's inverse
        (:func:`._tank.hydrostatic_pressure`) [Pa]. For Tait's equation this is
        :math:`p = B[(1 + \frac{\gamma - 1}{\gamma}\frac{\rho_0 g (H - y)}{B})^{\gamma/(\gamma-1)}
        - 1]`, for the linear one :math:`p = \rho_0 c_0^2(e^{g(H - y)/c_0^2} - 1)`."""
        from ._tank import hydrostatic_pressure

        H = self.rows(eos)[3]
        depth = np.maximum(H - np.asarray(y, dtype=float), 0.0)
        return hydrostatic_pressure(
            depth,
            lambda q: eos.density(q, self.rho0, self.c0),
            self.g,
            self.rho0 * self.g * self.H0,
        )

    def recorder(self) -> HydrostaticRecord:
        return HydrostaticRecord()

    def centre_x(self) -> float:
        return 0.5 * self.box()[1][0]

    def centre_line(self, y: np.ndarray) -> np.ndarray:
        """Points on the centre line: (W/2, y) in 2D, (W/2, y, D/2) in 3D."""
        y = np.asarray(y, dtype=float)
        cols = [np.full(len(y), self.centre_x()), y]
        if self.dim == 3:
            cols.append(np.full(len(y), 0.5 * self.box()[1][2]))
        return np.column_stack(cols)

    def profile(self, state, y: np.ndarray) -> np.ndarray:
        """Fluid pressure Shepard-interpolated on the centre line (:meth:`centre_line`)."""
        from ._tank import shepard

        return shepard(state, self.centre_line(y), "p", state.free)

    def errors(self, state, record: HydrostaticRecord) -> dict[str, float]:  # type: ignore[override]  # handed the record its own recorder() made
        from ._tank import linear_fit, shepard

        dx, R = state.dx, state.radius
        scale = self.rho0 * self.g * self.H0
        p, f = state.particles, state.free
        out: dict[str, float] = {}
        yi = np.linspace(R, self.H0 - R, self.probes)
        e = (self.profile(state, yi) - self.reference(yi)) / scale
        out["p_profile_rms"] = float(np.sqrt(np.nanmean(e * e)))
        out["p_profile_max"] = float(np.nanmax(np.abs(e)))
        yf = np.linspace(0.5 * dx, self.H0 - 0.5 * dx, self.probes)
        ef = (self.profile(state, yf) - self.reference(yf)) / scale
        out["p_profile_max_full"] = float(np.nanmax(np.abs(ef)))
        ewc = (self.profile(state, yi) - self.reference_wc(yi, state.eos)) / scale
        out["p_profile_max_wc"] = float(np.nanmax(np.abs(ewc)))
        bottom = self.centre_line(np.zeros(1))[0]
        out["p_bottom"] = linear_fit(state, bottom, "p", f) / scale - 1.0
        out["p_bottom_shepard"] = float(
            shepard(state, bottom[None, :], "p", [f, p.group("wall")])[0] / scale - 1.0
        )
        v = p["v"][f]
        ke = float(0.5 * (p["m"][f] * (v * v).sum(axis=1)).sum())
        out["kinetic_energy"] = ke / (scale * self.H0 * self.width)
        if self.dim == 3:  # per unit depth in 2D; over the 3D column's depth D
            out["kinetic_energy"] /= self.box()[1][2]
        out["kinetic_energy_J"] = ke
        out["max_speed"] = float(np.sqrt((v * v).sum(axis=1).max()) / math.sqrt(self.g * self.H0))
        d = record.drift(state)
        if d is not None:
            out["max_drift"] = float(np.sqrt((d * d).sum(axis=1).max()) / dx)
        return out

    # ---- figures ------------------------------------------------------------------------------
    def figures(self, state, record: HydrostaticRecord) -> list:  # type: ignore[override]  # handed the record its own recorder() made
        """The centre-line pressure against the reference; the particles coloured by pressure."""
        from sphframe.io.plotting import FieldPanel, Figure, comparison

        dx = state.dx
        y = np.linspace(0.5 * dx, self.H0 - 0.5 * dx, max(self.probes, 2 * self.n))
        scale = self.rho0 * self.g * self.H0
        yr = np.linspace(0.0, self.H0, 200)
        p, f = state.particles, state.free
        x, values, where = p["x"][f], p["p"][f] / scale, "fluid (walls grey)"
        walls = np.delete(p["x"], f, axis=0)  # the fixed particles (f: a slice)
        if self.dim == 3:
            from ._depth import mid_depth_layer

            keep = mid_depth_layer(self, x, dx)
            x, values, where = x[keep][:, :2], values[keep], "mid-depth slice"
            walls = walls[mid_depth_layer(self, walls, dx)][:, :2]
        return [
            Figure(
                "hydrostatic_profile",
                size=(5.5, 4.0),
                panels=[
                    comparison(
                        y / self.H0,
                        self.profile(state, y) / scale,
                        self.reference(yr) / scale,
                        xlabel="y / H0",
                        ylabel="p / (rho0 g H0)",
                        xs_ref=yr / self.H0,
                        title=f"centre-line pressure at t = {state.t:.3g} s",
                        labels=("SPH (Shepard, fluid)", "rho0 g (H0 - y)"),
                    )
                ],
            ),
            Figure(
                "hydrostatic_particles",
                [
                    FieldPanel(
                        x,
                        values,
                        label=r"pressure $p\,/\,\rho_0 g H_0$ [-]",
                        title=f"{where} at t = {state.t:.3g} s",
                        spacing=dx,
                        walls=walls,
                    )
                ],
            ),
        ]
