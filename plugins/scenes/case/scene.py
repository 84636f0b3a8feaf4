r"""The ``case`` scene: a problem posed by its config — a domain, fluid regions, walls and
obstacles — instead of by a ``Scene`` subclass."""

from __future__ import annotations

import math
import sys
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene
from sphframe.interfaces.recorder import Recorder

from .models import AnyPart, Vector

#: the largest lattice (points, the wall layers' margin included) on which
#: :meth:`Case.particle_count` counts exactly; a finer case is counted on a coarser lattice
#: and scaled (counting takes about 50 bytes a lattice point: 32 MB for the 667,800 of the
#: 3D building example, 0.2 GB at this limit)
COUNT_LATTICE_POINTS = 4_000_000


class Domain(BaseModel):
    """The box the fluid lives in (walls may stand outside it, beside its faces)."""

    model_config = ConfigDict(extra="forbid")

    lo: Vector = Field(description="lower corner [m]")
    hi: Vector = Field(description="upper corner [m]")


def _default_geometry() -> list[Any]:
    """The default parts as plain data (validated into models: ``validate_default``), so
    that a form showing the default can write it as TOML."""
    return [
        {"kind": "wall_box", "name": "tank", "lo": [0.0, 0.0], "hi": [0.4, 0.3]},
        {"kind": "fluid_box", "name": "water", "lo": [0.0, 0.0], "hi": [0.1, 0.2]},
    ]


class Case(Scene):
    r"""A case posed by its config: fluid regions, walls and obstacles in a domain box.

    **Geometry** (:mod:`.models`, :mod:`.walls`). Every particle sits on one lattice of spacing
    ``dx`` anchored at the domain's lower corner, :math:`\mathbf{lo} + (\mathbf i +
    \tfrac12)\Delta x`. Fluid regions (``fluid_box``, ``fluid_polygon`` in 2D;
    ``fluid_box``, ``fluid_cylinder``, ``fluid_sphere`` in 3D) are filled at the lattice points
    they cover; walls (``wall_box``: a box outline with chosen open sides; ``wall_polyline``,
    ``wall_polygon`` in 2D; ``wall_mesh``: a closed triangle mesh read with meshio in 3D) and
    obstacles (``obstacle_box``, ``obstacle_polygon``, ``obstacle_circle``,
    ``obstacle_cylinder``, ``obstacle_sphere``, ``obstacle_mesh``) take the lattice points of
    their solid within :math:`\lceil\kappa h/\Delta x\rceil` cells of the fluid's space: a full
    kernel support of wall particles for the generalised wall boundary of Adami, Hu & Adams
    (2012). Fluid is not filled where an obstacle is; fluid inside a wall is refused unless
    ``remove_overlap``.

    **Initial state** (:mod:`.fill`). Each region at hydrostatic rest below its own free
    surface, :math:`p = \rho_0|\mathbf g|\,d`, :math:`\rho = \rho(p)` from the composed
    equation of state's inverse; a ``fluid_box`` under gravity along :math:`-y` has its rows
    compressed as the built-in tank scenes' columns (so the dam-break case's particles are the
    built-in ``dam_break``'s); an optional initial velocity per region. Mass
    :math:`\rho_0\Delta x^d`.

    **Physics.** :math:`\rho_0`, gravity (default :math:`(0, -9.81)`, y up), :math:`\nu`, and
    the sound speed :math:`c_0` (given, or ``c0_factor`` times the velocity scale: the stated
    ``flow_speed``, else the free-fall speed :math:`\sqrt{2|\mathbf g|H}` from the tallest fluid
    region's height H). The composition defaults to the built-in dam break's (weakly
    compressible SPH, Tait, density diffusion, free-slip Adami walls, kick-drift-kick); the
    ``periodic`` axes add a periodic boundary.

    **Validation** (:mod:`.validate`): before any particle is built, each mistake is refused
    naming the part by index and name and the rule (exit 2, nothing written).

    **Reference.** A case has no analytic reference of its own and reports no scene errors
    (gauges with measured series give errors); ``reference = 'martin_moyce'`` makes a
    dam-break case report its front against Martin & Moyce (1952) exactly as the built-in
    ``dam_break`` does (its errors, record and figures, for the column of the first fluid
    part: width a, height 2a, at the domain's corner).
    """

    kind: Literal["case"] = "case"
    dim: Literal[2, 3] = Field(2, description="spatial dimension: 2 (x-y, y up) or 3 [-]")
    t_end: float = Field(0.5, gt=0, le=1e4, description="simulated end time [s]")
    dx: float = Field(0.01, gt=0, description="particle spacing dx [m]")
    domain: Domain = Field(
        default_factory=lambda: {"lo": [0.0, 0.0], "hi": [0.4, 0.3]},
        validate_default=True,
        description="the domain box the fluid lives in [m]",
    )
    gravity: Vector | None = Field(
        None, description="gravitational acceleration (default: (0, -9.81[, 0]), y up) [m/s^2]"
    )
    periodic: list[Literal[0, 1, 2]] = Field(
        [], description="periodic axes of the domain (0 = x, 1 = y, 2 = z) [-]"
    )
    rho0: float = Field(1000.0, gt=0, description="reference density rho0 [kg/m^3]")
    c0: float | None = Field(
        None,
        gt=0,
        description="artificial sound speed (default: c0_factor * the velocity scale) [m/s]",
    )
    c0_factor: float = Field(10.0, gt=0, le=1000, description="c0 over the velocity scale [-]")
    flow_speed: float | None = Field(
        None,
        gt=0,
        description="the velocity scale U (default: the free-fall speed sqrt(2 g H) of the "
        "tallest fluid region) [m/s]",
    )
    nu: float = Field(1e-6, ge=0, description="kinematic viscosity nu [m^2/s] (water: 1e-6)")
    remove_overlap: bool = Field(
        False,
        description="remove the fluid particles that lie inside a wall (and say how many) "
        "instead of refusing the case [-]",
    )
    reference: Literal["none", "martin_moyce"] = Field(
        "none",
        description="the scene's own reference: none, or martin_moyce (a dam break's front, "
        "as the built-in dam_break scene reports it) [-]",
    )
    geometry: list[AnyPart] = Field(
        default_factory=_default_geometry,
        validate_default=True,
        min_length=1,
        description="the fluid regions, walls and obstacles (default: a small 2D dam break, "
        "a 0.1 x 0.2 m column in a 0.4 x 0.3 m tank open at the top)",
    )

    @model_validator(mode="after")
    def _geometry(self):
        from .validate import problems

        found = problems(self)
        if found:
            raise ValueError("\n  ".join(found))
        return self

    # ---- physics ----------------------------------------------------------------------------
    def gravity_vector(self) -> list[float]:
        if self.gravity is not None:
            return [float(v) for v in self.gravity]
        return [0.0, -9.81] if self.dim == 2 else [0.0, -9.81, 0.0]

    def g(self) -> float:
        return float(np.sqrt(np.sum(np.square(self.gravity_vector()))))

    def free_fall_speed(self) -> float:
        r""":math:`\sqrt{2|\mathbf g|H}`, H the largest extent along gravity of a fluid region."""
        g = np.asarray(self.gravity_vector(), dtype=float)
        gm = float(np.sqrt((g * g).sum()))
        if gm == 0:
            return 0.0
        H = 0.0
        for p in self.geometry:
            if p.role == "fluid":
                lo, hi = p.bounds()
                H = max(H, float(np.abs((hi - lo) @ (g / gm))))
        return math.sqrt(2.0 * gm * H)

    @property
    def sound_speed(self) -> float:
        if self.c0 is not None:
            return float(self.c0)
        u = self.flow_speed if self.flow_speed is not None else self.free_fall_speed()
        if u <= 0:
            raise ValueError("scene.c0: no gravity and no velocity scale: give c0 or flow_speed")
        return self.c0_factor * u

    def constants(self) -> dict[str, Any]:
        return {
            "rho0": self.rho0,
            "c0": self.sound_speed,
            "g": self.gravity_vector(),
            "nu": self.nu,
        }

    def velocity_scale(self) -> float | None:
        return self.flow_speed

    def spacing(self) -> float:
        return self.dx

    def box(self):
        return np.asarray(self.domain.lo, dtype=float), np.asarray(self.domain.hi, dtype=float)

    # ---- composition ------------------------------------------------------------------------
    def defaults(self) -> dict[str, Any]:
        """The built-in dam break's composition (:func:`._tank.tank_defaults`), with a
        periodic boundary over ``periodic``."""
        from types import SimpleNamespace

        from sphframe_plugins.scenes._tank import tank_defaults

        out = tank_defaults(
            SimpleNamespace(dim=self.dim, depth_boundary="walls"),
            kernel={"kind": "cubic_spline", "h_factor": 1.3},
            alpha=0.05,
            cfl=0.25,
            momentum={"wall_suction": False},
            wall={"negative_pressure": False},
        )
        if self.periodic:
            out["boundaries"].append({"kind": "periodic", "axes": sorted(self.periodic)})
        return out

    def validate_composition(self, config) -> None:
        from sphframe.interfaces import EquationOfState

        kinds = [e.kind for e in config.equations]
        if "momentum" not in kinds:
            raise ValueError("equations: a case needs 'momentum'")
        if not any(isinstance(e, EquationOfState) for e in config.equations):
            raise ValueError("equations: a case needs an equation of state (e.g. 'tait')")
        if not ({"continuity", "summation_density"} & set(kinds)):
            raise ValueError("equations: a case needs 'continuity' or 'summation_density'")
        if any(p.role != "fluid" for p in self.geometry) and not any(
            b.kind == "adami_wall" for b in config.boundaries
        ):
            raise ValueError("boundaries: a case with walls needs 'adami_wall'")
        axes: set[int] = set()
        for b in config.boundaries:
            axes |= set(getattr(b, "periodic_axes", lambda: ())())
        if axes != set(self.periodic):
            raise ValueError(
                f"boundaries: the periodic axes {sorted(axes)} differ from scene.periodic "
                f"{sorted(self.periodic)}"
            )

    # ---- particles --------------------------------------------------------------------------
    def layout(self, layers: int):
        """Every part's lattice points for walls ``layers`` thick (:func:`.walls.layout`)."""
        from .walls import layout

        return layout(self, layers)

    def build(self, ctx) -> ParticleSet:
        from sphframe_plugins.scenes._lattice import wall_layers
        from sphframe_plugins.scenes._tank import tank_particles

        from .fill import region_state

        eos = ctx.require_eos("a case")
        lay = self.layout(wall_layers(ctx))
        g = np.asarray(self.gravity_vector(), dtype=float)
        c0 = self.sound_speed
        iy = lay.lattice.index(1)
        regions = []
        removed = 0
        for k, m in lay.fluid.items():
            removed += lay.overlap.get(k, 0)
            regions.append(
                region_state(
                    self.geometry[k],
                    lay.points[m],
                    iy[m],
                    self.dx,
                    self.rho0,
                    g,
                    lambda q: eos.density(q, self.rho0, c0),
                )
            )
        if removed:
            print(
                f"case: removed {removed} fluid particles inside walls (remove_overlap)",
                file=sys.stderr,
            )
        fluid = {key: np.concatenate([r[key] for r in regions]) for key in ("x", "p", "rho")}
        v = np.concatenate([r["v"] for r in regions])
        xw = np.concatenate([lay.points[m] for m in lay.wall.values()] or [np.zeros((0, self.dim))])
        ps = tank_particles(fluid, xw, self.rho0, self.dx)
        ps["v"][ps.group("fluid")] = v
        return ps

    def particle_count(self, ctx) -> int:
        r"""How many particles :meth:`build` makes, from the layout of the geometry on the
        lattice (the masks :meth:`build` fills from, without the particles' fields).

        Exact while the lattice (the domain and the wall layers' margin) has at most
        :data:`COUNT_LATTICE_POINTS` points, as every example does (the 3D building at dx =
        0.01 m: 667,800 lattice points, 0.2 s). A finer case is counted on the lattice of
        spacing :math:`k\Delta x` with :math:`k` the least factor that brings it under that
        limit, the wall layers as many cells thick, and scaled: the fluid fills a volume,
        :math:`N_f \approx k^d N_f'`, the walls a shell of the same number of cells,
        :math:`N_w \approx k^{d-1} N_w'`. That is an estimate for the memory check, within a
        few percent (the parts' faces are off the coarse lattice by up to :math:`k\Delta x`;
        measured at k = 2 and 3: 0.07 to 2.5 % on the 2D obstacle, beach and Koshizuka & Oka
        examples at a quarter of their spacing, 0.9 and 3.2 % on the 3D building at dx =
        0.005 m, 1.05 million particles; tests/unit/test_case_scene.py), not the exact count;
        parts a few :math:`\Delta x` thin are the least well counted.
        """
        from sphframe_plugins.scenes._lattice import wall_layers

        from .walls import layout

        layers = wall_layers(ctx)
        lo, hi = self.box()
        k = 1
        while True:
            cells = np.ceil((hi - lo) / (k * self.dx) - 1e-9) + 2 * (layers + 1)
            if float(np.prod(cells)) <= COUNT_LATTICE_POINTS:
                break
            k += 1
        scene = self if k == 1 else self.model_copy(update={"dx": k * self.dx})
        lay = layout(scene, layers)
        fluid = sum(int(m.sum()) for m in lay.fluid.values())
        wall = sum(int(m.sum()) for m in lay.wall.values())
        if k == 1:
            return fluid + wall
        return int(round(fluid * k**self.dim + wall * k ** (self.dim - 1)))

    def parts_layout(self, particles: ParticleSet):
        """The layout whose walls are the wall group of ``particles`` (the wall layers follow
        the kernel the particles were built for: found by comparing positions)."""
        w = particles.group("wall")
        xw = particles["x"][w]
        # a wall beside the domain reaches (layers - 1/2) dx beyond it: try that count first
        lo = np.asarray(self.domain.lo, dtype=float)
        beyond = float((lo - xw.min(axis=0)).max()) / self.dx if len(xw) else 0.0
        first = int(round(beyond + 0.5)) if beyond > 0 else 3
        for layers in [first, *(k for k in range(1, 17) if k != first)]:
            lay = self.layout(layers)
            if sum(int(m.sum()) for m in lay.wall.values()) != len(xw):
                continue
            mine = np.concatenate([lay.points[m] for m in lay.wall.values()] or [xw[:0]])
            if np.array_equal(mine, xw):
                return lay
        raise ValueError("the particles' walls are not this case's")

    def parts(self, particles: ParticleSet) -> dict[str, slice]:
        """The rows of each named wall or obstacle part in ``particles`` (wall particles are
        never reordered by the solver): contiguous, in the order of ``geometry``. A part without
        a name is named by its index (``part3``)."""
        lay = self.parts_layout(particles)
        out, start = {}, particles.group("wall").start
        for k, m in lay.wall.items():
            n = int(m.sum())
            out[self.geometry[k].name or f"part{k}"] = slice(start, start + n)
            start += n
        return out

    def part_labels(self, particles: ParticleSet) -> tuple[np.ndarray, list[str]]:
        """Per particle, the index into the returned names of the part it was built for (as
        built: before the solver reorders the fluid); for the preview."""
        lay = self.parts_layout(particles)
        names: list[str] = []
        label = np.empty(particles.n, dtype=int)
        start = 0
        for k, m in lay.fluid.items():
            n = int(m.sum())
            label[start : start + n] = len(names)
            names.append(self.geometry[k].name or f"part{k}")
            start += n
        for k, m in lay.wall.items():
            n = int(m.sum())
            label[start : start + n] = len(names)
            names.append(self.geometry[k].name or f"part{k}")
            start += n
        return label, names

    # ---- reference --------------------------------------------------------------------------
    def dam_break(self):
        """The built-in dam break this case reproduces (``reference = 'martin_moyce'``): the
        column of the first fluid part, in the tank of the domain."""
        from sphframe_plugins.scenes.dam_break import DamBreak

        col = next(p for p in self.geometry if p.role == "fluid")
        lo, hi = self.box()
        a = float(col.hi[0] - col.lo[0])
        n = int(round(a / self.dx))
        extra: dict[str, Any] = {}
        if self.dim == 3:
            extra = {
                "depth": float(hi[2] - lo[2]) / a,
                "depth_boundary": "periodic" if 2 in self.periodic else "walls",
            }
        return DamBreak(
            dim=self.dim,
            t_end=self.t_end,
            a=a,
            n=n,
            tank_length=float(hi[0] - lo[0]) / a,
            tank_height=max(2.0, float(hi[1] - lo[1]) / a),
            rho0=self.rho0,
            g=self.g(),
            nu=self.nu,
            **extra,
        )

    def recorder(self) -> Recorder:
        if self.reference == "martin_moyce":
            return self.dam_break().recorder()
        return Recorder()

    def errors(self, state, record) -> dict[str, float]:
        if self.reference == "martin_moyce":
            return self.dam_break().errors(state, record)
        return {}

    def tracked(self, state, t_end: float):
        if self.reference == "martin_moyce":
            return self.dam_break().tracked(state, t_end)
        return super().tracked(state, t_end)

    def figures(self, state, record) -> list:
        if self.reference == "martin_moyce":
            return self.dam_break().figures(state, record)
        from sphframe.io.plotting import FieldPanel, Figure

        p, f = state.particles, state.free
        lo, hi = self.box()
        scale = self.rho0 * max(self.g(), 1e-300) * float(hi[1] - lo[1])
        x = p["x"][f]
        aspect = float(hi[1] - lo[1]) / max(float(hi[0] - lo[0]), 1e-300)
        return [
            Figure(
                "case_particles",
                size=(11.0, min(8.0, max(3.0, 9.0 * aspect + 1.5))),
                panels=[
                    FieldPanel(
                        x,
                        p["p"][f] / scale,
                        label="p / (rho0 g H), H the domain height",
                        title=f"case at t = {state.t:.3g} s"
                        + (" (projected on x-y)" if self.dim == 3 else ""),
                    )
                ],
            )
        ]
