"""Time-step policy: fixed, or adaptive as the minimum of the composed stability limits.

Each equation names its own criteria and their default coefficients
(``Equation.dt_criteria``) and reports their limits (``Equation.dt_limits``), written in terms
of the kernel's support radius R = kappa h, so the Lucy kernel (support h) and the cubic spline
(support 2h) are treated alike. The policy takes the smallest, caps it by ``dt_max`` and by the
time left, and records which limit was active. There is no closed list of criteria: the
adaptive config's ``cfl``, ``viscous``, ``force`` and ``diffusion`` set the first-party
criteria's coefficients, and ``criteria = {name = value}`` any other.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from sphframe.config.models import AdaptiveTimeStep
from sphframe.solver.state import SolverState


class TimeStepPolicy:
    def __init__(self, config: Any, components: Iterable[Any], implicit: bool):
        self.config = config
        self.components = list(components)
        self.implicit = implicit

    @property
    def adaptive(self) -> bool:
        return self.config.kind == "adaptive"

    def coefficients(self) -> dict[str, float]:
        """Coefficient of every criterion the composed components declare: the configured one
        for an adaptive policy, else the adaptive policy's default (so that the limits of a
        fixed-step run can be computed and checked against)."""
        source = self.config if self.adaptive else AdaptiveTimeStep()
        out: dict[str, float] = {}
        for comp in self.components:
            for name, default in getattr(comp, "dt_criteria", {}).items():
                out[name] = source.coefficient(name, float(default))
        return out

    def limits(self, state: SolverState) -> dict[str, float]:
        """Every stability limit by name, whatever the policy."""
        out: dict[str, float] = {}
        for comp in self.components:
            for name, value in comp.dt_limits(state).items():
                if math.isfinite(value) and value > 0:
                    out[name] = min(value, out.get(name, math.inf))
        return out

    def choose(self, state: SolverState, t_end: float) -> tuple[float, str]:
        """(dt, name of the limit that set it)."""
        if self.adaptive:
            limits = {} if self.implicit else self.limits(state)
            limits["dt_max"] = self.config.dt_max
            name = min(limits, key=limits.__getitem__)
            dt = limits[name]
        else:
            dt, name = self.config.dt, "fixed"
        remaining = t_end - state.t
        if remaining < dt * (1 + 1e-9):
            # land exactly on t_end (and never take a sliver of a step after it)
            dt, name = remaining, name if remaining >= dt * (1 - 1e-9) else "t_end"
        return dt, name
