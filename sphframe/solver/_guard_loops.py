"""Compiled passes of the stability guard (imports numba: loaded when a run starts).

Each is one pass over a contiguous array, a few microseconds for 10^4 particles, so the guard
can afford to look at every field after every step. The passes that run every step count
(parallel, branch-free, so the compiler vectorises them); only when a count is not zero does
a serial scan find the first offending row for the diagnosis.
"""

import numba
import numpy as np

from sphframe.compile.jit import sized_loop

#: the exponent bits of a float64: all set for an infinity or a NaN
_EXPONENT = np.uint64(0x7FF0000000000000)


@sized_loop()
def count_nonfinite(bits):
    """How many entries of a flat float64 array, given as its uint64 view, are NaN or
    infinite (exponent bits all set): integer work the compiler vectorises."""
    n = 0
    for k in numba.prange(bits.shape[0]):
        n += (bits[k] & _EXPONENT) == _EXPONENT
    return n


@sized_loop()
def count_outside_range(a, start, stop, lo, hi):
    """How many a[i], i in start..stop, lie outside [lo, hi] (NaN included)."""
    n = 0
    for i in numba.prange(start, stop):
        v = a[i]
        n += not (v >= lo and v <= hi)
    return n


@sized_loop()
def count_outside_box(x, start, stop, lo, hi):
    """How many rows i in start..stop of ``x`` lie outside the box [lo, hi] (NaN included).
    The 2D and 3D rows are written out, as in :func:`max_row_norm2` (5x faster on 10k rows of
    2 than the loop over the columns)."""
    n = 0
    if x.shape[1] == 2:
        a0, a1, b0, b1 = lo[0], lo[1], hi[0], hi[1]
        for i in numba.prange(start, stop):
            v0, v1 = x[i, 0], x[i, 1]
            n += not (v0 >= a0 and v0 <= b0 and v1 >= a1 and v1 <= b1)
        return n
    if x.shape[1] == 3:
        a0, a1, a2, b0, b1, b2 = lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
        for i in numba.prange(start, stop):
            v0, v1, v2 = x[i, 0], x[i, 1], x[i, 2]
            inside = v0 >= a0 and v0 <= b0 and v1 >= a1 and v1 <= b1
            n += not (inside and v2 >= a2 and v2 <= b2)
        return n
    for i in numba.prange(start, stop):
        out = False
        for d in range(x.shape[1]):
            v = x[i, d]
            out |= not (v >= lo[d] and v <= hi[d])
        n += out
    return n


@sized_loop()
def max_row_norm2(v, start, stop):
    """Largest |v_i|^2 over rows start..stop of ``v`` (n, dim); 0 for no rows. The common
    widths are written out: a loop over the columns of unknown length inside the loop over
    rows kept the compiler from vectorising it (3x slower on 12k rows of 2)."""
    best = 0.0
    if v.shape[1] == 2:
        for i in numba.prange(start, stop):
            best = max(best, v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
    elif v.shape[1] == 3:
        for i in numba.prange(start, stop):
            best = max(best, v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
    else:
        for i in numba.prange(start, stop):
            s = 0.0
            for d in range(v.shape[1]):
                s += v[i, d] * v[i, d]
            best = max(best, s)
    return best


@numba.njit(cache=True)
def first_nonfinite(a):
    """Index of the first NaN or infinite entry of the flat array ``a``, or -1."""
    for k in range(a.shape[0]):
        v = a[k]
        if not np.isfinite(v):
            return k
    return -1


@numba.njit(cache=True)
def max_speed2(v, start, stop):
    """(largest |v_i|^2, its index i) over rows start..stop of ``v`` (n, dim)."""
    best = -1.0
    where = -1
    for i in range(start, stop):
        s = 0.0
        for d in range(v.shape[1]):
            s += v[i, d] * v[i, d]
        if s > best:
            best = s
            where = i
    return best, where


@numba.njit(cache=True)
def outside_range(a, start, stop, lo, hi):
    """First index i in start..stop with a[i] outside [lo, hi] (or NaN), or -1."""
    for i in range(start, stop):
        v = a[i]
        if not (v >= lo and v <= hi):
            return i
    return -1


@numba.njit(cache=True)
def outside_box(x, start, stop, lo, hi):
    """First row i in start..stop of ``x`` outside the box [lo, hi] (per axis), or -1."""
    for i in range(start, stop):
        for d in range(x.shape[1]):
            v = x[i, d]
            if not (v >= lo[d] and v <= hi[d]):
                return i
    return -1
