"""Geometry, composition and probes shared by the free-surface scenes (hydrostatic column, dam
break).

Numpy only (no numba): the tank's wall particles, the hydrostatic initial state of a column in
weakly compressible SPH and the particle set made of the two, the composition both scenes
default to, and the interpolation of particle fields onto probe points.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import model_validator

from sphframe.data.particles import ParticleSet
from sphframe.interfaces import Scene


class TankScene(Scene):
    """What the tank scenes (hydrostatic column, dam break) share besides these helpers: water
    under gravity :math:`-y` in 2D or 3D, whose ``depth_boundary = 'periodic'`` needs
    ``dim = 3`` (checked when the scene is validated), and the constants its equations read.

    A subclass declares the fields ``dim``, ``rho0``, ``g``, ``nu`` and ``depth_boundary``
    (:func:`._depth.depth_boundary_field`) and the sound speed ``c0``."""

    if TYPE_CHECKING:  # declared by each subclass, in its own order
        dim: int
        rho0: float
        g: float
        nu: float
        depth_boundary: str

    @property
    @abc.abstractmethod
    def c0(self) -> float:
        """The artificial sound speed [m/s], from the scene's own velocity scale."""

    @model_validator(mode="after")
    def _depth_needs_3d(self):
        from ._depth import require_3d_for_periodic_depth

        require_3d_for_periodic_depth(self)
        return self

    def parts(self, particles: ParticleSet) -> dict[str, slice]:
        """The groups (``wall``) and, in 2D, the tank's faces within the wall group as a force
        gauge may name them: ``bottom`` (the rows below y = 0, corners included), ``left``
        (x < 0 above the bottom) and ``right`` (the rest), in the order :func:`tank_walls`
        builds them."""
        out = super().parts(particles)
        w = particles.group("wall")
        if particles.dim != 2 or w.stop <= w.start:
            return out
        x = particles["x"][w]
        below = x[:, 1] < 0
        nb = int(below.sum())
        nl = nb + int(((~below) & (x[:, 0] < 0)).sum())
        if below[:nb].all() and (x[nb:nl, 0] < 0).all() and (x[nl:, 0] > 0).all():
            out.update(
                bottom=slice(w.start, w.start + nb),
                left=slice(w.start + nb, w.start + nl),
                right=slice(w.start + nl, w.stop),
            )
        return out

    def constants(self) -> dict[str, Any]:
        """``rho0``, ``c0``, ``nu`` and the gravity vector :math:`(0, -g)` or
        :math:`(0, -g, 0)`."""
        g = [0.0, -self.g] if self.dim == 2 else [0.0, -self.g, 0.0]
        return {"rho0": self.rho0, "c0": self.c0, "g": g, "nu": self.nu}


def tank_walls(
    dx: float, nx: int, ny: int, layers: int, side_y: np.ndarray | None = None
) -> np.ndarray:
    r"""Wall particles of an open rectangular tank whose inside is :math:`[0, n_x\Delta x]
    \times [0, n_y\Delta x]`: ``layers`` rows below the bottom (corners included) and
    ``layers`` columns outside each side wall, on the lattice :math:`(i + \tfrac12)\Delta x`,
    so each wall face lies half a spacing from its first particle row (Adami et al. 2012).

    ``side_y``, if given, are the heights of the side-wall particles instead of
    :math:`(j + \tfrac12)\Delta x` (to follow the rows of a hydrostatically compressed column).
    """
    i = np.arange(-layers, nx + layers)
    k = np.arange(layers)
    bx, by = np.meshgrid((i + 0.5) * dx, -(k + 0.5) * dx, indexing="ij")
    j = np.arange(ny)
    side_x = np.concatenate([-(k + 0.5) * dx, nx * dx + (k + 0.5) * dx])
    sy_1d = (j + 0.5) * dx if side_y is None else np.asarray(side_y, dtype=float)
    sx, sy = np.meshgrid(side_x, sy_1d, indexing="ij")
    return np.concatenate(
        [np.column_stack([bx.ravel(), by.ravel()]), np.column_stack([sx.ravel(), sy.ravel()])]
    )


def tank_walls_3d(
    dx: float, nx: int, nz: int, layers: int, side_y: np.ndarray, depth_walls: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    r"""Wall particles of an open box-shaped tank whose inside is :math:`[0, n_x\Delta x]
    \times [0, \infty) \times [0, n_z\Delta x]` (x along the tank, y up, z across: the
    depth), on the lattice :math:`(i + \tfrac12)\Delta x` in x and z:

    * ``layers`` rows below the bottom, under the whole plan including the corners;
    * ``layers`` columns outside each end wall (x < 0, x > :math:`n_x\Delta x`) and, with
      ``depth_walls``, outside each side wall (z < 0, z > :math:`n_z\Delta x`), with the
      vertical edges where they meet (a fluid particle in a corner sees a full support of
      wall); without ``depth_walls`` the walls span only :math:`0 \le z < n_z\Delta x`, for a
      tank periodic in z.

    The wall particles above the bottom stand at the heights ``side_y`` (as in
    :func:`tank_walls`: the rows of a hydrostatically compressed column, or the lattice).
    Returns ``(x, row)``: the positions (n, 3) and, per particle, the index into ``side_y`` of
    its height, or -1 for the bottom rows.
    """
    side_y = np.asarray(side_y, dtype=float)
    k = np.arange(layers)
    ys = np.concatenate([-(k + 0.5) * dx, side_y])
    row = np.concatenate([np.full(layers, -1), np.arange(len(side_y))])
    ix = np.arange(-layers, nx + layers)
    iz = np.arange(-layers, nz + layers) if depth_walls else np.arange(nz)
    ci, ri, ki = np.meshgrid(ix, np.arange(len(ys)), iz, indexing="ij")
    inside = (ci >= 0) & (ci < nx) & (ri >= layers) & (ki >= 0) & (ki < nz)
    keep = ~inside
    x = np.column_stack([(ci[keep] + 0.5) * dx, ys[ri[keep]], (ki[keep] + 0.5) * dx])
    return x, row[ri[keep]]


def tank_wall_count(nx: int, layers: int, ny: int, nz: int = 0, depth_walls: bool = True) -> int:
    """How many wall particles :func:`tank_walls` (``nz`` = 0) or :func:`tank_walls_3d` makes
    with ``ny`` side-wall rows, without making them."""
    if not nz:
        return (nx + 2 * layers) * layers + 2 * layers * ny
    across = nz + 2 * layers if depth_walls else nz
    return (nx + 2 * layers) * (layers + ny) * across - nx * ny * nz


def hydrostatic_rows(ny: int, dx: float, rho0: float, g: float, inverse_eos) -> tuple:
    r"""Heights, densities and pressures of ``ny`` rows of particles of mass
    :math:`\rho_0\Delta x^2` at hydrostatic rest in a weakly compressible fluid.

    Row k from the top carries the mass :math:`\rho_0\Delta x(k + \tfrac12)` per unit width
    above its centre, so its pressure is exactly :math:`p_k = \rho_0 g \Delta x(k + \tfrac12)`
    (the incompressible :math:`\rho_0 g (H_0 - y)` at the uncompressed lattice height), its
    density :math:`\rho_k = \rho(p_k)` from the inverse equation of state, and its thickness
    :math:`\Delta x\,\rho_0/\rho_k`; the rows are stacked from the bottom with those
    thicknesses, so every particle's volume :math:`m/\rho` is the space it fills and the column
    (height :math:`H = \sum_k \Delta x\,\rho_0/\rho_k \le H_0 = n_y\Delta x`) starts at rest.

    ``inverse_eos(p) -> rho``: the composed equation of state's inverse, e.g.
    ``lambda p: eos.density(p, rho0, c0)``. Returns ``(y, rho, p, H)`` with the rows ordered
    bottom to top.
    """
    k = np.arange(ny)[::-1]  # bottom row first: it has ny - 1 rows above it
    p = rho0 * g * dx * (k + 0.5)
    rho = np.asarray(inverse_eos(p), dtype=float)
    thick = dx * rho0 / rho
    top = np.cumsum(thick)
    y = top - 0.5 * thick
    return y, rho, p, float(top[-1])


def column_fluid(
    dx: float, nx: int, y: np.ndarray, rho: np.ndarray, p: np.ndarray, nz: int = 0
) -> dict[str, np.ndarray]:
    r"""The fluid particles of a column of rows at heights ``y`` with densities ``rho`` and
    pressures ``p`` (:func:`hydrostatic_rows`): ``nx`` columns at :math:`x = (i + \tfrac12)
    \Delta x`, and in 3D (``nz`` > 0) ``nz`` layers at :math:`z = (k + \tfrac12)\Delta x`.
    Returns the group's ``x``, ``rho`` and ``p``, ordered by x, then y, then z."""
    xs = (np.arange(nx) + 0.5) * dx
    row: tuple[slice | None, ...]  # the profile along y, broadcast over the other axes
    if nz:
        X, Y, Z = np.meshgrid(xs, y, (np.arange(nz) + 0.5) * dx, indexing="ij")
        cols, row = [X, Y, Z], (None, slice(None), None)
    else:
        X, Y = np.meshgrid(xs, y, indexing="ij")
        cols, row = [X, Y], (None, slice(None))
    return {
        "x": np.column_stack([c.ravel() for c in cols]),
        "rho": np.broadcast_to(np.asarray(rho)[row], X.shape).ravel().copy(),
        "p": np.broadcast_to(np.asarray(p)[row], X.shape).ravel().copy(),
    }


def tank_particles(
    fluid: dict[str, np.ndarray],
    xw: np.ndarray,
    rho0: float,
    dx: float,
    rho_w: np.ndarray | None = None,
) -> ParticleSet:
    r"""The particle set of a tank: the ``fluid`` group (:func:`column_fluid`) and the wall
    particles at ``xw`` (:func:`tank_walls`, :func:`tank_walls_3d`), with densities ``rho_w``
    (:math:`\rho_0` if not given) and pressure 0; every particle at rest, of mass
    :math:`\rho_0\Delta x^d`."""
    dim = xw.shape[1]
    wall = {
        "x": xw,
        "rho": np.full(len(xw), rho0) if rho_w is None else rho_w,
        "p": np.zeros(len(xw)),
    }
    for part in (fluid, wall):
        k = part["x"].shape[0]
        # rho0 dx dx in 2D, rho0 dx**3 in 3D: written as the scenes always have, to the bit
        part["m"] = np.full(k, rho0 * dx * dx if dim == 2 else rho0 * dx**3)
        part["v"] = np.zeros((k, dim))
    return ParticleSet.from_groups(dim, {"fluid": fluid, "wall": wall})


def tank_defaults(
    scene,
    kernel: dict[str, Any],
    alpha: float,
    cfl: float,
    momentum: dict[str, Any] | None = None,
    wall: dict[str, Any] | None = None,
) -> dict[str, Any]:
    r"""The composition the tank scenes default to: weakly compressible SPH with continuity
    (form 3), the density diffusion of Molteni & Colagrossi (2009, :math:`\delta` = 0.1) with
    the hydrostatic correction of Fourtakas et al. (2019), Tait's equation (:math:`\gamma` =
    7), the momentum equation with viscosity and gravity, Monaghan's (1992) artificial
    viscosity :math:`\alpha`, free-slip Adami walls, kick-drift-kick leapfrog with the adaptive
    time step (Courant number ``cfl``, force coefficient 0.125) and a cell list; a depth-periodic
    3D tank adds its periodic z axis (:func:`._depth.depth_defaults`). ``kernel`` is the kernel
    section; ``momentum`` and ``wall`` are further parameters of those two sections."""
    from ._depth import depth_defaults

    return depth_defaults(
        scene,
        {
            "kernel": kernel,
            "neighbour_search": {"kind": "cell_list", "skin": 0.2},
            "equations": [
                {"kind": "continuity", "form": 3},
                {"kind": "delta_sph", "delta": 0.1, "hydrostatic_correction": True},
                {"kind": "tait", "gamma": 7.0},
                {"kind": "momentum", "viscosity": True, "gravity": True, **(momentum or {})},
                {"kind": "artificial_viscosity", "alpha": alpha},
            ],
            "boundaries": [{"kind": "adami_wall", "no_slip": False, **(wall or {})}],
            "integrator": {"kind": "kdk"},
            "time_step": {"kind": "adaptive", "cfl": cfl, "force": 0.125},
        },
    )


def hydrostatic_pressure(
    depth, density, g: float, p_scale: float, points: int = 4001
) -> np.ndarray:
    r"""The pressure at ``depth`` below the free surface of a barotropic fluid at rest,
    :math:`dp/dd = \rho(p)\,g`, :math:`p(0) = 0`, for any equation of state ``density(p)``.

    The depth at which the pressure reaches p is the quadrature
    :math:`d(p) = \int_0^p dq / (g\,\rho(q))`, monotonic in p; it is tabulated on ``points``
    pressures from 0 to a bound that reaches the deepest point (starting at 1.1 ``p_scale``,
    doubled until it does) by the trapezoidal rule, and inverted by linear interpolation.
    Both errors are :math:`O(\Delta p^2\,\rho'/\rho)`: below :math:`10^{-9}` of
    :math:`\rho_0 g H` for water-like equations of state with the default table (the tests
    compare it with the closed forms for Tait's and the linear equation).
    """
    depth = np.asarray(depth, dtype=float)
    deepest = float(depth.max(initial=0.0))
    p_max = 1.1 * max(float(p_scale), 1e-300)
    for _ in range(64):
        p = np.linspace(0.0, p_max, points)
        inv = 1.0 / (g * np.asarray(density(p), dtype=float))
        d = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(p))])
        if d[-1] >= deepest:
            return np.interp(depth, d, p)
        p_max *= 2.0
    raise ValueError(
        "hydrostatic_pressure: the equation of state's density grows so fast "
        "that no pressure reaches the requested depth"
    )


def kernel_weights(state, points: np.ndarray, src: np.ndarray) -> np.ndarray:
    """W(|points_a - src_j|) as a (n_points, n_src) array (brute force: few probe points)."""
    d = points[:, None, :] - src[None, :, :]
    q = np.sqrt((d * d).sum(axis=2)) / state.h
    out = np.zeros_like(q)
    near = q < state.radius / state.h
    # the compiled scalar shape function, called from Python on the few pairs in reach (this
    # avoids compiling a vectorised wrapper per kernel for a handful of probe points)
    w = state.ck.w
    out[near] = [w(float(qq)) for qq in q[near]]
    return state.ck.norm * out


def shepard(state, points: np.ndarray, field: str, group: slice | list[slice]) -> np.ndarray:
    r"""Shepard interpolation :math:`\langle f\rangle(\mathbf x) = \sum_j f_j V_j W(\mathbf x -
    \mathbf x_j) / \sum_j V_j W(\mathbf x - \mathbf x_j)`, :math:`V_j = m_j/\rho_j`, over the
    particles of ``group`` (a slice or a list of slices). NaN where no particle is in reach."""
    groups = group if isinstance(group, list) else [group]
    p = state.particles
    idx = np.concatenate([np.arange(s.start, s.stop) for s in groups])
    x, f = p["x"][idx], p[field][idx]
    vol = p["m"][idx] / p["rho"][idx]
    w = kernel_weights(state, points, x) * vol[None, :]
    sw = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(sw > 0, (w * f[None, :]).sum(axis=1) / sw, np.nan)


def linear_fit(state, point: np.ndarray, field: str, group: slice) -> float:
    r"""First-order (moving least squares) estimate of ``field`` at ``point`` from the particles
    of ``group``: the kernel-weighted least-squares plane
    :math:`f \approx f_0 + \nabla f\cdot(\mathbf x_j - \mathbf x)`, weights :math:`V_j W`.
    Exact for a linear field even where the kernel is cut by a wall or the free surface, where
    Shepard's zeroth-order average is biased by the field's gradient."""
    p = state.particles
    x, f = p["x"][group], p[field][group]
    vol = p["m"][group] / p["rho"][group]
    w = kernel_weights(state, point[None, :], x)[0] * vol
    near = w > 0
    if near.sum() < state.dim + 1:
        return float("nan")
    A = np.column_stack([np.ones(near.sum()), x[near] - point[None, :]])
    sw = np.sqrt(w[near])
    coef, *_ = np.linalg.lstsq(A * sw[:, None], f[near] * sw, rcond=None)
    return float(coef[0])


def check_tank_composition(scene, config, what: str, density_equation: bool = False) -> None:
    """What the tank scenes (hydrostatic, dam break) cannot run without, as ``ValueError``s
    naming the section: the depth settings, ``momentum``, an equation of state, (for the dam
    break) an equation for the density, and ``adami_wall`` walls."""
    from sphframe.interfaces import EquationOfState

    from ._depth import check_depth

    check_depth(scene, config, what)
    kinds = [e.kind for e in config.equations]
    if "momentum" not in kinds:
        raise ValueError(f"equations: {what} needs 'momentum'")
    if not any(isinstance(e, EquationOfState) for e in config.equations):
        raise ValueError(
            f"equations: {what} needs an equation of state (e.g. 'tait' or 'linear_eos')"
        )
    if density_equation and not ({"continuity", "summation_density"} & set(kinds)):
        raise ValueError(f"equations: {what} needs 'continuity' or 'summation_density'")
    if not any(b.kind == "adami_wall" for b in config.boundaries):
        raise ValueError(f"boundaries: {what} needs 'adami_wall' walls")
