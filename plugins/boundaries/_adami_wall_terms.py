r"""The pair term of the generalised wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231,
7057 (imports numba; imported by :mod:`sphframe_plugins.boundaries.adami_wall` only when it
builds its term).
"""

import numba

from sphframe.ops.terms import dot3


@numba.njit(cache=True)
def adami_wall_pair(j_free, xij, W, p_j, rho_j, v_j, grav):
    r"""The Shepard sums of a wall particle over its fluid neighbours:
    :math:`\sum_f W_{wf}`, :math:`\sum_f p_f W_{wf}`, :math:`\sum_f\rho_f(\mathbf g\cdot
    \mathbf x_{wf})W_{wf}` and :math:`\sum_f\mathbf v_f W_{wf}`."""
    if not j_free:
        return 0.0, 0.0, 0.0, (0.0, 0.0, 0.0)
    return W, p_j * W, rho_j * dot3(grav, xij) * W, (v_j[0] * W, v_j[1] * W, v_j[2] * W)


@numba.njit(cache=True)
def adami_wall_finish(
    i, sw, sp, sg, sv, p, rho, m, vw, wall_volume, no_slip, clamp, rho0, c0, eos_k, excess_density
):
    r"""Wall pressure :math:`p_w = (\sum p_f W + \mathbf g\cdot\sum\rho_f\mathbf x_{wf}W)/\sum W`
    (0 without fluid neighbours; at least 0 with ``clamp``), density from the inverse equation
    of state, mass :math:`\rho_w V_w`, and the no-slip velocity
    :math:`2\mathbf v_\mathrm{wall} - \tilde{\mathbf v}_w` of a resting wall."""
    dim = vw.shape[1]
    pw = (sp + sg) / sw if sw > 0.0 else 0.0
    if clamp and pw < 0.0:
        pw = 0.0
    p[i] = pw
    rho[i] = rho0 + excess_density(pw, rho0, c0, eos_k)
    m[i] = rho[i] * wall_volume[i]
    for k in range(dim):
        vw[i, k] = -sv[k] / sw if (no_slip and sw > 0.0) else 0.0
