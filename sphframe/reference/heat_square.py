r"""Heat diffusion on the unit square, one hot edge: the analytic Fourier-series solution.

Unit square, :math:`T = T_b` on :math:`y = 0`, :math:`T = 0` on the other three edges,
:math:`T(x, y, 0) = 0`, :math:`\partial_t T = D\nabla^2 T`.

Steady state (separation of variables):

.. math:: T_s(x, y) = \sum_{m\ \mathrm{odd}} \frac{4T_b}{m\pi}\sin(m\pi x)
          \frac{\sinh(m\pi(1 - y))}{\sinh(m\pi)}

Transient: :math:`T = T_s - \sum_{m\,\mathrm{odd}}\sum_{n\ge1} b_{mn}\sin(m\pi x)\sin(n\pi y)
e^{-D\pi^2(m^2+n^2)t}`, where the double-sine coefficients of :math:`T_s`, from Green's
identity with :math:`\nabla^2 T_s = 0`, are :math:`b_{mn} = 8 T_b n / (m\pi^2(m^2 + n^2))`.
"""

from __future__ import annotations

import numpy as np


def steady(
    x: np.ndarray, y: np.ndarray, t_bottom: float = 100.0, terms: int | None = None
) -> np.ndarray:
    """Steady temperature; the sinh ratio is written with exponentials (no overflow).

    The m-th term decays like exp(-m pi y): by default enough terms are summed that the first
    one left out is below 1e-16 of the leading one at the smallest y > 0 asked for.
    """
    x = np.asarray(x, float)[..., None]
    y = np.asarray(y, float)[..., None]
    if terms is None:
        ymin = float(y[y > 0].min()) if np.any(y > 0) else 1.0
        terms = int(min(20000, np.ceil(37.0 / (np.pi * ymin) / 2) + 10))
    m = np.arange(1, 2 * terms, 2, dtype=float)
    ratio = (
        np.exp(-m * np.pi * y)
        * (1 - np.exp(-2 * m * np.pi * (1 - y)))
        / (1 - np.exp(-2 * m * np.pi))
    )
    return (4 * t_bottom / (m * np.pi) * np.sin(m * np.pi * x) * ratio).sum(axis=-1)


def transient(
    x: np.ndarray,
    y: np.ndarray,
    t: float,
    D: float = 1.0,
    t_bottom: float = 100.0,
    terms: int | None = None,
) -> np.ndarray:
    """Temperature at time t > 0 (the series needs more terms as t -> 0)."""
    if t <= 0:
        return np.where(np.asarray(y) <= 0, t_bottom, 0.0) * np.ones_like(np.asarray(x, float))
    if terms is None:  # e^{-D pi^2 N^2 t} < 1e-12  ->  N ~ sqrt(27.6 / (D pi^2 t))
        terms = int(min(400, max(20, np.ceil(np.sqrt(28.0 / (D * np.pi**2 * t))) + 5)))
    x = np.asarray(x, float).ravel()
    y = np.asarray(y, float).ravel()
    m = np.arange(1, 2 * terms, 2, dtype=float)
    n = np.arange(1, 2 * terms + 1, dtype=float)
    M, N = np.meshgrid(m, n, indexing="ij")
    b = (
        8
        * t_bottom
        * N
        / (M * np.pi**2 * (M**2 + N**2))
        * np.exp(-D * np.pi**2 * (M**2 + N**2) * t)
    )
    sx = np.sin(np.pi * np.outer(x, m))  # (P, M)
    sy = np.sin(np.pi * np.outer(y, n))  # (P, N)
    decay = np.einsum("pm,mn,pn->p", sx, b, sy)
    return steady(x, y, t_bottom) - decay
