"""The equation interfaces: an equation and its special case, a barotropic equation of state."""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from sphframe.data.fields import FieldSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState

from sphframe.interfaces.component import Stage, _Component

_PRESSURE = FieldSpec("p", unit="Pa", description="pressure")


class Equation(_Component):
    """One term of the discretised equations: writes fields or rates from neighbour sums.

    Contract
    --------
    Must provide
        * ``reads`` / ``writes`` (class variables): names of the particle fields used and
          produced. Rates are accumulated into (the solver zeroes them before each evaluation).
        * ``fields``: a :class:`~sphframe.data.fields.FieldSpec` for each field it introduces
          (components, unit, initial value and, for an evolved field, its rate), unless the
          scene or another component provides it. The solver allocates what is declared and
          integrates every declared field whose rate is written; it refuses a composition in
          which a field is read that nothing provides, or declared twice incompatibly.
        * its work, as :meth:`pair_terms` (sums over neighbours, fused by the framework into
          one generated loop with the other components' terms) and/or :meth:`evaluate` (a
          compiled loop of its own, such as an equation of state; no Python call per particle).
    May provide
        :meth:`setup`; :meth:`dt_limits` with :attr:`dt_criteria`; ``stage`` (a :class:`Stage`,
        default ``RATES``); ``optional_reads``; :meth:`linear_operator`, for an equation whose
        rate is linear in its field (implicit integrators, the exact explicit dt limit and the
        guard's maximum principle use it; default: not linear).
    May assume
        the neighbour list holds all pairs within the kernel support; state fields are up to
        date; its pair terms see the fields it declares.
    Must not
        write a field it does not declare (its pair terms cannot: they only see read-only
        arrays); refer to another equation by kind or class; keep per-run state in pydantic
        fields.
    """

    group: ClassVar[str] = "equations"
    section: ClassVar[str] = "equations"

    def evaluate(self, state: SolverState) -> None:
        """Work of the equation's own (not fused), after its pair terms. Default: nothing."""

    def own_evaluation(self):
        return self.evaluate if type(self).evaluate is not Equation.evaluate else None

    def linear_operator(self, state: SolverState) -> tuple[Any, np.ndarray] | None:
        r"""The equation as an affine map of its field, or None: not linear (the default).

        A linear equation overrides this and returns ``(A, b)`` such that the rate it writes is
        :math:`\dot u = A u + b` for the one scalar field :math:`u` it evolves (``T`` for
        diffusion):

        * ``A``: a ``scipy.sparse`` matrix (any format; callers convert), shape ``(n, n)`` over
          *all* particles in their current order, fixed ones included (their columns carry
          the boundary values into the free rows; callers eliminate the fixed rows), in units
          of 1/s (rate units over field units: K/s per K);
        * ``b``: a numpy vector of length ``n``, the constant part, in the rate's units (K/s);
          zeros for a source-free equation (the guard's maximum-principle check of a field
          written only by linear equations assumes no source).

        Equations of one composition are added: ``A`` and ``b`` are each equation's share of
        the rate. An override must return ``(A, b)`` for every state (``None`` only from the
        default): whether an equation is linear is decided from the class, without a state
        (:meth:`is_linear`), by the config checks.

        Called on the set-up state (neighbour list built, constants bound, after
        :meth:`setup`): once per run by an implicit integrator (which factorises
        :math:`I - \theta\Delta t A_{ff}` and assumes ``A`` stays the same while the
        particles do not move) and once by the pre-run dt check (the exact explicit limit
        :math:`\beta/\rho(A_{ff})`). Never in the stepping loop of an explicit run. It must
        agree with the pair terms: ``A @ u + b`` is the rate they accumulate.
        """
        return None

    def is_linear(self) -> bool:
        """Whether this equation provides :meth:`linear_operator` (its class overrides it)."""
        return type(self).linear_operator is not Equation.linear_operator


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
        a faster :meth:`evaluate` (the default applies :meth:`pressure` to the free particles);
        :meth:`excess_density_parts_function`, the odd and even parts of the excess in one
        call (the default None: a pair loop that needs them calls the excess twice).
    Must
        satisfy :math:`p(\rho_0) = 0` and :math:`\rho(p(\rho)) = \rho`, with
        :math:`dp/d\rho = c_0^2` at :math:`\rho_0` (the conformance tests check these).
    """

    reads: ClassVar[tuple[str, ...]] = ("rho",)
    writes: ClassVar[tuple[str, ...]] = ("p",)
    fields: ClassVar[tuple[FieldSpec, ...]] = (_PRESSURE,)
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
        r"""``(drho, k)``: an njit scalar function ``drho(p, rho0, c0, k)`` giving
        :math:`\rho(p) - \rho_0`, and its constant ``k``."""

    def excess_density_parts_function(
        self,
    ) -> tuple[Callable[..., tuple[float, float]], float] | None:
        r"""``(parts, k)`` or None: an njit scalar function ``parts(p, rho0, c0, k)`` giving the
        odd and the even part of the excess :math:`E(p) = \rho(p) - \rho_0` in p,

        .. math:: E_o = \tfrac12[E(p) - E(-p)],\qquad E_e = \tfrac12[E(p) + E(-p)],

        with the same ``k`` as :meth:`excess_density_function`. delta-SPH's hydrostatic
        correction of a pair takes both (``delta_sph_parts_pair`` of the ``delta_sph``
        plugin); a law whose parts have a closed form gives them in one
        evaluation, and the even one without the cancellation of the two odd halves. None (the
        default): the pair calls :meth:`excess_density_function` at p and at -p."""
        return None

    def evaluate(self, state: SolverState) -> None:
        p, f = state.particles, state.free
        rho0, c0 = float(state.constant("rho0")), float(state.constant("c0"))
        p["p"][f] = self.pressure(p["rho"][f], rho0, c0)
