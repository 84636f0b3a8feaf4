"""The exceptions that cross layers, in one module at the bottom of the package.

Every layer raises and catches these; none of them imports anything of sphframe, so that a low
layer (the interfaces, the registry) can raise a config or plugin error without reaching up into
the config package.
"""

from __future__ import annotations

from typing import Any


class ConfigError(ValueError):
    """A config that does not validate; ``problems`` holds one ``path: message`` line each."""

    #: the line that heads the problems where they are printed
    heading = "invalid configuration"

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__(f"{self.heading}:\n  " + "\n  ".join(problems))


class ResumeRefused(ConfigError):
    """A ``--resume`` that cannot go on (no checkpoint, a live run, a changed config): a
    refusal like a config error (exit 2), headed as what it is."""

    heading = "cannot resume"


class PluginError(LookupError):
    """A plugin that is unknown, broken or ambiguous was asked for."""


class CompositionError(ValueError):
    """Components that cannot run together (a field nobody provides, two incompatible
    declarations, a pair term that does not compile); found before the first step."""


class SimulationUnstable(RuntimeError):
    """The run blew up. Besides the message (what broke, where, at which step, the active dt
    criterion and the likely cause) it carries the details as attributes: ``what``,
    ``particle`` (index or None), ``position``, ``step``, ``t``, ``dt``, ``criterion``,
    ``cause``."""

    def __init__(self, message: str, **details: Any):
        super().__init__(message)
        self.what = details.get("what", "")
        self.particle = details.get("particle")
        self.position = details.get("position")
        self.step = details.get("step")
        self.t = details.get("t")
        self.dt = details.get("dt")
        self.criterion = details.get("criterion", "")
        self.cause = details.get("cause", "")


class SimulationFinished(RuntimeError):
    """``step()`` or ``run()`` on a simulation that has already reached its end."""
