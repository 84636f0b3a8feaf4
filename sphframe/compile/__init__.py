"""Compilation: the jit cache, kernel evaluation and the fusion of pair terms into loops.

This layer turns numba functions (a kernel's shape functions, the pair functions that equations
declare) into compiled loops. It imports only :mod:`sphframe.errors` and :mod:`sphframe.data`
below it; the solver and the interfaces use it, never the other way round.
"""
