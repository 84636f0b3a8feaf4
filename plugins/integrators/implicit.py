r"""Implicit integrators for linear problems (diffusion), stable at any time step.

Every composed equation must be linear and say so by providing
:meth:`~sphframe.interfaces.Equation.linear_operator`, returning a sparse matrix A and a vector b
with :math:`\dot T = A T + b` over all particles.
Rows of fixed particles (Dirichlet values) are eliminated: with free (f) and fixed (c) parts,
:math:`\dot T_f = A_{ff} T_f + A_{fc} T_c + b_f`. The system matrix is factorised once
(scipy.sparse.linalg.splu) and reused while dt stays the same.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import PrivateAttr

from sphframe.interfaces import Integrator


class _Theta(Integrator):
    """theta-method: theta = 1 backward Euler, theta = 1/2 Crank-Nicolson."""

    implicit: ClassVar[bool] = True
    theta: ClassVar[float] = 1.0
    _cache: dict = PrivateAttr(default_factory=dict)

    def _operator(self, state):
        if "A" not in self._cache:
            import scipy.sparse as sp

            eqs = state.equations
            nonlinear = [e.kind for e in eqs if not e.is_linear()]
            parts = [] if nonlinear else [e.linear_operator(state) for e in eqs]
            if nonlinear or not parts:
                raise ValueError(
                    f"integrator {self.kind!r} needs linear equations; "
                    f"{', '.join(nonlinear) or 'none'} are not"
                )
            A = sum(p[0] for p in parts)
            b = sum(p[1] for p in parts)
            fields = [f for f, _ in state.integrated]
            if fields != ["T"]:
                raise ValueError(
                    f"integrator {self.kind!r} integrates one scalar field T; "
                    f"this composition integrates {fields}"
                )
            f = state.free
            n = state.particles.n
            free = np.zeros(n, dtype=bool)
            free[f] = True
            A = sp.csr_matrix(A)
            self._cache.update(
                A=A,
                Aff=A[free][:, free].tocsc(),
                Afc=A[free][:, ~free],
                b=np.asarray(b)[free],
                free=free,
            )
        return self._cache

    def step(self, state, dt):
        from scipy.sparse import identity
        from scipy.sparse.linalg import splu

        c = self._operator(state)
        T = state.particles["T"]
        free = c["free"]
        Tf, Tc = T[free], T[~free]
        forcing = c["Afc"] @ Tc + c["b"]
        if c.get("dt") != dt:
            n = c["Aff"].shape[0]
            c["lu"] = splu((identity(n, format="csc") - self.theta * dt * c["Aff"]).tocsc())
            c["dt"] = dt
        rhs = Tf + (1.0 - self.theta) * dt * (c["Aff"] @ Tf) + dt * forcing
        T[free] = c["lu"].solve(rhs)
        state.t += dt
        state.rates_valid = False


class BackwardEuler(_Theta):
    r"""Backward (implicit) Euler for linear diffusion: first order, L-stable at any dt.

    .. math:: (I - \Delta t A_{ff})\, T_f^{n+1} = T_f^n + \Delta t (A_{fc} T_c + b_f)
    """

    kind: Literal["backward_euler"] = "backward_euler"
    theta: ClassVar[float] = 1.0


class CrankNicolson(_Theta):
    r"""Crank-Nicolson for linear diffusion: second order, A-stable.

    .. math:: (I - \tfrac{\Delta t}{2} A_{ff})\, T_f^{n+1}
              = (I + \tfrac{\Delta t}{2} A_{ff}) T_f^n + \Delta t (A_{fc} T_c + b_f)
    """

    kind: Literal["crank_nicolson"] = "crank_nicolson"
    theta: ClassVar[float] = 0.5
