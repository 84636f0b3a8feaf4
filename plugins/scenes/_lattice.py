"""Lattice helpers shared by the scenes (numpy only); they take a scene's
:class:`~sphframe.interfaces.context.BuildContext`."""

from __future__ import annotations

import numpy as np


def lattice_volume(ctx, dim: int = 2) -> float:
    r"""The particle volume :math:`V = 1/\sum_j W_{ij}` on an infinite square lattice of
    spacing dx, so that summation density :math:`\sum_j m_j W_{ij}` over the lattice returns
    :math:`m/V` exactly.

    The kernel sum differs from :math:`1/\Delta x^d` by the kernel's discretisation error
    (:math:`6\times10^{-5}` for the quintic spline with h = dx, 3.6 % for Wendland C2 with
    h = dx): with a linear equation of state that error would be a spurious uniform pressure
    :math:`c_0^2\rho_0\epsilon`. The shape function is called as a scalar, a few hundred times.
    """
    kernel, dx, h = ctx.kernel, ctx.dx, ctx.h
    w, _ = kernel.shape_functions()
    k = int(np.ceil(kernel.support * kernel.h_factor)) + 1
    idx = np.arange(-k, k + 1, dtype=float)
    grids = np.meshgrid(*([idx] * dim), indexing="ij")
    q = np.sqrt(sum(g**2 for g in grids)).ravel() * dx / h
    total = sum(float(w(float(qq))) for qq in q)
    return 1.0 / (kernel.norm(h, dim) * total)


def wall_layers(ctx) -> int:
    """Wall layers that fill the kernel support of a fluid particle next to a wall:
    :math:`\\lceil \\kappa h / \\Delta x\\rceil` (3 for the cubic spline with h = 1.3 dx)."""
    return int(np.ceil(ctx.radius / ctx.dx - 1e-9))
