"""The Taylor–Green vortex: a decaying, exact Navier–Stokes solution on a periodic square."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene
from sphframe.interfaces.recorder import Recorder, TimeSamples

from ._lattice import lattice_volume


class TaylorGreenRecord(Recorder):
    """One run's record: (t, mode amplitude, max speed) after every step, and the errors at
    the report times."""

    def __init__(self, L: float, at_times: TimeSamples):
        self.L = L
        self.history: list[tuple[float, float, float]] = []
        self.at_times = at_times

    def record(self, state) -> None:
        from sphframe.reference import taylor_green as ref

        f = state.free
        x, v = state.particles["x"][f], state.particles["v"][f]
        self.history.append(
            (state.t, ref.amplitude(x, v, self.L), float(np.sqrt((v * v).sum(axis=1)).max()))
        )
        self.at_times.update(state)


class TaylorGreen(Scene):
    r"""Decaying Taylor–Green vortex on the periodic square :math:`[0, L)^2` (Re = 100).

    Initial state: the exact solution at t = 0 (:mod:`sphframe.reference.taylor_green`),

    .. math::
        u = -U e^{bt}\cos(2\pi x/L)\sin(2\pi y/L),\quad
        v = U e^{bt}\sin(2\pi x/L)\cos(2\pi y/L),\quad
        p = -\tfrac14\rho_0 U^2 e^{2bt}\big(\cos(4\pi x/L) + \cos(4\pi y/L)\big),

    :math:`b = -8\pi^2\nu/L^2 = -8\pi^2/Re` for U = L = 1, on an ``n`` x ``n`` lattice
    :math:`((i + \frac12)\Delta x, (j + \frac12)\Delta x)`, :math:`\Delta x = L/n`.
    Reference: the speed peaks at :math:`U e^{bt}`.

    Default composition (errors at t = 0.5 with 50 x 50 particles in ``docs/validation.md``)
    -----------------------------------------------------------------------------------------
    * ``quintic_spline``, h = dx (support 3 dx); ``cell_list`` with a 0.2 skin;
    * ``continuity`` (form 3) + ``delta_sph`` (:math:`\delta = 0.1`) + ``linear_eos``
      :math:`p = c_0^2(\rho - \rho_0)` with :math:`c_0 = 10U` (``c0_factor``; Mach 0.1);
    * ``momentum`` (symmetric pressure gradient, Morris viscosity), no artificial viscosity:
      the only dissipation meant to act is :math:`\nu` itself;
    * ``particle_shifting`` (coefficient 12): positions move with :math:`\mathbf v +
      \delta\mathbf v`, the velocity corrected by :math:`(\delta\mathbf v\cdot\nabla)\mathbf v`;
    * ``kdk`` leapfrog, adaptive dt (acoustic CFL: :math:`0.125\cdot 3\Delta x/(c_0 + U)`).

    Why each piece (figures measured at 50 x 50, t = 0.5; see ``docs/validation.md``): the
    flow stretches the lattice exponentially at the four hyperbolic points (strain rate
    :math:`2\pi U/L`, a factor 23 by t = 0.5). With plain WCSPH (summation density, linear
    EOS, momentum) the particles gather in lines along the streamlines from t ~ 0.1 and the
    vortex is gone by t = 0.5: 69 % decay error; a background pressure :math:`p_b = \rho_0U^2`
    added to the EOS makes it worse (77 %). Shifting keeps the particles spread, and its
    anti-clumping term (R = 0.2, n = 4) is what matters (R = 0: 10 %); the shifting
    coefficient 12 beats Sun et al.'s 4 (2.2 % decay, 2.9 % amplitude error). With summation
    density the shifted particles carry a noisy pressure (the mode amplitude is right,
    0.3 %, but max|v| is off by 40 %); integrating the density with :math:`\delta`-SPH
    diffusion damps that noise, as EDAC's pressure diffusion does. The initial pressure
    matters less: from p = 0 an acoustic transient raises the L1 error from 0.5 % to 1.3 %
    and leaves the decay as accurate. With
    ``initial_pressure`` the density starts at :math:`\rho_0 + p/c_0^2` (the masses follow, on
    the lattice volume :math:`1/\sum_j W_{ij}`), so the state starts in acoustic equilibrium.

    Errors (all relative to the exact peak speed :math:`U e^{bt}` at the time they are taken)
    -----------------------------------------------------------------------------------------
    ``decay_error``: :math:`|\max_i|\mathbf v_i| / (U e^{bt}) - 1|` (PySPH's decay measure);
    ``amplitude_error``: the same for the least-squares amplitude of the Taylor–Green mode in
    the particle velocities (not raised by particle noise); ``L1``: the mean over particles of
    :math:`|\mathbf v_i - \mathbf u(\mathbf x_i, t)|`; ``decay_rate``: the slope of a
    least-squares line through :math:`\ln A(t)` over every step, and ``decay_rate_error``
    :math:`|b_\mathrm{fit}/b - 1|`. ``@t=...`` entries are taken at ``report_times``.

    Taylor & Green (1937), Proc. R. Soc. Lond. A 158, 499; Adami, Hu & Adams (2013),
    J. Comput. Phys. 241, 292 (the SPH test); Sun, Colagrossi, Marrone & Zhang (2017),
    Comput. Methods Appl. Mech. Engrg. 315, 25 (shifting with delta-SPH).
    """

    kind: Literal["taylor_green"] = "taylor_green"
    #: mean |v_i - u(x_i, t)| over the particles, relative to U e^(bt) (the decay error, a
    #: maximum, is not monotone in resolution)
    primary_error: ClassVar[str | None] = "L1"
    resolution: ClassVar[str | None] = "n"

    dim: Literal[2] = Field(2, description="spatial dimension (this problem is 2D)")
    t_end: float = Field(0.5, gt=0, description="simulated end time [s]")
    n: int = Field(
        50, ge=8, le=2000, description="particles per side of the square: spacing L/n [-]"
    )
    Re: float = Field(100.0, gt=0, le=1e5, description="Reynolds number U L / nu [-]")
    U: float = Field(1.0, gt=0, description="initial peak speed U [m/s]")
    L: float = Field(1.0, gt=0, description="side of the periodic square L [m]")
    rho0: float = Field(1.0, gt=0, description="reference density rho0 [kg/m^3]")
    c0_factor: float = Field(
        10.0,
        ge=1,
        le=1000,
        description="artificial sound speed in units of U: c0 = c0_factor U (Mach 1/c0_factor) [-]",
    )
    initial_pressure: bool = Field(
        True,
        description="start from the exact pressure, encoded "
        "in the density as rho0 + p/c0^2 (False: uniform rho0)",
    )
    perturb: float = Field(
        0.0,
        ge=0,
        le=0.5,
        description="random displacement of the initial "
        "lattice, as a fraction of the spacing (0: none) [-]",
    )
    seed: int = Field(1, description="seed of the random perturbation [-]")
    report_times: list[float] = Field(
        [0.1, 0.25], description="times at which errors are also recorded [s]"
    )

    # ---- physics --------------------------------------------------------------------------
    @property
    def nu(self) -> float:
        """Kinematic viscosity :math:`UL/Re` [m^2/s]."""
        return self.U * self.L / self.Re

    @property
    def c0(self) -> float:
        return self.c0_factor * self.U

    def defaults(self) -> dict[str, Any]:
        return {
            "kernel": {"kind": "quintic_spline", "h_factor": 1.0},
            "neighbour_search": {"kind": "cell_list", "skin": 0.2},
            "equations": [
                {"kind": "continuity", "form": 3},
                {"kind": "delta_sph", "delta": 0.1},
                {"kind": "linear_eos"},
                {"kind": "momentum"},
                {"kind": "particle_shifting", "coefficient": 12.0},
            ],
            "boundaries": [{"kind": "periodic", "axes": [0, 1]}],
            "integrator": {"kind": "kdk"},
            "time_step": {"kind": "adaptive"},
        }

    def validate_composition(self, config) -> None:
        axes = {a for b in config.boundaries for a in b.periodic_axes()}
        if axes != {0, 1}:
            raise ValueError(
                "boundaries: the Taylor-Green box is periodic in x and y: compose "
                "{kind = 'periodic', axes = [0, 1]}"
            )
        if not any(e.kind == "momentum" for e in config.equations):
            raise ValueError("equations: the taylor_green scene needs 'momentum'")

    def spacing(self) -> float:
        return self.L / self.n

    def box(self):
        return np.zeros(2), np.full(2, self.L)

    def constants(self) -> dict[str, Any]:
        return {"rho0": self.rho0, "c0": self.c0, "nu": self.nu, "g": np.zeros(2)}

    def build(self, ctx) -> ParticleSet:
        from sphframe.reference import taylor_green as ref

        dx = ctx.dx
        s = (np.arange(self.n) + 0.5) * dx
        X, Y = np.meshgrid(s, s, indexing="ij")
        x = np.column_stack([X.ravel(), Y.ravel()])
        if self.perturb > 0:
            rng = np.random.default_rng(self.seed)
            x = np.mod(x + self.perturb * dx * rng.uniform(-1, 1, x.shape), self.L)
        v = ref.velocity(x, 0.0, self.U, self.L, self.nu)
        rho = np.full(len(x), self.rho0)
        if self.initial_pressure:
            rho = rho + ref.pressure(x, 0.0, self.U, self.L, self.nu, self.rho0) / self.c0**2
        fields = {
            "x": x,
            "v": v,
            "m": rho * lattice_volume(ctx),
            "rho": rho,
            "p": (rho - self.rho0) * self.c0**2,
        }
        return ParticleSet.from_groups(2, {"fluid": fields})

    def particle_count(self, ctx) -> int:
        """The n by n fluid lattice (the square is periodic: no walls)."""
        return self.n * self.n

    # ---- reference ------------------------------------------------------------------------
    def _errors_at(self, state) -> dict[str, float]:
        from sphframe.reference import taylor_green as ref

        f = state.free
        x, v = state.particles["x"][f], state.particles["v"][f]
        umax = ref.max_speed(state.t, self.U, self.L, self.nu)
        ve = ref.velocity(x, state.t, self.U, self.L, self.nu)
        speed = np.sqrt((v * v).sum(axis=1))
        return {
            "decay_error": float(abs(speed.max() / umax - 1.0)),
            "amplitude_error": float(abs(ref.amplitude(x, v, self.L) / umax - 1.0)),
            "L1": float(np.sqrt(((v - ve) ** 2).sum(axis=1)).mean() / umax),
        }

    def recorder(self) -> TaylorGreenRecord:
        return TaylorGreenRecord(self.L, TimeSamples(self.report_times, self._errors_at))

    def errors(self, state, record: TaylorGreenRecord) -> dict[str, float]:  # type: ignore[override]  # handed the record its own recorder() made
        from sphframe.reference import taylor_green as ref

        out = {}
        for tr, e in record.at_times.items():
            out.update({f"{k}@t={tr:g}": val for k, val in e.items()})
        out.update(self._errors_at(state))
        if len(record.history) >= 2:
            t, a, _ = np.array(record.history).T
            ok = a > 0
            if ok.sum() >= 2:
                b_fit = float(np.polyfit(t[ok], np.log(a[ok]), 1)[0])
                out["decay_rate"] = b_fit
                out["decay_rate_error"] = float(abs(b_fit / ref.decay_rate(self.L, self.nu) - 1))
        return out

    def figures(self, state, record: TaylorGreenRecord) -> list:  # type: ignore[override]  # handed the record its own recorder() made
        """``taylor_green_decay``: the mode amplitude and the peak particle speed against
        :math:`Ue^{bt}`, and their relative errors; ``taylor_green_speed_error``: the velocity
        error of every particle at the end."""
        from sphframe.io.plotting import Curve, FieldPanel, Figure, LinePanel
        from sphframe.reference import taylor_green as ref

        out = []
        if record.history:
            t, a, vmax = np.array(record.history).T
            exact = self.U * np.exp(ref.decay_rate(self.L, self.nu) * t)
            out.append(
                Figure(
                    "taylor_green_decay",
                    size=(10.0, 4.0),
                    panels=[
                        LinePanel(
                            [
                                Curve(
                                    t, exact / self.U, "U exp(bt)", "k-", width=1.2, reference=True
                                ),
                                Curve(t, a / self.U, "mode amplitude (SPH)", "-", color="C0"),
                                Curve(t, vmax / self.U, "max |v| (SPH)", "--", color="C1"),
                            ],
                            title=f"Taylor-Green decay, Re = {self.Re:g}, {self.n} x {self.n}",
                            xlabel="t [s]",
                            ylabel="speed / U",
                            grid=True,
                        ),
                        LinePanel(
                            [
                                Curve(t, a / exact - 1, "amplitude", "-", color="C0"),
                                Curve(t, vmax / exact - 1, "max |v|", "--", color="C1"),
                            ],
                            xlabel="t [s]",
                            ylabel="relative error",
                            grid=True,
                            hlines=(0.0,),
                        ),
                    ],
                )
            )
        f = state.free
        x, v = state.particles["x"][f], state.particles["v"][f]
        ve = ref.velocity(x, state.t, self.U, self.L, self.nu)
        err = np.sqrt(((v - ve) ** 2).sum(axis=1)) / ref.max_speed(state.t, self.U, self.L, self.nu)
        out.append(
            Figure(
                "taylor_green_speed_error",
                [
                    FieldPanel(
                        x,
                        err,
                        label="relative speed error [-]",
                        spacing=state.dx,
                        title=f"|v - u_exact| / (U e^(bt)) at t = {state.t:.3g} s",
                    )
                ],
            )
        )
        return out
