"""Conformance of every registered equation of state (first-party or installed), and proof that
the checks catch broken laws."""

from __future__ import annotations

import numpy as np
import pytest

from sphframe import registry
from sphframe.interfaces import EquationOfState
from sphframe.testing import eos as ec
from sphframe_plugins.equations.eos import LinearEOS, Tait


def _eos_names():
    return [
        n
        for n in registry.available("equations")
        if issubclass(registry.get("equations", n), EquationOfState)
    ]


def test_the_first_party_laws_are_registered():
    assert {"tait", "linear_eos"} <= set(_eos_names())


@pytest.mark.parametrize("name", _eos_names())
@pytest.mark.parametrize("check", ec.ALL_CHECKS, ids=lambda c: c.__name__)
def test_conformance(name, check):
    check(registry.get("equations", name)())


@pytest.mark.parametrize("gamma", [1.5, 3.0, 7.0])
def test_tait_at_other_exponents(gamma):
    for check in ec.ALL_CHECKS:
        check(Tait(gamma=gamma))


class _WrongStiffness(Tait):
    def pressure(self, rho, rho0, c0):  # B = rho0 c0^2 instead of rho0 c0^2 / gamma
        return self.gamma * super().pressure(rho, rho0, c0)


class _WrongInverse(LinearEOS):
    def density(self, p, rho0, c0):
        return rho0 + p / c0  # a unit slip


class _Offset(LinearEOS):
    def pressure(self, rho, rho0, c0):
        return super().pressure(rho, rho0, c0) + 1.0


class _WrongCompiled(Tait):
    def excess_density_function(self):
        from sphframe_plugins.equations._eos_kernels import linear_excess_density

        return linear_excess_density, 0.0


class _SwappedParts(Tait):
    def excess_density_parts_function(self):
        from sphframe_plugins.equations._eos_kernels import tait_excess_density_parts

        fn, k = tait_excess_density_parts, float(self.gamma)
        return (lambda p, rho0, c0, k: fn(p, rho0, c0, k)[::-1]), k


@pytest.mark.parametrize(
    ("broken", "check"),
    [
        (_WrongStiffness(), ec.check_sound_speed),
        (_WrongInverse(), ec.check_inverse),
        (_Offset(), ec.check_reference_state),
        (_WrongCompiled(), ec.check_excess_density_function),
        (_SwappedParts(), ec.check_excess_density_parts_function),
    ],
)
def test_the_checks_catch_broken_laws(broken, check):
    with pytest.raises(AssertionError):
        check(broken)


def test_tait_density_clamps_beyond_the_tension_limit():
    # below p = -B the inverse does not exist: both forms clamp to the same small density
    t = Tait()
    fn, k = t.excess_density_function()
    b = t.stiffness(1000.0, 30.0)
    assert np.isclose(
        1000.0 + fn(-2 * b, 1000.0, 30.0, k), t.density(np.array([-2 * b]), 1000.0, 30.0)[0]
    )


def test_a_law_whose_parts_are_not_compiled_is_refused_by_name():
    """delta-SPH's pair loop calls the law's parts function: a Python function there is a
    PluginError that names the law and the method, not numba's typing error."""
    from sphframe.errors import PluginError
    from sphframe.solver.simulation import Simulation

    class _PythonParts(Tait):
        def excess_density_parts_function(self):
            return (lambda p, rho0, c0, k: (0.0, 0.0)), float(self.gamma)

    sim = Simulation.from_config({"scene": {"kind": "dam_break", "n": 8, "T_end": 0.01}})
    k = next(i for i, q in enumerate(sim.equations) if isinstance(q, Tait))
    sim.equations[k] = _PythonParts()
    with pytest.raises(PluginError, match=r"'tait'.*excess_density_parts_function\(\)"):
        sim.setup()
        sim.step()
