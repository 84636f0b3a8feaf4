"""The integrator interface: advances the state by one time step."""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, ClassVar

from sphframe.interfaces.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState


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
        ignores the stability limits when choosing an adaptive dt); an explicit integrator's
        :attr:`real_stability_bound`.
    Must not
        change dt itself (the time-step policy does).
    """

    group: ClassVar[str] = "integrators"
    section: ClassVar[str] = "integrator"
    implicit: ClassVar[bool] = False
    #: :math:`\beta` of an explicit integrator: its stability region contains the real
    #: interval :math:`[-\beta, 0]` of :math:`\lambda\Delta t`, so on a linear composition
    #: :math:`\dot u = A u + b` it is stable for :math:`\Delta t \le \beta/\rho(A)` (the
    #: pre-run dt check's exact bound). 2 (the default) for forward Euler and every
    #: first-party explicit integrator; e.g. 2.785 for classical Runge-Kutta 4.
    real_stability_bound: ClassVar[float] = 2.0

    @abc.abstractmethod
    def step(self, state: SolverState, dt: float) -> None:
        """Advance ``state`` by ``dt``."""
