"""Compiled per-step probes of the free-surface scenes (imports numba: loaded on first use)."""

import numba
import numpy as np


@numba.njit(cache=True)
def front_probe(x, band, length, outside):
    """One pass over the fluid positions ``x`` (n, 2): returns ``(max x, max y of the particles
    with x < band)`` and marks in ``outside`` every particle out of the tank
    (x < 0, y < 0 or x > length); -inf where no particle is in the band."""
    xmax = -np.inf
    ymax = -np.inf
    for i in range(x.shape[0]):
        xi = x[i, 0]
        yi = x[i, 1]
        if xi > xmax:
            xmax = xi
        if xi < band and yi > ymax:
            ymax = yi
        if xi < 0.0 or yi < 0.0 or xi > length:
            outside[i] = True
    return xmax, ymax


@numba.njit(cache=True)
def front_probe_3d(x, band, length, depth, dz, walls, outside, front):
    """The 3D form of :func:`front_probe` over fluid positions ``x`` (n, 3), z the depth:
    ``front`` (one entry per depth bin of width ``dz``, clamped to the tank) receives the
    largest x in each bin (-inf where a bin is empty). Returns the largest y of the particles
    with x < band (over the whole depth), and marks in ``outside`` every particle out of the
    tank (x < 0, y < 0, x > length, and with ``walls`` z < 0 or z > depth)."""
    nb = front.shape[0]
    for b in range(nb):
        front[b] = -np.inf
    ymax = -np.inf
    for i in range(x.shape[0]):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        b = 0 if np.isnan(zi) else int(np.floor(zi / dz))  # NaN: the guard stops the run
        if b < 0:
            b = 0
        elif b >= nb:
            b = nb - 1
        front[b] = max(front[b], xi)
        if xi < band and yi > ymax:
            ymax = yi
        if xi < 0.0 or yi < 0.0 or xi > length or (walls and (zi < 0.0 or zi > depth)):
            outside[i] = True
    return ymax
