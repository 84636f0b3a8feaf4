"""The boundary interface: values or forces from walls, or periodicity."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState

from sphframe.interfaces.component import Stage, _Component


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
    section: ClassVar[str] = "boundaries"
    stage: ClassVar[int] = Stage.BOUNDARY

    def apply(self, state: SolverState) -> None:
        """The boundary's own work per rate evaluation, after its pair terms. Default: none."""

    def own_evaluation(self):
        return self.apply if type(self).apply is not Boundary.apply else None

    def fixed_groups(self) -> tuple[str, ...]:
        """Groups whose state this boundary imposes (walls, Dirichlet particles)."""
        return ()

    def periodic_axes(self) -> tuple[int, ...]:
        """Axes along which this boundary makes the domain periodic."""
        return ()

    def before_neighbours(self, state: SolverState) -> None:
        """Called before the neighbour list is checked, for moving particles (e.g. wrap
        positions back into a periodic box)."""
