"""Compiled passes of the stability guard (imports numba: loaded when a run starts).

Each is one pass over a contiguous array, a few microseconds for 10^4 particles, so the guard
can afford to look at every field after every step.
"""

import numba
import numpy as np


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
