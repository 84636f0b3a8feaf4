"""Plane Poiseuille flow driven by a body force, started from rest (Morris et al. 1997)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene
from sphframe.interfaces.recorder import Recorder, TimeSamples

from ._lattice import lattice_volume, wall_layers


class PoiseuilleRecord(Recorder):
    """One run's record: the errors and the velocity profile (t, y_i, u_i of every fluid
    particle) at each report time."""

    def __init__(self, at_times: TimeSamples):
        self.at_times = at_times

    def record(self, state) -> None:
        self.at_times.update(state)

    def errors_at(self) -> list[tuple[float, dict[str, float]]]:
        return [(tr, e) for tr, (e, _) in self.at_times.items()]

    def profiles(self) -> list[tuple[float, tuple]]:
        return [(tr, prof) for tr, (_, prof) in self.at_times.items()]


class Poiseuille(Scene):
    r"""Body-force-driven flow between no-slip plates at y = 0 and y = L, periodic in x,
    started from rest (Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214).

    :math:`L = 10^{-3}` m, :math:`\nu = 10^{-6}` m²/s, :math:`\rho_0 = 1000` kg/m³,
    :math:`F = 10^{-4}` m/s² along x, so :math:`u_\max = FL^2/(8\nu) = 1.25\times10^{-5}`
    m/s and :math:`Re = u_\max L/\nu = 0.0125`. Reference: the transient series solution
    (:mod:`sphframe.reference.poiseuille`; Morris et al. eq. 21 written for +x)

    .. math::
        u(y, t) = \frac{F}{2\nu}y(L - y) - \sum_{n\ge0}\frac{4FL^2}{\nu\pi^3(2n+1)^3}
            \sin\frac{(2n+1)\pi y}{L}\,e^{-(2n+1)^2\pi^2\nu t/L^2},

    which starts at 0 and reaches the parabola within :math:`5\times10^{-5}u_\max` by
    t = 1 s (the default end).

    Particles: ``n`` rows of fluid at :math:`y = (j + \frac12)\Delta x`, :math:`\Delta x =
    L/n`, and :math:`\lceil\kappa h/\Delta x\rceil` rows of wall particles beyond each plate
    (group ``wall``; each plate lies half a spacing from its first row), ``columns`` wide along
    the periodic x. Masses :math:`\rho_0 V` with V the lattice volume :math:`1/\sum_j W_{ij}`,
    so summation density starts at :math:`\rho_0`.

    Default composition: ``quintic_spline`` (h = dx, as Morris et al.), ``summation_density``,
    ``linear_eos`` :math:`p = c_0^2(\rho - \rho_0)` (Morris et al.'s equation of state up to
    its constant), ``momentum`` (Morris viscosity; the body force enters through the scene
    constant ``body_force``), ``adami_wall`` with no-slip (the wall velocity
    :math:`2\mathbf v_\mathrm{wall} - \tilde{\mathbf v}` enters the viscous term),
    ``periodic`` along x, ``kdk``. The sound speed follows Morris et al.'s rule for a density
    variation :math:`\delta` (``density_variation``, 1 %):
    :math:`c_0^2 = \max(u_\max^2, \nu u_\max/L, FL)/\delta`, here set by the body-force
    term: :math:`c_0 = \sqrt{FL/\delta} = 3.16\times10^{-3}` m/s. The time step is viscous:
    ``viscous = 0.0139`` of the adaptive policy is :math:`0.125\,h^2/\nu` for the quintic
    kernel with h = dx (support :math:`R = 3h`), Morris et al.'s limit. The policy's default
    0.0625 (:math:`0.56\,h^2/\nu` here) is unstable from the first steps, and 0.03
    (:math:`0.27\,h^2/\nu`) diverges after t ~ 0.5 s. No artificial viscosity: the flow is
    laminar and the result depends on :math:`\nu` alone.

    Errors, in units of :math:`u_\max`, over the fluid particles (particle-wise; the flow is
    parallel, so the particles keep their rows): ``Linf``/``L2`` of
    :math:`u_i - u(y_i, t)` at the end and at ``report_times`` (``@t=``), ``*_vs_steady``
    against the steady parabola, ``Linf_vy`` the largest cross-stream speed.
    """

    kind: Literal["poiseuille"] = "poiseuille"
    #: largest |u_i - u(y_i, t_end)| over the fluid, in units of u_max, against the series
    primary_error: ClassVar[str | None] = "Linf"
    resolution: ClassVar[str | None] = "n"

    dim: Literal[2] = Field(2, description="spatial dimension (this problem is 2D)")
    t_end: float = Field(1.0, gt=0, description="simulated end time [s]")
    n: int = Field(
        20, ge=4, le=1000, description="fluid particles across the channel: spacing L/n [-]"
    )
    columns: int = Field(
        12,
        ge=4,
        le=10000,
        description="particle columns along the periodic "
        "x direction (the channel is columns * L/n long) [-]",
    )
    L: float = Field(1e-3, gt=0, description="channel width L [m]")
    nu: float = Field(1e-6, gt=0, description="kinematic viscosity nu [m^2/s]")
    rho0: float = Field(1000.0, gt=0, description="reference density rho0 [kg/m^3]")
    F: float = Field(1e-4, gt=0, description="driving body force per unit mass F (along x) [m/s^2]")
    density_variation: float = Field(
        0.01,
        gt=0,
        le=0.1,
        description="target relative density variation delta that sets c0 (Morris et al. 1997) [-]",
    )
    upper_wall: Literal["no_slip", "free_slip"] = Field(
        "no_slip",
        description="the plate at y = L: no-slip, or free-slip (its particles are the group "
        "'upper', with an adami_wall of no_slip = false): the flow is then the lower half of "
        "a no-slip channel of width 2L",
    )
    report_times: list[float] = Field(
        [0.0225, 0.045, 0.1125, 0.225, 0.5],
        description="times at which errors are also recorded [s]",
    )

    @property
    def width(self) -> float:
        """The no-slip channel whose lower part the flow is: L, or 2L with a free-slip upper
        plate (the plane of symmetry of the wider channel, where du/dy = 0)."""
        return self.L if self.upper_wall == "no_slip" else 2.0 * self.L

    @property
    def u_max(self) -> float:
        return self.F * self.width**2 / (8.0 * self.nu)

    @property
    def c0(self) -> float:
        u = self.u_max
        scale = max(u * u, self.nu * u / self.L, self.F * self.L)
        return float(np.sqrt(scale / self.density_variation))

    def defaults(self) -> dict[str, Any]:
        return {
            "kernel": {"kind": "quintic_spline", "h_factor": 1.0},
            "neighbour_search": {"kind": "cell_list", "skin": 0.2},
            "equations": [
                {"kind": "summation_density"},
                {"kind": "linear_eos"},
                {"kind": "momentum"},
            ],
            "boundaries": [
                {"kind": "periodic", "axes": [0]},
                {"kind": "adami_wall", "no_slip": True},
                *(
                    [{"kind": "adami_wall", "no_slip": False, "group": "upper"}]
                    if self.upper_wall == "free_slip"
                    else []
                ),
            ],
            "integrator": {"kind": "kdk"},
            # 0.125 h^2 / nu with R = 3h (Morris et al. 1997); see the class docstring
            "time_step": {"kind": "adaptive", "viscous": 0.0139},
        }

    def validate_composition(self, config) -> None:
        if {a for b in config.boundaries for a in b.periodic_axes()} != {0}:
            raise ValueError(
                "boundaries: the Poiseuille channel is periodic in x only: "
                "compose {kind = 'periodic', axes = [0]}"
            )
        if not any(b.kind == "adami_wall" for b in config.boundaries):
            raise ValueError("boundaries: the Poiseuille channel needs walls ('adami_wall')")
        if not any(e.kind == "momentum" for e in config.equations):
            raise ValueError("equations: the poiseuille scene needs 'momentum'")

    def spacing(self) -> float:
        return self.L / self.n

    def box(self):
        dx = self.spacing()
        return np.zeros(2), np.array([self.columns * dx, self.L])  # periodic along x only

    def constants(self) -> dict[str, Any]:
        return {
            "rho0": self.rho0,
            "c0": self.c0,
            "nu": self.nu,
            "g": np.zeros(2),
            "body_force": np.array([self.F, 0.0]),
        }

    def build(self, ctx) -> ParticleSet:
        dx = ctx.dx
        layers = wall_layers(ctx)
        radius = ctx.radius
        if self.columns * dx < 2.5 * radius:
            raise ValueError(
                f"scene.columns: the periodic length {self.columns} dx must be at "
                f"least 2.5 kernel radii ({2.5 * radius / dx:.1f} dx)"
            )
        xs = (np.arange(self.columns) + 0.5) * dx
        yf = (np.arange(self.n) + 0.5) * dx
        yw = np.concatenate(
            [-(np.arange(layers) + 0.5) * dx, self.L + (np.arange(layers) + 0.5) * dx]
        )
        vol = lattice_volume(ctx)
        parts = {}
        plates = [("wall", yw)]
        if self.upper_wall == "free_slip":
            plates = [("wall", yw[:layers]), ("upper", yw[layers:])]
        for name, ys in (("fluid", yf), *plates):
            X, Y = np.meshgrid(xs, ys, indexing="ij")
            x = np.column_stack([X.ravel(), Y.ravel()])
            k = len(x)
            parts[name] = {
                "x": x,
                "v": np.zeros((k, 2)),
                "m": np.full(k, self.rho0 * vol),
                "rho": np.full(k, self.rho0),
                "p": np.zeros(k),
            }
        return ParticleSet.from_groups(2, parts)

    def particle_count(self, ctx) -> int:
        """``columns`` by n fluid particles and ``columns`` by 2 layers of plate particles."""
        return self.columns * (self.n + 2 * wall_layers(ctx))

    # ---- reference ------------------------------------------------------------------------
    def reference(self, y: np.ndarray, t: float) -> np.ndarray:
        from sphframe.reference import poiseuille as ref

        return ref.velocity(y, t, self.F, self.width, self.nu)

    def _errors_at(self, state, t: float) -> dict[str, float]:
        f = state.free
        x, v = state.particles["x"][f], state.particles["v"][f]
        err = (v[:, 0] - self.reference(x[:, 1], t)) / self.u_max
        return {
            "Linf": float(np.abs(err).max()),
            "L2": float(np.sqrt(np.mean(err**2))),
            "Linf_vy": float(np.abs(v[:, 1]).max() / self.u_max),
        }

    def _sample(self, state) -> tuple[dict[str, float], tuple]:
        f = state.free
        return self._errors_at(state, state.t), (
            state.t,
            state.particles["x"][f, 1].copy(),
            state.particles["v"][f, 0].copy(),
        )

    def recorder(self) -> PoiseuilleRecord:
        return PoiseuilleRecord(TimeSamples(self.report_times, self._sample))

    def errors(self, state, record: PoiseuilleRecord) -> dict[str, float]:  # type: ignore[override]  # handed the record its own recorder() made
        out = {}
        for tr, e in record.errors_at():
            out.update({f"{k}@t={tr:g}": val for k, val in e.items() if k != "Linf_vy"})
        out.update(self._errors_at(state, state.t))
        steady = self._errors_at(state, np.inf)
        out.update({f"{k}_vs_steady": val for k, val in steady.items() if k != "Linf_vy"})
        return out

    def figures(self, state, record: PoiseuilleRecord) -> list:  # type: ignore[override]  # handed the record its own recorder() made
        """``poiseuille_profiles``: u(y) of every fluid particle at the report times and at the
        end (markers) against the series solution (lines), in units of u_max."""
        from sphframe.io.plotting import Curve, Figure, LinePanel

        f = state.free
        profiles = dict(record.profiles())
        profiles[state.t] = (state.t, state.particles["x"][f, 1], state.particles["v"][f, 0])
        yy = np.linspace(0.0, self.L, 201)
        curves = []
        for k, (_, (t, y, u)) in enumerate(sorted(profiles.items())):
            c = f"C{k % 10}"
            curves.append(
                Curve(
                    yy / self.L,
                    self.reference(yy, t) / self.u_max,
                    style="-",
                    color=c,
                    width=1,
                    reference=True,
                )
            )
            curves.append(
                Curve(
                    y / self.L,
                    u / self.u_max,
                    label=f"t = {t:.4g} s",
                    style="o",
                    color=c,
                    marker_size=3,
                    hollow=True,
                )
            )
        return [
            Figure(
                "poiseuille_profiles",
                size=(6.0, 4.5),
                panels=[
                    LinePanel(
                        curves,
                        xlabel="y / L",
                        ylabel="u / u_max",
                        grid=True,
                        legend_size=8,
                        title=f"Poiseuille flow, {self.n} particles across "
                        "(lines: series solution)",
                    )
                ],
            )
        ]
