"""The six plugin interfaces of sphframe.

Every numerical ingredient of a simulation is an implementation of one of these abstract classes,
registered under the matching entry-point group (see :mod:`sphframe.registry`). Each class is a
pydantic model (:class:`~sphframe.interfaces.plugin.PluginSpec`): its fields are the plugin's
parameters.

Rules common to all plugins
---------------------------
* **Must** declare ``kind: Literal["<entry-point name>"] = "<entry-point name>"``.
* **Must not** import numba, matplotlib or other heavy modules at module import time: listing
  plugins, validating configs and drawing the TUI import every plugin module. Compile or import
  heavy code in ``setup``/``build``/first use.
* **Must not** keep simulation state in pydantic fields (those are parameters); use private
  attributes (``pydantic.PrivateAttr``) or the solver's state. A scene keeps none at all: what a
  run records goes in the :class:`~sphframe.interfaces.recorder.Recorder` it makes for that run.
"""

from sphframe.interfaces.boundary import Boundary
from sphframe.interfaces.component import Stage
from sphframe.interfaces.context import BuildContext
from sphframe.interfaces.equation import Equation, EquationOfState
from sphframe.interfaces.integrator import Integrator
from sphframe.interfaces.kernel import Kernel
from sphframe.interfaces.neighbour_search import NeighbourSearch
from sphframe.interfaces.plugin import PluginSpec  # noqa: F401 - the base of every interface
from sphframe.interfaces.recorder import Recorder
from sphframe.interfaces.scene import Scene
from sphframe.interfaces.tracked import ReferenceCurve, Tracked

#: the plugin interfaces, one per entry-point group, in the order they are listed
INTERFACES = (Kernel, NeighbourSearch, Equation, Boundary, Integrator, Scene)

__all__ = [
    "Kernel",
    "NeighbourSearch",
    "Equation",
    "EquationOfState",
    "Boundary",
    "Integrator",
    "Scene",
    "Stage",
    "BuildContext",
    "Recorder",
    "Tracked",
    "ReferenceCurve",
]
