"""Vectorised evaluation of a kernel's compiled shape functions (imports numba).

This module is imported only when a kernel is evaluated, never during plugin discovery. The
pair loops compile a kernel's functions in (:mod:`sphframe.compile.fusion`); here they are
evaluated over arrays of q, for the kernel's ``W``/``F``/``lap`` methods, the pre-run checks and
the conformance suite. The loops take a shape function as a first-class function value of the
one type ``float64(float64)`` (:data:`SHAPE_FUNCTION`): one compilation serves every kernel,
including one defined in ``__main__``, and numba's on-disk cache holds it, since the type does
not depend on which function is passed (a loop typed on the function itself would be compiled
again in every process; see :mod:`sphframe.compile.jit`). The price, an indirect call per
entry, is nothing next to the work of a vectorised evaluation; pair loops, which call a kernel
for every pair, inline it instead.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import numba
import numpy as np
from numba import types

#: q below which dw/dq / q is evaluated at this q instead (the limit q -> 0 is finite for every
#: smooth kernel; evaluating at a tiny q avoids 0/0 for coincident particles).
Q_TINY = 1e-12

#: the numba type of a kernel shape function: a float q to a float
SHAPE_FUNCTION = types.FunctionType(types.float64(types.float64))


class CompiledKernel(NamedTuple):
    """A kernel bound to one smoothing length and dimension, as the pair loops use it."""

    w: Callable[[float], float]
    dwdq: Callable[[float], float]
    h: float
    norm: float  # sigma_d / h^d
    radius: float  # support radius kappa * h
    dim: int
    f: Callable[[float], float] | None = None  # dwdq(q)/q without the division, if given


def _apply(w, q):
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = w(q[i])
    return out


def _apply_over_q(dwdq, q):
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        qe = q[i] if q[i] > Q_TINY else Q_TINY
        out[i] = dwdq(qe) / qe
    return out


@functools.cache
def _compiled(py_func: Callable) -> Callable:
    """``py_func`` compiled for (a shape function, a contiguous float64 array), on first use:
    with a signature numba compiles (or loads from its cache) when it decorates, a cost that
    importing this module for :class:`CompiledKernel` alone should not pay."""
    sig = types.float64[::1](SHAPE_FUNCTION, types.float64[::1])
    return numba.njit(sig, cache=True)(py_func)


def eval_w(w: Callable[[float], float], q) -> np.ndarray:
    """Apply a compiled scalar shape function (``@numba.njit``) to every entry of the 1-D
    array ``q``."""
    return _compiled(_apply)(w, np.ascontiguousarray(q, dtype=np.float64))


def eval_f(dwdq: Callable[[float], float], q) -> np.ndarray:
    """``dwdq(q) / q`` for every entry of the 1-D array ``q``, finite at q = 0 (the limit is
    taken at :data:`Q_TINY`)."""
    return _compiled(_apply_over_q)(dwdq, np.ascontiguousarray(q, dtype=np.float64))
