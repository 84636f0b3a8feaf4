r"""The pair terms of the diffusion equation and the assembly of its linear operator (imports
numba; imported by :mod:`sphframe_plugins.equations.diffusion` only when it builds its term or
its operator).

Diffusion :math:`D\nabla^2 T` with the Laplacian of Brookshaw (1985), Proc. Astron. Soc. Aust.
6, 207, the lecture's form after Filho, written with the generic
:func:`sphframe.ops.terms.laplacian_brookshaw_pair`. The rate is linear in T,

.. math::
    \frac{dT_i}{dt} = \sum_j c_{ij}(T_i - T_j),\qquad
    c_{ij} = 2D\,V_j\,\frac{\mathbf x_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2},

so :math:`\dot T = A T` with :math:`A_{ij} = -c_{ij}` (j ≠ i) and :math:`A_{ii} = \sum_j c_{ij}`:
the matrix the implicit integrators solve with, assembled by one generated pair loop from the
same Brookshaw weight as the explicit rate.
"""

import numba
import numpy as np
import scipy.sparse as sp

from sphframe.compile.fusion import PairTerm
from sphframe.ops.run import PAIRS, run_terms
from sphframe.ops.terms import brookshaw_weight, laplacian_brookshaw_pair


@numba.njit(cache=True)
def brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j, D):
    r"""Diffusion :math:`D\nabla^2 T` with Brookshaw's Laplacian (the lecture's, after Filho)."""
    return D * laplacian_brookshaw_pair(F, r2, eta2, vol_j, T_i, T_j)


@numba.njit(cache=True)
def brookshaw_coupling_pair(F, r2, eta2, vol_j, D):
    r"""The coupling :math:`c_{ij} = 2D V_j\,\mathbf x_{ij}\cdot\nabla_i W_{ij}/(r_{ij}^2 +
    \eta^2)` of i to j (:math:`\le 0`), of which :func:`brookshaw_pair` is :math:`c_{ij}(T_i -
    T_j)`."""
    return 2.0 * D * vol_j * brookshaw_weight(F, r2, eta2)


def diffusion_matrix(state, D: float):
    """The linear diffusion operator A (dT/dt = A T) over all particles, Brookshaw form, as a
    canonical scipy CSR matrix (sorted columns).

    One pass over the pairs: a per-pair term stores each off-diagonal coupling at its pair's
    slot of the neighbour list, which is then already the CSR layout of A, and a summing term
    beside it gives the diagonal, the row sums."""
    p, nl = state.particles, state.nl
    consts = {"D": float(D)}
    out = run_terms(
        state.ck,
        nl,
        {"x": p["x"], "m": p["m"], "rho": p["rho"]},
        [
            PairTerm(brookshaw_coupling_pair, into=("c",), per_pair=True, constants=consts),
            PairTerm(brookshaw_coupling_pair, into=("diag",), constants=consts),
        ],
        out={"c": PAIRS, "diag": 1},
        period=state.period,
        name="diffusion",
    )
    n = p.n
    vals = -out["c"]
    rows = np.repeat(np.arange(n), np.diff(nl.offsets))
    own = nl.indices == rows  # the slot of (i, i): every row lists i itself
    vals[own] = out["diag"][rows[own]]
    # copied (into scipy's index type): sorting the columns must not reorder the list's own
    A = sp.csr_matrix((vals, nl.indices, nl.offsets), shape=(n, n), copy=True)
    A.sum_duplicates()  # canonical, as a matrix built from (i, j, value) triplets is
    return A
