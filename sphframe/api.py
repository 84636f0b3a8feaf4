"""The public API for plugin authors, in one place.

A third-party kernel, equation, boundary, integrator or scene imports what it needs from here
(``from sphframe.api import Equation, FieldSpec, PairTerm``); everything listed in
:data:`__all__` is public and kept stable, and everything else in sphframe is an
implementation detail that may change between versions. The package is typed (``py.typed``).

================================  ================================================================
name                              what it is
================================  ================================================================
``Kernel`` ...                    the six plugin interfaces (ABCs with a contract docstring):
                                  ``Kernel``, ``NeighbourSearch``, ``Equation``, ``Boundary``,
                                  ``Integrator``, ``Scene``, plus ``EquationOfState`` (an
                                  equation)
``Stage``                         when a component runs within one rate evaluation
``FieldSpec``                     a declared particle field (name, components, unit, initial,
                                  rate)
``PairTerm``                      a pair contribution fused by the framework into generated loops
``PairTermError``                 raised for a pair term that cannot be composed or compiled
``CONTEXT_NAMES``                 the pair quantities a pair function may ask for by name
``BuildContext``                  what a scene builds its particles from
``Recorder``, ``TimeSamples``     what a scene records during one run
``Tracked``, ``ReferenceCurve``   what a scene is watched by live (``Scene.tracked``)
``Figure`` ...                    figure data drawn by the output layer (``Figure``,
                                  ``LinePanel``, ``FieldPanel``, ``Curve``)
``ParticleSet``                   structure-of-arrays particles with named groups
``NeighbourList``                 a CSR neighbour list (offsets, indices)
``SolverState``                   everything a component sees during a run
``Simulation`` ...                composing and running: ``Simulation``, ``RunResult``,
                                  ``CompositionError``
``registry``                      discover, available, get, register plugins
``load_config``, ``ConfigError``  config validation
``terms``                         :mod:`sphframe.ops.terms`, the generic pair functions
                                  (``brookshaw_weight``, ``laplacian_brookshaw_pair``, ``dot3``
                                  ...), callable from a plugin's own ``@numba.njit`` pair function
``run_terms``                     evaluate pair terms on plain arrays (scripts, tests)
``check_kernel`` ...              conformance checks: ``check_kernel``,
                                  ``assert_kernel_conforms``, ``check_search``
``eos_checks``                    :mod:`sphframe.testing.eos`, the equation-of-state checks
                                  (``eos_checks.ALL_CHECKS``)
================================  ================================================================

Importing this module imports neither numba nor matplotlib (a plugin's spec module imports it
while plugins are listed): ``terms`` and ``run_terms`` are loaded on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sphframe import registry
from sphframe.compile.fusion import CONTEXT_NAMES, PairTerm, PairTermError
from sphframe.config.pipeline import load_config
from sphframe.data.fields import FieldSpec
from sphframe.data.neighbours import NeighbourList
from sphframe.data.particles import ParticleSet
from sphframe.errors import CompositionError, ConfigError
from sphframe.interfaces import (
    Boundary,
    BuildContext,
    Equation,
    EquationOfState,
    Integrator,
    Kernel,
    NeighbourSearch,
    Recorder,
    Scene,
    Stage,
)
from sphframe.interfaces.recorder import TimeSamples
from sphframe.interfaces.tracked import ReferenceCurve, Tracked
from sphframe.io.plotting import Curve, FieldPanel, Figure, LinePanel
from sphframe.solver.simulation import RunResult, Simulation
from sphframe.solver.state import SolverState
from sphframe.testing import eos as eos_checks
from sphframe.testing.kernels import assert_kernel_conforms, check_kernel
from sphframe.testing.neighbours import check_search

if TYPE_CHECKING:  # pragma: no cover - loaded lazily below (they import numba)
    from sphframe.ops import terms
    from sphframe.ops.run import run_terms

__all__ = [
    # interfaces
    "Kernel",
    "NeighbourSearch",
    "Equation",
    "EquationOfState",
    "Boundary",
    "Integrator",
    "Scene",
    "Stage",
    # declared fields and pair terms
    "FieldSpec",
    "PairTerm",
    "PairTermError",
    "CONTEXT_NAMES",
    # scenes
    "BuildContext",
    "Recorder",
    "TimeSamples",
    "Figure",
    "LinePanel",
    "FieldPanel",
    "Curve",
    "Tracked",
    "ReferenceCurve",
    # data the components see
    "ParticleSet",
    "NeighbourList",
    "SolverState",
    # composing and running
    "Simulation",
    "RunResult",
    "CompositionError",
    "registry",
    "load_config",
    "ConfigError",
    # numerics and testing
    "terms",
    "run_terms",
    "check_kernel",
    "assert_kernel_conforms",
    "check_search",
    "eos_checks",
]

_LAZY = {"terms": ("sphframe.ops.terms", None), "run_terms": ("sphframe.ops.run", "run_terms")}


def __getattr__(name: str) -> Any:
    # numba-importing names: loaded on first use, so that importing the API stays cheap
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        mod = importlib.import_module(module)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sphframe.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
