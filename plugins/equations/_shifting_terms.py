r"""The pair terms of particle shifting (imports numba; imported by
:mod:`sphframe_plugins.equations.shifting` only when it builds its terms).

The shifting law of Sun, Colagrossi, Marrone & Zhang (2017), Comput. Methods Appl. Mech.
Engrg. 315, 25, with Monaghan's (2000) anti-clumping term, and the advection correction of
Lind, Xu, Stansby & Rogers (2012), J. Comput. Phys. 231, 1499.
"""

import numba
import numpy as np

from sphframe.ops.terms import dot3


@numba.njit(cache=True)
def shifting_pair(xij, W, F, vol_j, w_dx, big_r, n_exp):
    r""":math:`[1 + R(W_{ij}/W(\Delta x))^n]\,V_j\nabla_i W_{ij}` (Sun et al. 2017's law with
    Monaghan's 2000 anti-clumping term); the integer power by multiplications."""
    c = 1.0
    if big_r > 0.0:
        ratio = W / w_dx
        pw = 1.0
        for _ in range(n_exp):
            pw *= ratio
        c += big_r * pw
    c *= vol_j * F
    return (c * xij[0], c * xij[1], c * xij[2])


@numba.njit(cache=True)
def shifting_finish(i, acc, vs, coeff, vmax):
    r""":math:`\delta\mathbf v_i = -C U h\sum_j[\dots]`, capped at :math:`|\delta\mathbf v_i|
    \le` ``vmax``."""
    s0 = -coeff * acc[0]
    s1 = -coeff * acc[1]
    s2 = -coeff * acc[2]
    mag = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if vmax > 0.0 and mag > vmax:
        f = vmax / mag
        s0 *= f
        s1 *= f
        s2 *= f
    dim = vs.shape[1]
    vs[i, 0] = s0
    if dim > 1:
        vs[i, 1] = s1
    if dim > 2:
        vs[i, 2] = s2


@numba.njit(cache=True)
def shifting_advection_pair(xij, F, vol_j, vij, vs_i):
    r""":math:`V_j(\mathbf v_j - \mathbf v_i)(\delta\mathbf v_i\cdot\nabla_i W_{ij})`, the
    advection of the velocity along the shift (Lind et al. 2012)."""
    c = -vol_j * F * dot3(vs_i, xij)
    return (c * vij[0], c * vij[1], c * vij[2])
