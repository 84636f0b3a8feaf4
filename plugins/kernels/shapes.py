"""Scalar shape functions w(q), dw/dq and d²w/dq² of the first-party kernels, compiled with numba.

Each kernel spec names its functions here by their prefix (``shapes = ".shapes:cubic"``:
``cubic_w``, ``cubic_dwdq``, ``cubic_f``, ``cubic_d2wdq2``); :class:`sphframe.interfaces.Kernel`
imports this module on first use, so that plugin discovery stays free of numba. Every function
is unnormalised and returns exactly 0 for q at or beyond its kernel's support; the constants
:math:`\\sigma_d` live with the spec classes and are checked by integration in
:mod:`sphframe.testing.kernels`.

The derivatives were obtained symbolically from w(q) (and are checked against finite differences
of w by the conformance suite).
"""

import numba


# ---- cubic B-spline, Monaghan & Lattanzio (1985), support 2 --------------------------------
@numba.njit(cache=True, inline="always")
def cubic_w(q):
    """:math:`1 - \\tfrac32 q^2 + \\tfrac34 q^3` on [0, 1),
    :math:`\\tfrac14 (2 - q)^3` on [1, 2)."""
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q * q * q
    if q < 2.0:
        t = 2.0 - q
        return 0.25 * t * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def cubic_dwdq(q):
    """:math:`-3q + \\tfrac94 q^2` on [0, 1), :math:`-\\tfrac34 (2 - q)^2` on [1, 2)."""
    if q < 1.0:
        return -3.0 * q + 2.25 * q * q
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def cubic_f(q):
    """:math:`w'(q)/q`: :math:`-3 + \\tfrac94 q` on [0, 1), :math:`-\\tfrac34 (2 - q)^2/q` on
    [1, 2) (the force factor without the division on the inner half)."""
    if q < 1.0:
        return -3.0 + 2.25 * q
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * t * t / q
    return 0.0


@numba.njit(cache=True, inline="always")
def cubic_d2wdq2(q):
    """:math:`-3 + \\tfrac92 q` on [0, 1), :math:`\\tfrac32 (2 - q)` on [1, 2)."""
    if q < 1.0:
        return -3.0 + 4.5 * q
    if q < 2.0:
        return 1.5 * (2.0 - q)
    return 0.0


# ---- Lucy (1977) quartic, support 1 ---------------------------------------------------------
@numba.njit(cache=True, inline="always")
def lucy_w(q):
    """:math:`(1 + 3q)(1 - q)^3` on [0, 1)."""
    if q < 1.0:
        t = 1.0 - q
        return (1.0 + 3.0 * q) * t * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def lucy_dwdq(q):
    """:math:`-12 q (1 - q)^2` on [0, 1)."""
    if q < 1.0:
        t = 1.0 - q
        return -12.0 * q * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def lucy_f(q):
    """:math:`w'(q)/q = -12 (1 - q)^2` on [0, 1)."""
    if q < 1.0:
        t = 1.0 - q
        return -12.0 * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def lucy_d2wdq2(q):
    """:math:`-12 (1 - q)(1 - 3q)` on [0, 1)."""
    if q < 1.0:
        return -12.0 * (1.0 - q) * (1.0 - 3.0 * q)
    return 0.0


# ---- Liu, Liu & Lam (2003) quartic, support 2 ----------------------------------------------
@numba.njit(cache=True, inline="always")
def liu_w(q):
    """:math:`\\tfrac23 - \\tfrac98 q^2 + \\tfrac{19}{24} q^3 - \\tfrac5{32} q^4` on [0, 2)."""
    if q < 2.0:
        q2 = q * q
        return 2.0 / 3.0 - 1.125 * q2 + (19.0 / 24.0) * q2 * q - 0.15625 * q2 * q2
    return 0.0


@numba.njit(cache=True, inline="always")
def liu_dwdq(q):
    """:math:`-\\tfrac94 q + \\tfrac{19}8 q^2 - \\tfrac58 q^3` on [0, 2)."""
    if q < 2.0:
        return q * (-2.25 + q * (2.375 - 0.625 * q))
    return 0.0


@numba.njit(cache=True, inline="always")
def liu_f(q):
    """:math:`w'(q)/q = -\\tfrac94 + \\tfrac{19}8 q - \\tfrac58 q^2` on [0, 2)."""
    if q < 2.0:
        return -2.25 + q * (2.375 - 0.625 * q)
    return 0.0


@numba.njit(cache=True, inline="always")
def liu_d2wdq2(q):
    """:math:`-\\tfrac94 + \\tfrac{19}4 q - \\tfrac{15}8 q^2` on [0, 2) (jumps to 0 at q = 2)."""
    if q < 2.0:
        return -2.25 + q * (4.75 - 1.875 * q)
    return 0.0


# ---- quintic spline, Morris, Fox & Zhu (1997), support 3 -----------------------------------
@numba.njit(cache=True, inline="always")
def quintic_w(q):
    """:math:`(3-q)^5 - 6(2-q)^5 + 15(1-q)^5`, each term present while its base is positive."""
    if q >= 3.0:
        return 0.0
    t3 = 3.0 - q
    s = t3 * t3 * t3 * t3 * t3
    if q < 2.0:
        t2 = 2.0 - q
        s -= 6.0 * t2 * t2 * t2 * t2 * t2
    if q < 1.0:
        t1 = 1.0 - q
        s += 15.0 * t1 * t1 * t1 * t1 * t1
    return s


@numba.njit(cache=True, inline="always")
def quintic_dwdq(q):
    """:math:`-5(3-q)^4 + 30(2-q)^4 - 75(1-q)^4` (terms as in :func:`quintic_w`).

    On [0, 1) the factored form :math:`-10 q (12 - 12 q^2 + 5 q^3)` is used: the sum of the
    three terms cancels to O(q) from terms of size 480, which would make w'(q)/q (the force
    factor F) wrong at small q.
    """
    if q < 1.0:
        return -10.0 * q * (12.0 + q * q * (5.0 * q - 12.0))
    if q >= 3.0:
        return 0.0
    t3 = 3.0 - q
    s = -5.0 * t3 * t3 * t3 * t3
    if q < 2.0:
        t2 = 2.0 - q
        s += 30.0 * t2 * t2 * t2 * t2
    return s


@numba.njit(cache=True, inline="always")
def quintic_f(q):
    """:math:`w'(q)/q`: :math:`-10(12 - 12q^2 + 5q^3)` on [0, 1), :func:`quintic_dwdq` / q
    beyond."""
    if q < 1.0:
        return -10.0 * (12.0 + q * q * (5.0 * q - 12.0))
    return quintic_dwdq(q) / q


@numba.njit(cache=True, inline="always")
def quintic_d2wdq2(q):
    """:math:`20(3-q)^3 - 120(2-q)^3 + 300(1-q)^3` (terms as in :func:`quintic_w`)."""
    if q >= 3.0:
        return 0.0
    t3 = 3.0 - q
    s = 20.0 * t3 * t3 * t3
    if q < 2.0:
        t2 = 2.0 - q
        s -= 120.0 * t2 * t2 * t2
    if q < 1.0:
        t1 = 1.0 - q
        s += 300.0 * t1 * t1 * t1
    return s


# ---- Wendland (1995) C2, support 2 ----------------------------------------------------------
@numba.njit(cache=True, inline="always")
def wendland_c2_w(q):
    """:math:`(1 - q/2)^4 (2q + 1)` on [0, 2)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        t2 = t * t
        return t2 * t2 * (2.0 * q + 1.0)
    return 0.0


@numba.njit(cache=True, inline="always")
def wendland_c2_dwdq(q):
    """:math:`-5 q (1 - q/2)^3` on [0, 2)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * q * t * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def wendland_c2_f(q):
    """:math:`w'(q)/q = -5 (1 - q/2)^3` on [0, 2)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * t * t * t
    return 0.0


@numba.njit(cache=True, inline="always")
def wendland_c2_d2wdq2(q):
    """:math:`-5 (1 - q/2)^2 (1 - 2q)` on [0, 2)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * t * t * (1.0 - 2.0 * q)
    return 0.0
