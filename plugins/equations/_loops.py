"""Compiled loops of the first-party equations that are not pair terms (imports numba).

The pair sums themselves are pair terms (``_<plugin>_terms`` beside each plugin, and the
generic :mod:`sphframe.ops.terms`) fused by the framework (:mod:`sphframe.compile.fusion`); so
is the diffusion operator's sparse assembly (``_diffusion_terms``). Here: the equation of state
and a norm for the time step.
"""

import numba
import numpy as np

from sphframe.compile.jit import sized_loop
from sphframe.solver._guard_loops import max_row_norm2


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
            p[i] = b * (r**gamma - 1.0)
