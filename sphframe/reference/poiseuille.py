r"""Body-force-driven plane Poiseuille flow started from rest: the transient series solution.

Fluid between no-slip plates at :math:`y = 0` and :math:`y = L`, at rest at t = 0, driven by a
uniform body force (acceleration) F along x. The velocity :math:`u(y, t)` solves
:math:`\partial_t u = \nu\,\partial_y^2 u + F`, :math:`u(0, t) = u(L, t) = 0`,
:math:`u(y, 0) = 0`. With the sine series of the steady profile,
:math:`y(L - y) = \sum_{n\ge0} \frac{8L^2}{\pi^3(2n+1)^3}\sin\frac{(2n+1)\pi y}{L}`,

.. math::
    u(y, t) = \frac{F}{2\nu}\,y(L - y) - \sum_{n=0}^{\infty}
        \frac{4FL^2}{\nu\pi^3(2n+1)^3}\,\sin\!\Big(\frac{\pi y}{L}(2n+1)\Big)
        \exp\!\Big(-\frac{(2n+1)^2\pi^2\nu t}{L^2}\Big),

which is 0 at t = 0 and tends to the parabola :math:`u_s = F y (L - y)/(2\nu)` with maximum
:math:`u_\max = F L^2/(8\nu)` at mid-channel. This is eq. (21) of Morris, Fox & Zhu (1997),
J. Comput. Phys. 136, 214-226, written for a force along +x (their form, with
:math:`\frac{F}{2\nu}y(y - L)` plus the series, is the same flow along -x).
The slowest mode decays on :math:`L^2/(\pi^2\nu)`: the transient is below
:math:`10^{-3}u_\max` (relative to :math:`u_\max`, :math:`\frac{32}{\pi^3}e^{-\pi^2\nu t/L^2}`)
once :math:`t > 0.70\,L^2/\nu`.
"""

from __future__ import annotations

import numpy as np


def u_max(F: float, L: float, nu: float) -> float:
    """Steady centre-line velocity :math:`F L^2 / (8\\nu)` [m/s]."""
    return F * L * L / (8.0 * nu)


def steady(y: np.ndarray, F: float, L: float, nu: float) -> np.ndarray:
    """Steady profile :math:`F y (L - y) / (2\\nu)` [m/s]."""
    y = np.asarray(y, dtype=float)
    return F / (2.0 * nu) * y * (L - y)


def velocity(
    y: np.ndarray, t: float, F: float, L: float, nu: float, tol: float = 1e-14
) -> np.ndarray:
    """u(y, t) from the series, summed until the next term is below ``tol`` u_max.

    ``t = inf`` (or any t where every mode has decayed) gives the steady profile.
    """
    y = np.asarray(y, dtype=float)
    us = steady(y, F, L, nu)
    if np.isinf(t):
        return us
    if t < 0:
        raise ValueError("t must be >= 0")
    if t == 0:
        return np.zeros_like(y)
    umax = u_max(F, L, nu)
    out = us.copy()
    tau = np.pi**2 * nu * t / (L * L)
    n = 0
    while True:
        k = 2 * n + 1
        coef = 4.0 * F * L * L / (nu * np.pi**3 * k**3) * np.exp(-k * k * tau)
        if abs(coef) < tol * umax:
            break
        out -= coef * np.sin(np.pi * y * k / L)
        n += 1
    return out
