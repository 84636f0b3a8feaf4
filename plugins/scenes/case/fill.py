r"""The case's lattice and the fluid filled on it (numpy).

Every particle of a case, fluid or wall, sits on one square (cubic) lattice of spacing
:math:`\Delta x` anchored at the domain's lower corner, at :math:`\mathbf x = \mathbf{lo} +
(\mathbf i + \tfrac12)\Delta x` (as the built-in tank scenes place theirs), extended beyond
the domain by ``margin`` cells on each non-periodic axis for the wall layers. So a fluid
particle and a wall particle never coincide, and a fluid region and a wall meet with the
spacing :math:`\Delta x` between their particles.

**Initial state.** A fluid region is at hydrostatic rest below its own free surface, the top
of its particles :math:`s = \max_i(-\hat{\mathbf g}\cdot\mathbf x_i) + \Delta x/2`:
:math:`p_i = \rho_0|\mathbf g|(s + \hat{\mathbf g}\cdot\mathbf x_i)`, :math:`\rho_i =
\rho(p_i)` from the composed equation of state's inverse. A ``fluid_box`` under gravity along
:math:`-y` (``compress``) instead has its rows compressed exactly as the built-in scenes'
columns (:func:`sphframe_plugins.scenes._tank.hydrostatic_rows`): each particle's volume
:math:`m/\rho` is the space it fills, so the column starts at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Lattice:
    """The lattice points of a case, in C order over the axes (x outermost: the order the
    built-in scenes list their fluid in)."""

    lo: np.ndarray  #: the domain's lower corner
    dx: float
    cells: tuple[int, ...]  #: lattice cells across the domain, per axis
    margin: tuple[int, ...]  #: cells beyond the domain, per axis (0 on a periodic axis)

    @classmethod
    def make(cls, lo, hi, dx: float, margin: int, periodic=()) -> Lattice:
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        cells = tuple(
            max(1, int(np.ceil((h - lo_) / dx - 1e-9))) for lo_, h in zip(lo, hi, strict=True)
        )
        marg = tuple(0 if k in periodic else int(margin) for k in range(len(lo)))
        return cls(lo, float(dx), cells, marg)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(n + 2 * m for n, m in zip(self.cells, self.margin, strict=True))

    def axis(self, k: int) -> np.ndarray:
        """The coordinates along axis k: :math:`lo_k + (i + \\tfrac12)\\Delta x`."""
        i = np.arange(-self.margin[k], self.cells[k] + self.margin[k])
        return self.lo[k] + (i + 0.5) * self.dx

    def index(self, k: int) -> np.ndarray:
        """Each point's lattice index along axis k (0 at the domain's first cell)."""
        grids = np.meshgrid(
            *[np.arange(-m, n + m) for n, m in zip(self.cells, self.margin, strict=True)],
            indexing="ij",
        )
        return grids[k].ravel()

    def points(self) -> np.ndarray:
        grids = np.meshgrid(*[self.axis(k) for k in range(len(self.lo))], indexing="ij")
        return np.column_stack([g.ravel() for g in grids])

    def in_domain(self) -> np.ndarray:
        """Mask of the points within the domain (not in the margin)."""
        masks = []
        for n, m in zip(self.cells, self.margin, strict=True):
            i = np.arange(-m, n + m)
            masks.append((i >= 0) & (i < n))
        grids = np.meshgrid(*masks, indexing="ij")
        return np.logical_and.reduce([g.ravel() for g in grids])


def gravity_along_y(g: np.ndarray) -> bool:
    """Gravity points along -y (the built-in scenes' convention)."""
    return bool(g[1] < 0 and np.all(np.delete(g, 1) == 0))


def region_state(
    part, x: np.ndarray, iy: np.ndarray, dx: float, rho0: float, g: np.ndarray, density
) -> dict[str, np.ndarray]:
    r"""The fluid particles of one region at the lattice points ``x`` (with their row indices
    ``iy`` along y): positions, pressure, density, velocity (see the module docstring);
    ``density(p)`` is the inverse equation of state."""
    from sphframe_plugins.scenes._tank import hydrostatic_rows

    gmag = float(np.sqrt((g * g).sum()))
    x = x.copy()
    dim = x.shape[1]
    if getattr(part, "compress", False) and gravity_along_y(g) and len(x):
        j0, j1 = int(iy.min()), int(iy.max())
        y, rho_r, p_r, _ = hydrostatic_rows(j1 - j0 + 1, dx, rho0, gmag, density)
        bottom = x[iy == j0, 1][0] - 0.5 * dx
        x[:, 1] = bottom + y[iy - j0]
        p, rho = p_r[iy - j0], rho_r[iy - j0]
    elif gmag > 0 and len(x):
        ghat = g / gmag
        height = -(x @ ghat)
        p = rho0 * gmag * (height.max() + 0.5 * dx - height)
        rho = np.asarray(density(p), dtype=float)
    else:
        p = np.zeros(len(x))
        rho = np.full(len(x), rho0)
    v = np.zeros((len(x), dim))
    if part.velocity is not None:
        v[:] = np.asarray(part.velocity, dtype=float)
    return {"x": x, "p": np.asarray(p, dtype=float), "rho": np.asarray(rho, dtype=float), "v": v}
