"""sphframe: Smoothed Particle Hydrodynamics in which every numerical ingredient is a plugin.

Public API (what scripts, the TUI and third-party plugins use)::

    from sphframe import registry, load_config, Simulation
    from sphframe.interfaces import Kernel, NeighbourSearch, Equation, Boundary, Integrator, Scene
    from sphframe.interfaces import BuildContext, Recorder   # what a scene builds from / records in
    from sphframe.io.plotting import Figure, LinePanel, FieldPanel, Curve, draw   # figure data

Plugin authors: everything a plugin uses is listed in one place, :mod:`sphframe.api`
(``from sphframe.api import Equation, FieldSpec, PairTerm``).
"""

from __future__ import annotations

from sphframe import registry
from sphframe.config.models import json_schema
from sphframe.config.pipeline import defaults_for, load_config, load_toml, save_toml
from sphframe.errors import ConfigError
from sphframe.version import __version__


def __getattr__(name: str):
    # the solver imports numba: load it only when asked for
    if name in ("Simulation", "RunResult"):
        from sphframe.solver import simulation

        return getattr(simulation, name)
    raise AttributeError(name)


__all__ = [
    "registry",
    "ConfigError",
    "load_config",
    "load_toml",
    "save_toml",
    "json_schema",
    "defaults_for",
    "Simulation",
    "RunResult",
    "__version__",
]
