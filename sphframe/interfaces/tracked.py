"""What a scene is watched by while it runs: :class:`Tracked`, returned by
:meth:`Scene.tracked() <sphframe.interfaces.Scene.tracked>`.

A front end that follows a run live (the terminal UI's plot) samples one quantity of the state a
few times per second of wall time and draws it against the scene's reference. The scene says
which quantity and which reference, as data: the front end knows no scene by name and draws
whatever a scene, first- or third-party, returns.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.state import SolverState

__all__ = ["ReferenceCurve", "Tracked"]


@dataclass(frozen=True)
class ReferenceCurve:
    """A curve drawn against the tracked quantity.

    Either fixed points ``x``, ``y`` (an experiment, an analytic bound over the run's range),
    or, with ``at``, a reference computed as the run goes: at each sample the front end adds the
    point ``(x, at(x))``, ``x`` the sample's abscissa (the simulated time, for a quantity
    plotted against time). ``at`` is called from the run's thread, as often as the measurement.
    """

    label: str
    x: tuple[float, ...] = ()
    y: tuple[float, ...] = ()
    at: Callable[[float], float] | None = None
    #: ``"line"`` or ``"points"``
    style: str = "line"
    #: a colour name of the terminal (Rich / Textual names: ``"cyan"``, ``"grey50"``)
    colour: str = "cyan"


@dataclass(frozen=True)
class Tracked:
    """The quantity a run is watched by, how to measure it, and the plot to draw it in.

    ``measure(state)`` returns the point ``(x, y)`` of the current state (x usually the time or
    a scaled time). It reads the particle arrays of the state it is given, with indices or
    scales fixed when the scene made this object, never the run's recorder; it is called from
    the run's thread, after the initial state, every few tenths of a second of wall time and at
    the end, so a few array passes are fine and one compiled loop per call is not needed.
    """

    #: what is tracked, shown beside its latest value (``"surge front Z = z/a"``)
    name: str
    measure: Callable[[SolverState], tuple[float, float]]
    title: str
    xlabel: str = "t [s]"
    ylabel: str = ""
    #: the label of the run's own curve
    label: str = "SPH"
    #: drawn in this order, before (under) the run's curve
    references: tuple[ReferenceCurve, ...] = ()
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    #: the corner the curves leave free, for the legend: ``"topleft"``, ``"topright"``,
    #: ``"bottomleft"`` or ``"bottomright"``
    legend: str = "topleft"
