"""Compiled loops of the first-party equations that are not pair terms (imports numba).

The pair sums themselves are pair terms (:mod:`sphframe.ops.terms`) fused by the framework
(:mod:`sphframe.compile.fusion`). Here: the sparse assembly of the diffusion operator for implicit
integrators (from the same pair weight), the equation of state and a norm for the time step.
"""

import numba
import numpy as np

from sphframe.ops.pairs import grad_factor, min_image
from sphframe.ops.terms import brookshaw_weight
from sphframe.compile.jit import kernel_loop, sized_loop
from sphframe.solver._guard_loops import max_row_norm2


@kernel_loop()
def diffusion_matrix(dwdq, h, norm, x, m, rho, period, offsets, indices, D):
    """COO triplets of the linear diffusion operator A (dT/dt = A T), Brookshaw form."""
    eta2 = 1e-4 * h * h
    n, dim = x.shape
    nnz = offsets[n]
    rows = np.empty(nnz, np.int64)
    cols = np.empty(nnz, np.int64)
    vals = np.zeros(nnz)
    for i in range(n):
        diag_k = -1
        diag = 0.0
        for kk in range(offsets[i], offsets[i + 1]):
            j = indices[kk]
            rows[kk] = i
            cols[kk] = j
            if j == i:
                diag_k = kk
                continue
            r2 = 0.0
            for k in range(dim):
                d = min_image(x[i, k] - x[j, k], period[k])
                r2 += d * d
            F = grad_factor(dwdq, np.sqrt(r2), h, norm)
            # the same pair weight as the explicit term, sphframe.ops.terms.brookshaw_pair
            c = 2.0 * D * m[j] / rho[j] * brookshaw_weight(F, r2, eta2)
            vals[kk] = -c
            diag += c
        if diag_k >= 0:
            vals[diag_k] = diag
    return rows, cols, vals


def max_norm(a, i0, i1):
    """max over rows i in [i0, i1) of |a_i| (0 for an empty range), in one parallel pass
    without temporaries (the time-step limits take it every step); the guard's row scan."""
    best = max_row_norm2(a, i0, i1)
    return np.sqrt(best) if best > 0.0 else 0.0


@sized_loop(fastmath=True)
def tait(rho, i0, i1, rho0, b, gamma, p):
    """p = B((rho/rho0)^gamma - 1); gamma = 7 by multiplications (pow is ~10x dearer)."""
    inv_rho0 = 1.0 / rho0
    seven = gamma == 7.0
    for i in numba.prange(i0, i1):
        r = rho[i] * inv_rho0
        if seven:
            r2 = r * r
            p[i] = b * (r2 * r2 * r2 * r - 1.0)
        else:
            p[i] = b * (r ** gamma - 1.0)
