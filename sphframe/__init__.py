"""sphframe: Smoothed Particle Hydrodynamics in which every numerical ingredient is a plugin.

Public API (what scripts, the TUI and third-party plugins use)::

    from sphframe import registry, load_config, Simulation
    from sphframe.interfaces import Kernel, NeighbourSearch, Equation, Boundary, Integrator, Scene
    from sphframe.interfaces import BuildContext, Recorder   # what a scene builds from / records in
    from sphframe.plotting import Figure, LinePanel, FieldPanel, Curve, draw   # figure data

Plugin authors: everything a plugin uses is listed in one place, :mod:`sphframe.api`
(``from sphframe.api import Equation, FieldSpec, PairTerm``).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from sphframe import registry
from sphframe.config import ConfigError, json_schema
from sphframe.configapi import defaults_for, load_config, load_toml, save_toml

try:
    __version__ = version("sphframe")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"


def __getattr__(name: str):
    # the solver imports numba: load it only when asked for
    if name in ("Simulation", "RunResult"):
        from sphframe.solver import simulation

        return getattr(simulation, name)
    raise AttributeError(name)


__all__ = [
    "registry", "ConfigError", "load_config", "load_toml", "save_toml", "json_schema",
    "defaults_for", "Simulation", "RunResult", "__version__",
]
