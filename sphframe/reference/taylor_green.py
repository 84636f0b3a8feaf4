r"""The Taylor–Green vortex: an exact, decaying solution of the Navier–Stokes equations.

On the periodic square :math:`[0, L)^2`, with :math:`k = 2\pi/L`, the field

.. math::
    u &= -U e^{bt}\cos(kx)\sin(ky),\qquad v = U e^{bt}\sin(kx)\cos(ky),\\
    p &= p_b - \frac{\rho U^2}{4} e^{2bt}\big(\cos(2kx) + \cos(2ky)\big),\qquad
    b = -2\nu k^2 = -\frac{8\pi^2}{Re}\frac{U}{L},\quad Re = \frac{UL}{\nu},

solves the incompressible equations :math:`\nabla\cdot\mathbf u = 0`,
:math:`\partial_t\mathbf u + \mathbf u\cdot\nabla\mathbf u = -\nabla p/\rho + \nu\nabla^2\mathbf u`
exactly: the advection term is a gradient, balanced by the pressure, and the field is an
eigenfunction of the Laplacian (:math:`\nabla^2\mathbf u = -2k^2\mathbf u`), so it decays at
the rate :math:`b` without changing shape. The speed peaks at :math:`U e^{bt}` (at the
points :math:`x \equiv 0, L/2`, :math:`y \equiv L/4, 3L/4` and the same with x and y swapped).

Taylor, G.I. & Green, A.E. (1937), Proc. R. Soc. Lond. A 158, 499-521; as an SPH test:
Adami, Hu & Adams (2013), J. Comput. Phys. 241, 292-307, sec. 4.1.
"""

from __future__ import annotations

import numpy as np


def decay_rate(L: float = 1.0, nu: float = 0.01) -> float:
    """:math:`b = -2\\nu(2\\pi/L)^2` [1/s] (-8 pi^2 / Re for U = L = 1)."""
    return -2.0 * nu * (2.0 * np.pi / L) ** 2


def max_speed(t: float, U: float = 1.0, L: float = 1.0, nu: float = 0.01) -> float:
    """:math:`\\max|\\mathbf u| = U e^{bt}` [m/s]."""
    return U * float(np.exp(decay_rate(L, nu) * t))


def velocity(
    x: np.ndarray, t: float, U: float = 1.0, L: float = 1.0, nu: float = 0.01
) -> np.ndarray:
    """Velocity at points ``x`` (shape (n, 2)) and time t; shape (n, 2) [m/s]."""
    x = np.asarray(x, dtype=float)
    k = 2.0 * np.pi / L
    a = max_speed(t, U, L, nu)
    kx, ky = k * x[:, 0], k * x[:, 1]
    return np.column_stack([-a * np.cos(kx) * np.sin(ky), a * np.sin(kx) * np.cos(ky)])


def pressure(
    x: np.ndarray,
    t: float,
    U: float = 1.0,
    L: float = 1.0,
    nu: float = 0.01,
    rho: float = 1.0,
    p_background: float = 0.0,
) -> np.ndarray:
    """Pressure at points ``x`` and time t (mean ``p_background``) [Pa]."""
    x = np.asarray(x, dtype=float)
    k = 2.0 * np.pi / L
    a = max_speed(t, U, L, nu)
    return p_background - 0.25 * rho * a * a * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1]))


def amplitude(x: np.ndarray, v: np.ndarray, L: float = 1.0) -> float:
    r"""Least-squares amplitude :math:`A` of the Taylor–Green mode in a velocity sample:
    the A minimising :math:`\sum_i |\mathbf v_i - A\,\hat{\mathbf u}(\mathbf x_i)|^2`, with
    :math:`\hat{\mathbf u}` the unit-amplitude field. Unlike :math:`\max_i|\mathbf v_i|` it is
    not raised by particle noise, so its decay measures the viscous decay alone."""
    shape = velocity(x, 0.0, 1.0, L, 0.0)
    den = float((shape * shape).sum())
    return float((np.asarray(v) * shape).sum() / den) if den > 0 else 0.0
