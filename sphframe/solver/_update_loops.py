"""Compiled updates of the explicit integrators (imports numba: loaded when a run starts).

Each is one parallel pass over the free rows of a field, written as a 2D array (a scalar field
is passed as its ``(n, 1)`` view, :func:`rows`). Written with numpy, a kick-drift-kick step
made about fifteen passes over the arrays (temporaries for ``dt * rate``, the copy of the
half-step values); these make five, on all threads. Plain arithmetic, no ``fastmath``: the
results are the bits numpy gave (``base + dt * rate``, rounded twice). Rows of one and two
columns (a scalar field, a 2D vector) are written out: a loop over the columns of unknown
length inside the loop over rows kept the compiler from vectorising it, and a step's five
passes over the 12k dam break's rows took 3x as long.

Row offsets: ``f``, ``rate`` and ``x`` are whole particle arrays indexed by particle row
``i``; a saved stage (``half``, ``base``) holds only the free rows, indexed ``i - i0``.
"""

import numba
import numpy as np

from sphframe.compile.jit import sized_loop


def rows(a: np.ndarray) -> np.ndarray:
    """``a`` as a 2D array of rows (a view): (n,) -> (n, 1); (n, k) unchanged."""
    return a.reshape(a.shape[0], -1)


@sized_loop()
def axpy(f, base, rate, dt, i0, i1):
    """f_i = base_{i - i0} + dt rate_i on rows i0..i1 (base may be f[i0:i1] itself)."""
    if f.shape[1] == 1:  # the widths written out: see the module docstring
        for i in numba.prange(i0, i1):
            f[i, 0] = base[i - i0, 0] + dt * rate[i, 0]
    elif f.shape[1] == 2:
        for i in numba.prange(i0, i1):
            f[i, 0] = base[i - i0, 0] + dt * rate[i, 0]
            f[i, 1] = base[i - i0, 1] + dt * rate[i, 1]
    else:
        for i in numba.prange(i0, i1):
            for c in range(f.shape[1]):
                f[i, c] = base[i - i0, c] + dt * rate[i, c]


@sized_loop()
def kick_save_predict(f, rate, half, hdt, i0, i1):
    """The first kick of kick-drift-kick and the prediction, in one pass:
    half_{i - i0} = f_i + hdt rate_i (saved), f_i = half_{i - i0} + hdt rate_i."""
    if f.shape[1] == 1:
        for i in numba.prange(i0, i1):
            a = f[i, 0] + hdt * rate[i, 0]
            half[i - i0, 0] = a
            f[i, 0] = a + hdt * rate[i, 0]
    elif f.shape[1] == 2:
        for i in numba.prange(i0, i1):
            a = f[i, 0] + hdt * rate[i, 0]
            b = f[i, 1] + hdt * rate[i, 1]
            half[i - i0, 0] = a
            half[i - i0, 1] = b
            f[i, 0] = a + hdt * rate[i, 0]
            f[i, 1] = b + hdt * rate[i, 1]
    else:
        for i in numba.prange(i0, i1):
            for c in range(f.shape[1]):
                a = f[i, c] + hdt * rate[i, c]
                half[i - i0, c] = a
                f[i, c] = a + hdt * rate[i, c]


@sized_loop()
def drift(x, v, dt, i0, i1):
    """x_i += dt v_{i - i0} on rows i0..i1 (``v``: the free rows' velocity)."""
    if x.shape[1] == 2:
        for i in numba.prange(i0, i1):
            x[i, 0] += dt * v[i - i0, 0]
            x[i, 1] += dt * v[i - i0, 1]
    else:
        for i in numba.prange(i0, i1):
            for c in range(x.shape[1]):
                x[i, c] += dt * v[i - i0, c]


@sized_loop()
def drift_shifted(x, v, vs, dt, i0, i1):
    """x_i += dt (v_{i - i0} + vs_i): the drift with a transport-velocity correction."""
    for i in numba.prange(i0, i1):
        for c in range(x.shape[1]):
            x[i, c] += dt * (v[i - i0, c] + vs[i, c])
