"""The six plugin interfaces of sphframe.

Every numerical ingredient of a simulation is an implementation of one of these abstract classes,
registered under the matching entry-point group (see :mod:`sphframe.registry`). Each class is a
pydantic model (:class:`~sphframe.plugin.PluginSpec`): its fields are the plugin's parameters.

Rules common to all plugins
---------------------------
* **Must** declare ``kind: Literal["<entry-point name>"] = "<entry-point name>"``.
* **Must not** import numba, matplotlib or other heavy modules at module import time: listing
  plugins, validating configs and drawing the TUI import every plugin module. Compile or import
  heavy code in ``setup``/``build``/first use.
* **Must not** keep simulation state in pydantic fields (those are parameters); use private
  attributes (``pydantic.PrivateAttr``) or the solver's state. A scene keeps none at all: what a
  run records goes in the :class:`~sphframe.recorder.Recorder` it makes for that run.
"""

from __future__ import annotations

import abc
import enum
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Sequence

import numpy as np
from pydantic import Field

from sphframe.fields import FieldSpec
from sphframe.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.compile.fusion import PairTerm
    from sphframe.compile.kernel_eval import CompiledKernel
    from sphframe.plotting import Figure
    from sphframe.neighbours import NeighbourList
    from sphframe.particles import ParticleSet
    from sphframe.solver.state import SolverState

from sphframe.recorder import Recorder
from sphframe.scene_context import BuildContext

__all__ = ["Kernel", "NeighbourSearch", "Equation", "EquationOfState", "Boundary", "Integrator",
           "Scene", "Stage", "BuildContext", "Recorder"]

_PRESSURE = FieldSpec("p", unit="Pa", description="pressure")


# --------------------------------------------------------------------------------------------
class Kernel(PluginSpec, abc.ABC):
    r"""A smoothing kernel :math:`W(r, h) = \sigma_d h^{-d} w(q)`, :math:`q = r/h`.

    Contract
    --------
    Must provide
        * ``support`` (class variable): the support radius in units of h, :math:`\kappa`;
          :math:`w(q) = 0` for :math:`q \ge \kappa`. (2 for the cubic spline, 1 for Lucy's quartic.)
        * ``dimensions`` (class variable): the spatial dimensions the kernel has a form in.
          (``non_negative = False`` declares a kernel negative somewhere on its support.)
        * :meth:`sigma`: the normalisation constant :math:`\sigma_d` such that
          :math:`\int W\,dV = 1` in dimension d. It belongs with the shape function it normalises.
        * the shape functions: two numba ``@njit`` scalar functions ``w(q)`` and ``dwdq(q)``,
          either declared once in ``shapes`` (below) or returned by :meth:`shape_functions`.
          They are compiled into every pair loop (no Python call per pair); they must be pure
          float -> float functions valid for every ``q >= 0`` and return 0 beyond the support.
    May provide
        :meth:`second_derivative`: a numba ``@njit`` scalar function ``d2wdq2(q)``, used by
        Laplacian operators through :meth:`lap`. Kernels without it cannot be composed with
        equations that need :math:`\nabla^2 W`.

        :meth:`gradient_factor`: a numba ``@njit`` scalar function ``f(q) = w'(q)/q``, finite at
        q = 0, written without the division where w' has the factor q (as every polynomial
        kernel's does near 0). The generated pair loops then take the force factor
        :math:`F = \sigma_d h^{-d-2} f(q)` from it instead of dividing ``dwdq(q)`` by q for
        every pair (7 % of the dam break's pair loop).
    Declaring the shape functions
        ``shapes = "module:prefix"`` (class variable) names the module of the njit functions
        ``<prefix>_w``, ``<prefix>_dwdq`` and, where the module has them, ``<prefix>_f``
        (:meth:`gradient_factor`) and ``<prefix>_d2wdq2`` (:meth:`second_derivative`);
        ``shapes = "module"`` names plain ``w``, ``dwdq``, ``f``, ``d2wdq2``. A module name
        starting with a dot is relative to the package of the class that declares it
        (``".shapes:cubic"``). The class then has the three methods, which import that module
        on first use, not when the spec module is imported (so discovery stays free of numba);
        a method the class writes itself takes precedence, and a subclass may still override
        :meth:`shape_functions` and the others by hand.
    May assume
        ``q >= 0``; h > 0 and constant across particles.
    Must not
        depend on particle data, or allocate in ``w``/``dwdq``.

    The parameter ``h_factor`` sets the smoothing length from the particle spacing,
    :math:`h = h_\mathrm{factor}\,\Delta x`.
    """

    group: ClassVar[str] = "kernels"
    support: ClassVar[float] = 2.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    #: False for a kernel that is negative somewhere on its support (Liu's quartic); the
    #: conformance check of w >= 0 is then skipped
    non_negative: ClassVar[bool] = True
    #: where the njit shape functions are, ``"module:prefix"`` or ``"module"`` (see the
    #: contract above); ``None``: the class writes :meth:`shape_functions` itself
    shapes: ClassVar[str | None] = None

    h_factor: float = Field(
        1.3, gt=0, le=10, description="smoothing length h in units of the particle spacing dx [-]"
    )

    @abc.abstractmethod
    def sigma(self, dim: int) -> float:
        """Normalisation constant :math:`\\sigma_d` (W = sigma_d / h^d * w(q))."""

    @abc.abstractmethod
    def shape_functions(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """The numba-compiled scalar functions ``(w, dwdq)`` of q = r/h (given by a ``shapes``
        declaration, or written by the kernel)."""

    def second_derivative(self) -> Callable[[float], float] | None:
        """Optional: the numba-compiled scalar function ``d2wdq2(q)`` (0 beyond the support),
        or ``None`` when the kernel does not provide one (the default).

        Used for the Laplacian :math:`\\nabla^2 W` (see :meth:`lap`) by operators that need it.
        """
        return None

    def gradient_factor(self) -> Callable[[float], float] | None:
        """Optional: the numba-compiled scalar function ``f(q) = dwdq(q) / q`` (finite at
        q = 0, 0 beyond the support), or ``None`` (the default: pair loops divide ``dwdq``)."""
        return None

    # ---- a ``shapes`` declaration -----------------------------------------------------------
    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A class that declares ``shapes`` gets :meth:`shape_functions`, :meth:`gradient_factor`
        and :meth:`second_derivative` resolved from it, unless it writes them itself. They are
        set on the declaring class (before the ABC counts its abstract methods), so that the
        class that gives each of them is the one that declared the shapes, as if it had
        written them (:meth:`gradient_factor_in_use` relies on that)."""
        super().__init_subclass__(**kwargs)
        import re

        declared = vars(cls).get("shapes")
        if declared is None:
            return
        if not isinstance(declared, str) or not re.fullmatch(r"\.*\w+(\.\w+)*(:\w+)?", declared):
            raise TypeError(f"{cls.__qualname__}.shapes must be 'module:prefix' or 'module', "
                            f"not {declared!r}")
        for name in ("shape_functions", "gradient_factor", "second_derivative"):
            if name not in vars(cls):
                setattr(cls, name, getattr(Kernel, f"_declared_{name}"))

    def _declared(self, *suffixes: str) -> list[Callable[[float], float] | None]:
        """The functions ``<prefix>_<suffix>`` of the module named by ``shapes``, imported now
        (relative to the package of the class that declares it); ``None`` for one the module
        does not have."""
        import importlib
        import sys

        owner = next(k for k in type(self).__mro__ if vars(k).get("shapes") is not None)
        declared = owner.shapes
        assert declared is not None
        module, _, prefix = declared.partition(":")
        package = getattr(sys.modules.get(owner.__module__), "__package__", None)
        try:
            found = importlib.import_module(module, package or None)
        except (ImportError, TypeError) as exc:  # TypeError: relative, outside a package
            from sphframe.registry import PluginError

            raise PluginError(f"kernel {self.kind!r}: shapes = {declared!r}: cannot import "
                              f"{module!r}: {exc}") from exc
        return [getattr(found, f"{prefix}_{s}" if prefix else s, None) for s in suffixes]

    def _declared_shape_functions(self) -> tuple[Callable[[float], float],
                                                 Callable[[float], float]]:
        """The numba-compiled scalar functions ``(w, dwdq)`` of q = r/h, from ``shapes``
        (``<prefix>_w``, ``<prefix>_dwdq``)."""
        w, dwdq = self._declared("w", "dwdq")
        if w is None or dwdq is None:
            from sphframe.registry import PluginError

            raise PluginError(f"kernel {self.kind!r}: shapes = {self.shapes!r} names no "
                              f"{'w' if w is None else 'dwdq'} function in its module")
        return w, dwdq

    def _declared_gradient_factor(self) -> Callable[[float], float] | None:
        """The njit ``f(q) = dwdq(q) / q`` from ``shapes`` (``<prefix>_f``), or ``None`` if its
        module has none (the pair loops then divide ``dwdq``)."""
        return self._declared("f")[0]

    def _declared_second_derivative(self) -> Callable[[float], float] | None:
        """The njit ``d2wdq2(q)`` from ``shapes`` (``<prefix>_d2wdq2``), or ``None`` if its
        module has none (then :math:`\\nabla^2 W` is not available)."""
        return self._declared("d2wdq2")[0]

    # ---- provided -------------------------------------------------------------------------
    def gradient_factor_in_use(self) -> Callable[[float], float] | None:
        """:meth:`gradient_factor`, unless a subclass replaced :meth:`shape_functions` below
        the class that gave it: that factor belongs to other shapes, so the pair loops then
        divide the new ``dwdq`` by q (a kernel deriving from a built-in one with new shapes
        must not inherit its w'/q)."""
        def owner(name: str) -> type:
            return next(k for k in type(self).__mro__ if name in vars(k))

        if not issubclass(owner("gradient_factor"), owner("shape_functions")):
            return None
        f = self.gradient_factor()
        if f is not None and not hasattr(f, "py_func"):
            from sphframe.registry import PluginError

            raise PluginError(f"kernel {self.kind!r}: gradient_factor() must return a numba "
                              f"@njit function of q (or None), not {type(f).__name__} {f!r}")
        return f

    def check_dimension(self, dim: int) -> None:
        """Raise ``ValueError`` naming the kernel and dimension if it has no form there."""
        if dim not in self.dimensions:
            raise ValueError(
                f"kernel {self.kind!r} has no form in {dim}D (defined in "
                f"{', '.join(f'{d}D' for d in self.dimensions)})"
            )

    def radius(self, h: float) -> float:
        """Support radius :math:`\\kappa h`."""
        return self.support * h

    def norm(self, h: float, dim: int) -> float:
        r""":math:`\sigma_d / h^d`, the factor in front of w(q)."""
        self.check_dimension(dim)
        return self.sigma(dim) / h**dim

    def compiled(self, h: float, dim: int) -> "CompiledKernel":
        """What the pair loops take: the njit shape functions and the constants for this h."""
        from sphframe.compile.kernel_eval import CompiledKernel

        w, dwdq = self.shape_functions()
        return CompiledKernel(w=w, dwdq=dwdq, h=float(h), norm=self.norm(h, dim),
                              radius=self.radius(h), dim=dim, f=self.gradient_factor_in_use())

    def W(self, r: Any, h: float, dim: int) -> np.ndarray:
        """Kernel value for an array of distances r (vectorised, numba inside)."""
        from sphframe.compile.kernel_eval import eval_w

        r = np.asarray(r, dtype=float)
        w, _ = self.shape_functions()
        return self.norm(h, dim) * eval_w(w, r.ravel() / h).reshape(r.shape)

    def dWdr(self, r: Any, h: float, dim: int) -> np.ndarray:
        """Radial derivative :math:`\\partial W/\\partial r` for an array of distances."""
        from sphframe.compile.kernel_eval import eval_w

        r = np.asarray(r, dtype=float)
        _, dwdq = self.shape_functions()
        return self.norm(h, dim) / h * eval_w(dwdq, r.ravel() / h).reshape(r.shape)

    def F(self, r: Any, h: float, dim: int) -> np.ndarray:
        r""":math:`F(r) = \frac{1}{r}\frac{\partial W}{\partial r}`, finite at r = 0, so that
        :math:`\nabla_i W_{ij} = F(r_{ij})\,\mathbf{x}_{ij}`."""
        from sphframe.compile.kernel_eval import eval_f

        r = np.asarray(r, dtype=float)
        _, dwdq = self.shape_functions()
        return self.norm(h, dim) / h**2 * eval_f(dwdq, r.ravel() / h).reshape(r.shape)

    def lap(self, r: Any, h: float, dim: int) -> np.ndarray:
        r"""Laplacian of the kernel for an array of distances (needs :meth:`second_derivative`):

        .. math::
            \nabla^2 W = \frac{\partial^2 W}{\partial r^2}
                        + \frac{d - 1}{r}\frac{\partial W}{\partial r}
                        = \frac{\sigma_d}{h^{d+2}}\Big(w''(q) + (d - 1)\frac{w'(q)}{q}\Big),

        finite at r = 0 (where it tends to :math:`d\,\sigma_d h^{-d-2} w''(0)`).
        """
        from sphframe.compile.kernel_eval import eval_f, eval_w

        d2wdq2 = self.second_derivative()
        if d2wdq2 is None:
            raise ValueError(f"kernel {self.kind!r} provides no second_derivative(), so ∇²W is "
                             "not available; use the Brookshaw Laplacian")
        _, dwdq = self.shape_functions()
        r = np.asarray(r, dtype=float)
        q = r.ravel() / h
        out = eval_w(d2wdq2, q)
        if dim > 1:
            out += (dim - 1) * eval_f(dwdq, q)
        return (self.norm(h, dim) / h**2 * out).reshape(r.shape)

    def gradW(self, xij: Any, h: float, dim: int) -> np.ndarray:
        r""":math:`\nabla_i W(\mathbf{x}_i - \mathbf{x}_j)` for rows of separation vectors."""
        xij = np.atleast_2d(np.asarray(xij, dtype=float))
        r = np.sqrt((xij**2).sum(axis=1))
        return self.F(r, h, dim)[:, None] * xij


# --------------------------------------------------------------------------------------------
class NeighbourSearch(PluginSpec, abc.ABC):
    """Finds, for every particle, the particles within a radius; returns a CSR list.

    Contract
    --------
    Must provide
        :meth:`build` returning a :class:`~sphframe.neighbours.NeighbourList` in which row i holds
        every j (i itself included) with :math:`|\\mathbf{x}_i - \\mathbf{x}_j| \\le r` — with the
        minimum-image distance along periodic directions. The order within a row is free.
    May assume
        finite coordinates; for periodic directions, coordinates in ``[lo, lo + L)`` and
        ``L >= 2 r``.
    Must not
        modify ``x``; keep references to it after returning.

    ``skin`` and ``reorder`` are used by the solver, not by the search: lists are built with
    radius ``r (1 + skin)`` and rebuilt only when some pair may have closed in by more than
    ``skin r`` (:mod:`sphframe.ops.displacement`); before every ``reorder``-th rebuild the free
    particles are re-sorted into spatial order.
    """

    group: ClassVar[str] = "neighbour_search"

    skin: float = Field(
        0.0, ge=0, le=1, description="Verlet skin as a fraction of the kernel support [-]"
    )
    # off by default: on the dam break re-sorting did not pay (docs/performance.md)
    reorder: int = Field(
        0, ge=0, description="re-sort moving particles into spatial order at every N-th "
        "neighbour rebuild, for cache locality (0: never); snapshots keep each particle's "
        "'id'")

    @abc.abstractmethod
    def build(self, x: np.ndarray, radius: float,
              period: np.ndarray | None = None, lo: np.ndarray | None = None) -> "NeighbourList":
        """All pairs within ``radius``. ``period[k] > 0`` makes direction k periodic with that
        length, the box starting at ``lo[k]`` (0 by default)."""


# --------------------------------------------------------------------------------------------
class Stage(enum.IntEnum):
    """When a component runs within one rate evaluation (a stable order: within a stage the
    configured order is kept)."""

    DENSITY = 0  #: fields from positions alone (summation density)
    STATE = 1  #: closures of the state (equations of state)
    BOUNDARY = 2  #: boundary values from the fluid (wall pressure, Dirichlet values)
    RATES = 3  #: the rates of the integrated fields


class _Component(PluginSpec, abc.ABC):
    """What equations and boundaries share: declared fields, pair terms, time-step limits."""

    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()
    #: fields this component introduces (:class:`~sphframe.fields.FieldSpec`): allocated by the
    #: solver, and integrated when they name a rate some component writes
    fields: ClassVar[tuple["FieldSpec", ...]] = ()
    #: fields read when present, each with the field read in its place when absent
    #: (``{"vw": "v"}``: the wall velocity if a wall boundary provides one, else the velocity)
    optional_reads: ClassVar[dict[str, str]] = {}
    stage: ClassVar[int] = Stage.RATES
    #: the time-step criteria :meth:`dt_limits` reports, with their default coefficients
    #: (overridden by the adaptive policy's config; read them with ``state.dt_coefficient``)
    dt_criteria: ClassVar[dict[str, float]] = {}

    def setup(self, state: "SolverState") -> None:
        """Bind constants, allocate private data; called once before the first step."""

    def pair_terms(self, state: "SolverState") -> "Sequence[PairTerm]":
        """The pair terms (:class:`~sphframe.compile.fusion.PairTerm`) of this component, fused by the
        framework with the other components' terms into generated loops. Called once, after
        :meth:`setup`."""
        return ()

    def own_evaluation(self) -> "Callable[[SolverState], None] | None":
        """The component's own work per rate evaluation besides its pair terms (its overridden
        ``evaluate``/``apply``), or None."""
        return None

    def dt_limits(self, state: "SolverState") -> dict[str, float]:
        """Named upper bounds on the time step that this component imposes (empty if none);
        the names are those of :attr:`dt_criteria`."""
        return {}


class Equation(_Component):
    """One term of the discretised equations: writes fields or rates from neighbour sums.

    Contract
    --------
    Must provide
        * ``reads`` / ``writes`` (class variables): names of the particle fields used and
          produced. Rates are accumulated into (the solver zeroes them before each evaluation).
        * ``fields``: a :class:`~sphframe.fields.FieldSpec` for each field it introduces
          (components, unit, initial value and, for an evolved field, its rate), unless the
          scene or another component provides it. The solver allocates what is declared and
          integrates every declared field whose rate is written; it refuses a composition in
          which a field is read that nothing provides, or declared twice incompatibly.
        * its work, as :meth:`pair_terms` (sums over neighbours, fused by the framework into
          one generated loop with the other components' terms) and/or :meth:`evaluate` (a
          compiled loop of its own, such as an equation of state; no Python call per particle).
    May provide
        :meth:`setup`; :meth:`dt_limits` with :attr:`dt_criteria`; ``stage`` (a :class:`Stage`,
        default ``RATES``); ``optional_reads``.
    May assume
        the neighbour list holds all pairs within the kernel support; state fields are up to
        date; its pair terms see the fields it declares.
    Must not
        write a field it does not declare (its pair terms cannot: they only see read-only
        arrays); refer to another equation by kind or class; keep per-run state in pydantic
        fields.
    """

    group: ClassVar[str] = "equations"

    def evaluate(self, state: "SolverState") -> None:
        """Work of the equation's own (not fused), after its pair terms. Default: nothing."""

    def own_evaluation(self):
        return self.evaluate if type(self).evaluate is not Equation.evaluate else None


# --------------------------------------------------------------------------------------------
class EquationOfState(Equation):
    r"""A barotropic closure :math:`p = p(\rho)` of weakly compressible SPH (stage 1: after the
    density, before the rates), with its inverse and its sound speed.

    Contract
    --------
    Must provide
        :meth:`pressure`, :meth:`density` (its inverse) and :meth:`sound_speed`, vectorised over
        numpy arrays and taking the reference density :math:`\rho_0` and the (artificial)
        sound speed :math:`c_0` at :math:`\rho_0` explicitly, so that a scene can build its
        initial state and a boundary its wall density without a solver state.
        :meth:`excess_density_function`: a numba ``@njit`` scalar
        ``drho(p, rho0, c0, k) = rho(p) - rho0`` with one extra constant ``k`` (for pair loops
        that need the inverse: the hydrostatic correction of delta-SPH, the wall density), and
        the value of ``k``. The excess rather than the density, so that small hydrostatic
        differences are computed without cancellation.
    May provide
        a faster :meth:`evaluate` (the default applies :meth:`pressure` to the free particles).
    Must
        satisfy :math:`p(\rho_0) = 0` and :math:`\rho(p(\rho)) = \rho`, with
        :math:`dp/d\rho = c_0^2` at :math:`\rho_0` (the conformance tests check these).
    """

    reads: ClassVar[tuple[str, ...]] = ("rho",)
    writes: ClassVar[tuple[str, ...]] = ("p",)
    fields: ClassVar[tuple["FieldSpec", ...]] = (_PRESSURE,)
    stage: ClassVar[int] = Stage.STATE

    @abc.abstractmethod
    def pressure(self, rho: Any, rho0: float, c0: float) -> np.ndarray:
        """:math:`p(\rho)`."""

    @abc.abstractmethod
    def density(self, p: Any, rho0: float, c0: float) -> np.ndarray:
        """:math:`\rho(p)`, the inverse of :meth:`pressure`."""

    @abc.abstractmethod
    def sound_speed(self, rho: Any, rho0: float, c0: float) -> np.ndarray:
        r""":math:`c(\rho) = \sqrt{dp/d\rho}`."""

    @abc.abstractmethod
    def excess_density_function(self) -> tuple[Callable[..., float], float]:
        """``(drho, k)``: an njit scalar function ``drho(p, rho0, c0, k)`` giving
        :math:`\rho(p) - \rho_0`, and its constant ``k``."""

    def evaluate(self, state: "SolverState") -> None:
        p, f = state.particles, state.free
        rho0, c0 = float(state.constant("rho0")), float(state.constant("c0"))
        p["p"][f] = self.pressure(p["rho"][f], rho0, c0)


# --------------------------------------------------------------------------------------------
class Boundary(_Component):
    """A boundary condition: sets the fields of boundary particles or constrains the motion.

    Contract
    --------
    Must provide
        * ``reads`` / ``writes`` / ``fields`` like :class:`Equation`;
        * its work as :meth:`pair_terms` (e.g. extrapolating the wall pressure from the fluid
          over the rows of the wall group) and/or :meth:`apply` (e.g. imposing a Dirichlet
          value), run at stage ``BOUNDARY`` of every rate evaluation: after the density and the
          equation of state, before the rates.
    May provide
        :meth:`setup`; :meth:`fixed_groups` — particle groups whose state this boundary imposes
        (the solver refuses a composition in which one of them is the group the scene
        integrates); :meth:`periodic_axes` — directions made periodic;
        :meth:`before_neighbours`.
    Must not
        move fluid particles (the integrator does).
    """

    group: ClassVar[str] = "boundaries"
    stage: ClassVar[int] = Stage.BOUNDARY

    def apply(self, state: "SolverState") -> None:
        """The boundary's own work per rate evaluation, after its pair terms. Default: none."""

    def own_evaluation(self):
        return self.apply if type(self).apply is not Boundary.apply else None

    def fixed_groups(self) -> tuple[str, ...]:
        """Groups whose state this boundary imposes (walls, Dirichlet particles)."""
        return ()

    def periodic_axes(self) -> tuple[int, ...]:
        """Axes along which this boundary makes the domain periodic."""
        return ()

    def before_neighbours(self, state: "SolverState") -> None:
        """Called before the neighbour list is checked, for moving particles (e.g. wrap
        positions back into a periodic box)."""



# --------------------------------------------------------------------------------------------
class Integrator(PluginSpec, abc.ABC):
    """Advances the state by one time step.

    Contract
    --------
    Must provide
        :meth:`step`, advancing ``state`` from t to t + dt. It obtains rates only through
        ``state.compute_rates()`` (which applies boundaries and evaluates the equations), updates
        only the integrated fields of the particles that are free to move (``state.free``), and
        leaves ``state.t`` advanced by dt.
    May provide
        ``implicit = True`` with an implementation that needs no stability limit (the solver then
        ignores the stability limits when choosing an adaptive dt); ``rate_evaluations`` per step.
    Must not
        change dt itself (the time-step policy does).
    """

    group: ClassVar[str] = "integrators"
    implicit: ClassVar[bool] = False

    @abc.abstractmethod
    def step(self, state: "SolverState", dt: float) -> None:
        """Advance ``state`` by ``dt``."""


# --------------------------------------------------------------------------------------------
class Scene(PluginSpec, abc.ABC):
    """A problem to simulate: geometry, initial state, default components and a reference.

    A scene is a builder: its pydantic fields are its parameters and it holds no per-run state,
    so one scene object can be built and run any number of times (the TUI and studies do). What
    a run records lives in the :class:`~sphframe.recorder.Recorder` that :meth:`recorder` makes
    for that run, and the figures are data (:class:`~sphframe.plotting.Figure`) that the output
    layer draws.

    Contract
    --------
    Must provide
        * ``sections`` (class variable): which config sections the scene uses, among
          ``kernel, neighbour_search, equations, boundaries, integrator, time_step``. A section
          not listed does not exist in the scene's config.
        * :meth:`defaults`: the default contents of those sections (a dict, as in TOML).
        * :meth:`spacing`: the initial particle spacing.
        * :meth:`build`: the initial :class:`~sphframe.particles.ParticleSet`, from a
          :class:`~sphframe.scene_context.BuildContext` (spacing, h, dimension, kernel and the
          composed equation of state; use ``ctx.eos.density(p, rho0, c0)`` for an initial
          state at rest, never a formula of one particular equation of state).
        * :meth:`errors`: named errors of the final state (and of what the run's record holds)
          against the scene's reference (analytic solution or experiment).
    May provide
        :meth:`constants` (named physical constants equations may read, e.g. ``rho0``, ``c0``,
        ``g``); :meth:`recorder` (a fresh :class:`~sphframe.recorder.Recorder` that records
        what ``errors`` or ``figures`` need while the run advances: probes, a front position,
        errors at given times); :meth:`finished` (an end condition besides ``t_end``);
        :meth:`figures` (figure data comparing with the reference: no matplotlib in a scene).
    Must not
        hard-code its kernel, integrator or equations except as defaults; keep per-run state on
        the scene (in fields or private attributes): it goes in the recorder; cache anything
        from the composition while the config is validated (``validate_composition`` checks,
        ``build`` receives the composition).
    """

    group: ClassVar[str] = "scenes"
    sections: ClassVar[tuple[str, ...]] = (
        "kernel", "neighbour_search", "equations", "boundaries", "integrator", "time_step",
    )

    dim: int = Field(2, ge=1, le=3, description="spatial dimension [-]")
    t_end: float = Field(1.0, gt=0, description="simulated end time [s]")

    @abc.abstractmethod
    def defaults(self) -> dict[str, Any]:
        """Default contents of the config sections the scene uses."""

    @abc.abstractmethod
    def spacing(self) -> float:
        """Initial particle spacing dx [m]; the kernel's h is ``h_factor * dx``."""

    @abc.abstractmethod
    def build(self, ctx: "BuildContext") -> "ParticleSet":
        """The initial particles for the composition described by ``ctx``."""

    @abc.abstractmethod
    def errors(self, state: "SolverState", record: "Recorder") -> dict[str, float]:
        """Errors against the reference for the current state and this run's record."""

    def recorder(self) -> "Recorder":
        """A new, empty record for one run (the default records nothing)."""
        from sphframe.recorder import Recorder

        return Recorder()

    def box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The domain box (lo, hi); needed when a boundary makes an axis periodic."""
        return None

    def free_group(self) -> str:
        """The particle group the integrator moves/updates (the rest stay fixed)."""
        return "fluid"

    def validate_composition(self, config: Any) -> None:
        """Reject a composed config this scene cannot run (raise ``ValueError`` with the field
        and the rule); called when the config is validated. Checks only: it must not store
        anything on the scene."""

    def constants(self) -> dict[str, float]:
        """Physical constants the composed equations may use (``rho0``, ``c0``, ``g`` ...)."""
        return {}

    def finished(self, state: "SolverState", record: "Recorder") -> bool:
        """An end condition besides ``t >= t_end`` (e.g. steady state)."""
        return False

    def figures(self, state: "SolverState", record: "Recorder") -> list["Figure"]:
        """Figures comparing the run with the reference, as data
        (:class:`~sphframe.plotting.Figure`); the output layer draws them."""
        return []
