"""Vectorised evaluation of a kernel's compiled shape functions (imports numba).

This module is imported only when a kernel is evaluated, never during plugin discovery.
Pair loops take a :class:`CompiledKernel`'s ``w`` and ``dwdq`` as first-class numba functions:
each kernel gets its own specialisation of the loop, cached on disk, with no Python call per pair.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numba
import numpy as np
from sphframe.compile.jit import kernel_loop

#: q below which dw/dq / q is evaluated at this q instead (the limit q -> 0 is finite for every
#: smooth kernel; evaluating at a tiny q avoids 0/0 for coincident particles).
Q_TINY = 1e-12


class CompiledKernel(NamedTuple):
    """A kernel bound to one smoothing length and dimension, as the pair loops use it."""

    w: Callable[[float], float]
    dwdq: Callable[[float], float]
    h: float
    norm: float  # sigma_d / h^d
    radius: float  # support radius kappa * h
    dim: int
    f: Callable[[float], float] | None = None  # dwdq(q)/q without the division, if given


@kernel_loop()
def eval_w(w, q):
    """Apply a compiled scalar shape function to every entry of ``q``."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = w(q[i])
    return out


@numba.njit()  # called with a kernel function: no cache of its own (see sphframe.compile.jit)
def f_of_q(dwdq, q):
    """dw/dq / q, with the q -> 0 limit taken at ``Q_TINY``."""
    qe = q if q > Q_TINY else Q_TINY
    return dwdq(qe) / qe


@kernel_loop()
def eval_f(dwdq, q):
    """``dwdq(q) / q`` for every entry of ``q`` (finite at q = 0)."""
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = f_of_q(dwdq, q[i])
    return out
