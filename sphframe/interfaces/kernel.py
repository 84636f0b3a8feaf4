"""The kernel interface: a smoothing kernel W(r, h) from two scalar shape functions."""

from __future__ import annotations

import abc
import importlib
import re
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field

from sphframe.errors import PluginError
from sphframe.interfaces.plugin import PluginSpec

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.compile.kernel_eval import CompiledKernel


class Kernel(PluginSpec, abc.ABC):
    r"""A smoothing kernel :math:`W(r, h) = \sigma_d h^{-d} w(q)`, :math:`q = r/h`.

    Contract
    --------
    Must provide
        * ``support`` (class variable): the support radius in units of h, :math:`\kappa`;
          :math:`w(q) = 0` for :math:`q \ge \kappa`. (2 for the cubic spline, 1 for Lucy's quartic.)
        * ``dimensions`` (class variable): the spatial dimensions the kernel has a form in.
          (``non_negative = False`` declares a kernel negative somewhere on its support.)
        * :meth:`sigma`: the normalisation constant :math:`\sigma_d` such that
          :math:`\int W\,dV = 1` in dimension d. It belongs with the shape function it normalises.
        * the shape functions: two numba ``@njit`` scalar functions ``w(q)`` and ``dwdq(q)``,
          either declared once in ``shapes`` (below) or returned by :meth:`shape_functions`.
          They are compiled into every pair loop (no Python call per pair); they must be pure
          float -> float functions valid for every ``q >= 0`` and return 0 beyond the support.
    May provide
        :meth:`second_derivative`: a numba ``@njit`` scalar function ``d2wdq2(q)``, used by
        Laplacian operators through :meth:`lap`. Kernels without it cannot be composed with
        equations that need :math:`\nabla^2 W`.

        :meth:`gradient_factor`: a numba ``@njit`` scalar function ``f(q) = w'(q)/q``, finite at
        q = 0, written without the division where w' has the factor q (as every polynomial
        kernel's does near 0). The generated pair loops then take the force factor
        :math:`F = \sigma_d h^{-d-2} f(q)` from it instead of dividing ``dwdq(q)`` by q for
        every pair (7 % of the dam break's pair loop).
    Declaring the shape functions
        ``shapes = "module:prefix"`` (class variable) names the module of the njit functions
        ``<prefix>_w``, ``<prefix>_dwdq`` and, where the module has them, ``<prefix>_f``
        (:meth:`gradient_factor`) and ``<prefix>_d2wdq2`` (:meth:`second_derivative`);
        ``shapes = "module"`` names plain ``w``, ``dwdq``, ``f``, ``d2wdq2``. A module name
        starting with a dot is relative to the package of the class that declares it
        (``".shapes:cubic"``). The class then has the three methods, which import that module
        on first use, not when the spec module is imported (so discovery stays free of numba);
        a method the class writes itself takes precedence, and a subclass may still override
        :meth:`shape_functions` and the others by hand.
    May assume
        ``q >= 0``; h > 0 and constant across particles.
    Must not
        depend on particle data, or allocate in ``w``/``dwdq``.

    The parameter ``h_factor`` sets the smoothing length from the particle spacing,
    :math:`h = h_\mathrm{factor}\,\Delta x`.
    """

    group: ClassVar[str] = "kernels"
    section: ClassVar[str] = "kernel"
    support: ClassVar[float] = 2.0
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)
    #: False for a kernel that is negative somewhere on its support (Liu's quartic); the
    #: conformance check of w >= 0 is then skipped
    non_negative: ClassVar[bool] = True
    #: where the njit shape functions are, ``"module:prefix"`` or ``"module"`` (see the
    #: contract above); ``None``: the class writes :meth:`shape_functions` itself
    shapes: ClassVar[str | None] = None

    h_factor: float = Field(
        1.3, gt=0, le=10, description="smoothing length h in units of the particle spacing dx [-]"
    )

    @abc.abstractmethod
    def sigma(self, dim: int) -> float:
        """Normalisation constant :math:`\\sigma_d` (W = sigma_d / h^d * w(q))."""

    @abc.abstractmethod
    def shape_functions(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """The numba-compiled scalar functions ``(w, dwdq)`` of q = r/h (given by a ``shapes``
        declaration, or written by the kernel)."""

    def second_derivative(self) -> Callable[[float], float] | None:
        """Optional: the numba-compiled scalar function ``d2wdq2(q)`` (0 beyond the support),
        or ``None`` when the kernel does not provide one (the default).

        Used for the Laplacian :math:`\\nabla^2 W` (see :meth:`lap`) by operators that need it.
        """
        return None

    def gradient_factor(self) -> Callable[[float], float] | None:
        """Optional: the numba-compiled scalar function ``f(q) = dwdq(q) / q`` (finite at
        q = 0, 0 beyond the support), or ``None`` (the default: pair loops divide ``dwdq``)."""
        return None

    # ---- a ``shapes`` declaration -----------------------------------------------------------
    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A class that declares ``shapes`` gets :meth:`shape_functions`, :meth:`gradient_factor`
        and :meth:`second_derivative` resolved from it, unless it writes them itself. They are
        set on the declaring class (before the ABC counts its abstract methods), so that the
        class that gives each of them is the one that declared the shapes, as if it had
        written them (:meth:`gradient_factor_in_use` relies on that)."""
        super().__init_subclass__(**kwargs)
        declared = vars(cls).get("shapes")
        if declared is None:
            return
        if not isinstance(declared, str) or not re.fullmatch(r"\.*\w+(\.\w+)*(:\w+)?", declared):
            raise TypeError(
                f"{cls.__qualname__}.shapes must be 'module:prefix' or 'module', not {declared!r}"
            )
        for name in ("shape_functions", "gradient_factor", "second_derivative"):
            if name not in vars(cls):
                setattr(cls, name, getattr(Kernel, f"_declared_{name}"))

    def _declared(self, *suffixes: str) -> list[Callable[[float], float] | None]:
        """The functions ``<prefix>_<suffix>`` of the module named by ``shapes``, imported now
        (relative to the package of the class that declares it); ``None`` for one the module
        does not have."""
        owner = next(k for k in type(self).__mro__ if vars(k).get("shapes") is not None)
        declared = vars(owner)["shapes"]
        module, _, prefix = declared.partition(":")
        package = getattr(sys.modules.get(owner.__module__), "__package__", None)
        try:
            found = importlib.import_module(module, package or None)
        except (ImportError, TypeError) as exc:  # TypeError: relative, outside a package
            raise PluginError(
                f"kernel {self.kind!r}: shapes = {declared!r}: cannot import {module!r}: {exc}"
            ) from exc
        return [getattr(found, f"{prefix}_{s}" if prefix else s, None) for s in suffixes]

    def _declared_shape_functions(
        self,
    ) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """The numba-compiled scalar functions ``(w, dwdq)`` of q = r/h, from ``shapes``
        (``<prefix>_w``, ``<prefix>_dwdq``)."""
        w, dwdq = self._declared("w", "dwdq")
        if w is None or dwdq is None:
            raise PluginError(
                f"kernel {self.kind!r}: shapes = {self.shapes!r} names no "
                f"{'w' if w is None else 'dwdq'} function in its module"
            )
        return w, dwdq

    def _declared_gradient_factor(self) -> Callable[[float], float] | None:
        """The njit ``f(q) = dwdq(q) / q`` from ``shapes`` (``<prefix>_f``), or ``None`` if its
        module has none (the pair loops then divide ``dwdq``)."""
        return self._declared("f")[0]

    def _declared_second_derivative(self) -> Callable[[float], float] | None:
        """The njit ``d2wdq2(q)`` from ``shapes`` (``<prefix>_d2wdq2``), or ``None`` if its
        module has none (then :math:`\\nabla^2 W` is not available)."""
        return self._declared("d2wdq2")[0]

    # ---- provided -------------------------------------------------------------------------
    def gradient_factor_in_use(self) -> Callable[[float], float] | None:
        """:meth:`gradient_factor`, unless a subclass replaced :meth:`shape_functions` below
        the class that gave it: that factor belongs to other shapes, so the pair loops then
        divide the new ``dwdq`` by q (a kernel deriving from a built-in one with new shapes
        must not inherit its w'/q)."""

        def owner(name: str) -> type:
            return next(k for k in type(self).__mro__ if name in vars(k))

        if not issubclass(owner("gradient_factor"), owner("shape_functions")):
            return None
        f = self.gradient_factor()
        if f is not None and not hasattr(f, "py_func"):
            raise PluginError(
                f"kernel {self.kind!r}: gradient_factor() must return a numba "
                f"@njit function of q (or None), not {type(f).__name__} {f!r}"
            )
        return f

    def check_dimension(self, dim: int) -> None:
        """Raise ``ValueError`` naming the kernel and dimension if it has no form there."""
        if dim not in self.dimensions:
            raise ValueError(
                f"kernel {self.kind!r} has no form in {dim}D (defined in "
                f"{', '.join(f'{d}D' for d in self.dimensions)})"
            )

    def radius(self, h: float) -> float:
        """Support radius :math:`\\kappa h`."""
        return self.support * h

    def norm(self, h: float, dim: int) -> float:
        r""":math:`\sigma_d / h^d`, the factor in front of w(q)."""
        self.check_dimension(dim)
        return self.sigma(dim) / h**dim

    def compiled(self, h: float, dim: int) -> CompiledKernel:
        """What the pair loops take: the njit shape functions and the constants for this h."""
        from sphframe.compile.kernel_eval import CompiledKernel

        w, dwdq = self.shape_functions()
        return CompiledKernel(
            w=w,
            dwdq=dwdq,
            h=float(h),
            norm=self.norm(h, dim),
            radius=self.radius(h),
            dim=dim,
            f=self.gradient_factor_in_use(),
        )

    def W(self, r: Any, h: float, dim: int) -> np.ndarray:
        """Kernel value for an array of distances r (vectorised, numba inside)."""
        from sphframe.compile.kernel_eval import eval_w

        r = np.asarray(r, dtype=float)
        w, _ = self.shape_functions()
        return self.norm(h, dim) * eval_w(w, r.ravel() / h).reshape(r.shape)

    def dWdr(self, r: Any, h: float, dim: int) -> np.ndarray:
        """Radial derivative :math:`\\partial W/\\partial r` for an array of distances."""
        from sphframe.compile.kernel_eval import eval_w

        r = np.asarray(r, dtype=float)
        _, dwdq = self.shape_functions()
        return self.norm(h, dim) / h * eval_w(dwdq, r.ravel() / h).reshape(r.shape)

    def F(self, r: Any, h: float, dim: int) -> np.ndarray:
        r""":math:`F(r) = \frac{1}{r}\frac{\partial W}{\partial r}`, finite at r = 0, so that
        :math:`\nabla_i W_{ij} = F(r_{ij})\,\mathbf{x}_{ij}`."""
        from sphframe.compile.kernel_eval import eval_f

        r = np.asarray(r, dtype=float)
        _, dwdq = self.shape_functions()
        return self.norm(h, dim) / h**2 * eval_f(dwdq, r.ravel() / h).reshape(r.shape)

    def lap(self, r: Any, h: float, dim: int) -> np.ndarray:
        r"""Laplacian of the kernel for an array of distances (needs :meth:`second_derivative`):

        .. math::
            \nabla^2 W = \frac{\partial^2 W}{\partial r^2}
                        + \frac{d - 1}{r}\frac{\partial W}{\partial r}
                        = \frac{\sigma_d}{h^{d+2}}\Big(w''(q) + (d - 1)\frac{w'(q)}{q}\Big),

        finite at r = 0 (where it tends to :math:`d\,\sigma_d h^{-d-2} w''(0)`).
        """
        from sphframe.compile.kernel_eval import eval_f, eval_w

        d2wdq2 = self.second_derivative()
        if d2wdq2 is None:
            raise ValueError(
                f"kernel {self.kind!r} provides no second_derivative(), so ∇²W is "
                "not available; use the Brookshaw Laplacian"
            )
        _, dwdq = self.shape_functions()
        r = np.asarray(r, dtype=float)
        q = r.ravel() / h
        out = eval_w(d2wdq2, q)
        if dim > 1:
            out += (dim - 1) * eval_f(dwdq, q)
        return (self.norm(h, dim) / h**2 * out).reshape(r.shape)

    def gradW(self, xij: Any, h: float, dim: int) -> np.ndarray:
        r""":math:`\nabla_i W(\mathbf{x}_i - \mathbf{x}_j)` for rows of separation vectors."""
        xij = np.atleast_2d(np.asarray(xij, dtype=float))
        r = np.sqrt((xij**2).sum(axis=1))
        return self.F(r, h, dim)[:, None] * xij
