r"""The pair term of the generalised wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231,
7057 (imports numba; imported by :mod:`sphframe_plugins.boundaries.adami_wall` only when it
builds its term).
"""

import numba

from sphframe.ops.terms import dot3


@numba.njit(cache=True)
def adami_wall_pair(j_free, xij, W, F, p_j, rho_j, v_j, grav):
    r"""The Shepard sums of a wall particle over its fluid neighbours:
    :math:`\sum_f W_{wf}`, :math:`\sum_f p_f W_{wf}`, :math:`\sum_f\rho_f(\mathbf g\cdot
    \mathbf x_{wf})W_{wf}`, :math:`\sum_f\mathbf v_f W_{wf}`, and the kernel gradient sum
    :math:`\sum_f\nabla_w W_{wf}`, which points from the wall into the fluid (the wall
    normal of the free-slip condition)."""
    if not j_free:
        return 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return (
        W,
        p_j * W,
        rho_j * dot3(grav, xij) * W,
        (v_j[0] * W, v_j[1] * W, v_j[2] * W),
        (F * xij[0], F * xij[1], F * xij[2]),
    )


@numba.njit(cache=True)
def adami_wall_finish(
    i,
    sw,
    sp,
    sg,
    sv,
    sn,
    p,
    rho,
    m,
    vw,
    wall_volume,
    no_slip,
    clamp,
    rho0,
    c0,
    eos_k,
    excess_density,
):
    r"""Wall pressure :math:`p_w = (\sum p_f W + \mathbf g\cdot\sum\rho_f\mathbf x_{wf}W)/\sum W`
    (0 without fluid neighbours; at least 0 with ``clamp``), density from the inverse equation
    of state, mass :math:`\rho_w V_w`, and the velocity the viscous terms see, mirrored from
    the Shepard fluid velocity :math:`\tilde{\mathbf v}_w` for a resting wall: no-slip
    :math:`-\tilde{\mathbf v}_w` (both components reversed); free-slip
    :math:`\tilde{\mathbf v}_w - 2(\tilde{\mathbf v}_w\cdot\mathbf n)\mathbf n` (the
    tangential component kept, the normal one reversed), with :math:`\mathbf n` the unit
    kernel-gradient sum ``sn``."""
    dim = vw.shape[1]
    pw = (sp + sg) / sw if sw > 0.0 else 0.0
    if clamp and pw < 0.0:
        pw = 0.0
    p[i] = pw
    rho[i] = rho0 + excess_density(pw, rho0, c0, eos_k)
    m[i] = rho[i] * wall_volume[i]
    if sw <= 0.0:
        for k in range(dim):
            vw[i, k] = 0.0
        return
    if no_slip:
        for k in range(dim):
            vw[i, k] = -sv[k] / sw
        return
    norm2 = sn[0] * sn[0] + sn[1] * sn[1] + sn[2] * sn[2]
    vn = (sv[0] * sn[0] + sv[1] * sn[1] + sv[2] * sn[2]) / sw / norm2 if norm2 > 0.0 else 0.0
    for k in range(dim):
        vw[i, k] = sv[k] / sw - 2.0 * vn * sn[k]
