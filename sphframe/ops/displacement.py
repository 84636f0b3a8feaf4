r"""Displacement since the last neighbour build, for the Verlet-skin rebuild test.

A pair that was not listed was farther apart than :math:`(1 + s)R` at the build; since then
its separation has changed by at most :math:`|\Delta\mathbf x_i - \Delta\mathbf x_j| \le
|\Delta\mathbf x_i - \mathbf c| + |\Delta\mathbf x_j - \mathbf c|` for *any* vector
:math:`\mathbf c`. So the list still holds every pair within :math:`R` while
:math:`2\max_i|\Delta\mathbf x_i - \mathbf c| \le sR`. The textbook test takes
:math:`\mathbf c = 0`; also trying the centre of the displacements' bounding box leaves a
common drift of all the particles out of it: a falling or sliding body of fluid, whose
neighbours move together, uses up its skin up to twice as slowly.
"""

import numba
import numpy as np

from sphframe.compile.jit import sized_loop
from sphframe.ops.pairs import min_image


@numba.njit(cache=True, inline="always")
def _delta(x, x0, i, k, period):
    if k >= x.shape[1]:
        return 0.0
    return min_image(x[i, k] - x0[i, k], period[k])


@sized_loop()
def max_displacement2(x, x0, period):
    """max_i |x_i - x0_i|^2 with minimum image along periodic axes (the textbook bound,
    c = 0: one pass). Without periodic axes in 2D or 3D the rows are written out (no branch
    per component, no loop of unknown length): 3x faster on 12k rows."""
    n = x.shape[0]
    best = 0.0
    open_box = True
    for k in range(period.shape[0]):
        open_box = open_box and not period[k] > 0.0
    if open_box and x.shape[1] == 2:
        for i in numba.prange(n):
            d0 = x[i, 0] - x0[i, 0]
            d1 = x[i, 1] - x0[i, 1]
            best = max(best, d0 * d0 + d1 * d1)
        return best
    if open_box and x.shape[1] == 3:
        for i in numba.prange(n):
            d0 = x[i, 0] - x0[i, 0]
            d1 = x[i, 1] - x0[i, 1]
            d2 = x[i, 2] - x0[i, 2]
            best = max(best, d0 * d0 + d1 * d1 + d2 * d2)
        return best
    for i in numba.prange(n):
        s = 0.0
        for k in range(x.shape[1]):
            dd = min_image(x[i, k] - x0[i, k], period[k])
            s += dd * dd
        best = max(best, s)
    return best


def skin_used_up(x, x0, period, limit2: float) -> bool:
    """Whether the list built at ``x0`` may miss a pair at ``x``: the shifted bound of
    :func:`max_relative_displacement2` above ``limit2`` = (s R / 2)^2. The one-pass textbook
    bound is tried first (most steps end there); the two-pass shifted one, 4-5x its cost, only
    when that bound alone would rebuild."""
    if max_displacement2(x, x0, period) <= limit2:
        return False
    return max_relative_displacement2(x, x0, period) > limit2


@numba.njit(cache=True, inline="always")
def _relative_open_2d(x, x0):
    """:func:`max_relative_displacement2` of 2D rows in an open box, written out (no loop of
    unknown length, no minimum image, no third axis): 3x faster on 10k rows; the same bits."""
    n = x.shape[0]
    lo0 = lo1 = np.inf
    hi0 = hi1 = -np.inf
    for i in numba.prange(n):
        d0 = x[i, 0] - x0[i, 0]
        d1 = x[i, 1] - x0[i, 1]
        lo0 = min(lo0, d0)
        hi0 = max(hi0, d0)
        lo1 = min(lo1, d1)
        hi1 = max(hi1, d1)
    c0 = 0.5 * (lo0 + hi0)
    c1 = 0.5 * (lo1 + hi1)
    best = 0.0
    plain = 0.0
    for i in numba.prange(n):
        d0 = x[i, 0] - x0[i, 0]
        d1 = x[i, 1] - x0[i, 1]
        best = max(best, (d0 - c0) ** 2 + (d1 - c1) ** 2)
        plain = max(plain, d0 * d0 + d1 * d1)
    return min(best, plain)


@sized_loop()
def max_relative_displacement2(x, x0, period):
    r""":math:`\max_i|\Delta\mathbf x_i - \mathbf c|^2`, :math:`\Delta\mathbf x = \mathbf x -
    \mathbf x_0` (minimum image along periodic axes), for :math:`\mathbf c` the centre of
    the bounding box of the :math:`\Delta\mathbf x_i` or :math:`\mathbf 0`, whichever gives
    less (either is a valid centre: module docstring; the box's centre is not always the
    better one); 0 for no rows. Two passes: the box, then the distances."""
    n = x.shape[0]
    open_box = True
    for k in range(period.shape[0]):
        open_box = open_box and not period[k] > 0.0
    if open_box and x.shape[1] == 2 and n > 0:
        return _relative_open_2d(x, x0)
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for i in numba.prange(n):
        d0 = _delta(x, x0, i, 0, period)
        d1 = _delta(x, x0, i, 1, period)
        d2 = _delta(x, x0, i, 2, period)
        lo0 = min(lo0, d0)
        hi0 = max(hi0, d0)
        lo1 = min(lo1, d1)
        hi1 = max(hi1, d1)
        lo2 = min(lo2, d2)
        hi2 = max(hi2, d2)
    if n == 0:
        return 0.0
    c0 = 0.5 * (lo0 + hi0)
    c1 = 0.5 * (lo1 + hi1)
    c2 = 0.5 * (lo2 + hi2)
    best = 0.0
    plain = 0.0
    for i in numba.prange(n):
        d0 = _delta(x, x0, i, 0, period)
        d1 = _delta(x, x0, i, 1, period)
        d2 = _delta(x, x0, i, 2, period)
        best = max(best, (d0 - c0) ** 2 + (d1 - c1) ** 2 + (d2 - c2) ** 2)
        plain = max(plain, d0 * d0 + d1 * d1 + d2 * d2)
    return min(best, plain)
