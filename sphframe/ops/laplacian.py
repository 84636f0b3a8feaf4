r"""The two SPH Laplacian formulas.

With :math:`V_j = m_j/\rho_j`, :math:`\mathbf{x}_{ij} = \mathbf{x}_i - \mathbf{x}_j`,
:math:`r = |\mathbf{x}_{ij}|` and :math:`\nabla_i W_{ij} = F(r)\,\mathbf{x}_{ij}`,
:math:`F = \frac1r\frac{\partial W}{\partial r} \le 0`:

(a) second-derivative form, the Laplacian of the kernel in the difference formula,

    .. math::
        \langle\nabla^2 f\rangle_i = \sum_j V_j\,(f_j - f_i)\,\nabla^2 W_{ij},
        \qquad \nabla^2 W = \frac{\partial^2 W}{\partial r^2}
        + \frac{d-1}{r}\frac{\partial W}{\partial r}
        = \frac{\sigma_d}{h^{d+2}}\Big(w''(q) + \frac{d-1}{q}\,w'(q)\Big)

    It needs the kernel's second derivative :math:`w''(q)`
    (:meth:`Kernel.second_derivative`). It is sensitive to particle disorder and, for kernels
    whose :math:`\nabla^2 W` changes sign (all the usual ones), can give the wrong sign of
    diffusion for a pair (Brookshaw 1985; Monaghan 2005).

(b) Brookshaw's form (Brookshaw 1985; Cleary & Monaghan 1999; Morris, Fox & Zhu 1997 for
    the viscous term), built from the first derivative only, the lecture's Filho form,

    .. math::
        \langle\nabla^2 f\rangle_i = 2\sum_j V_j\,(f_i - f_j)\,
        \frac{\mathbf{x}_{ij}\cdot\nabla_i W_{ij}}{r_{ij}^2 + \eta^2},
        \qquad \eta = 0.01\,h

    Sign: :math:`\mathbf{x}_{ij}\cdot\nabla_i W_{ij} = F r^2 \le 0`, so a particle hotter than
    its neighbours gets a negative Laplacian. With the Taylor expansion
    :math:`f_j - f_i = -\nabla f\cdot\mathbf{x}_{ij} + \frac12\mathbf{x}_{ij}^\top\mathsf{H}
    \mathbf{x}_{ij}` and :math:`\int r^2 F\,dV = \int r\,W'\,dV = -d` the continuum limit is
    :math:`\mathrm{tr}\,\mathsf{H} = \nabla^2 f`. For a vector field each component is treated
    alike.

References
----------
Brookshaw, L. (1985), A method of calculating radiative heat diffusion in particle
simulations, Proc. Astron. Soc. Aust. 6, 207-210.
Morris, J.P., Fox, P.J. & Zhu, Y. (1997), Modeling low Reynolds number incompressible flows
using SPH, J. Comput. Phys. 136, 214-226.
Cleary, P.W. & Monaghan, J.J. (1999), Conduction modelling using SPH, J. Comput. Phys. 148,
227-264.
Monaghan, J.J. (2005), Rep. Prog. Phys. 68, 1703-1759.
Liu, G.R. & Liu, M.B. (2003), *Smoothed Particle Hydrodynamics*, World Scientific.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from sphframe.compile.fusion import PairTerm
from sphframe.compile.kernel_eval import CompiledKernel
from sphframe.data.neighbours import NeighbourList
from sphframe.ops import _common, terms
from sphframe.ops.run import run_components

__all__ = [
    "laplacian",
    "laplacian_brookshaw",
    "laplacian_w2",
    "resolve_second_derivative",
    "LAPLACIAN_FORMS",
    "ETA_DEFAULT",
]

LAPLACIAN_FORMS = {"a": "w2", "b": "brookshaw", 1: "w2", 2: "brookshaw", "filho": "brookshaw"}

#: Brookshaw's regulariser in units of h.
ETA_DEFAULT = 0.01


def _kernel_name(kernel: Any) -> str:
    name = getattr(kernel, "kind", None) or getattr(kernel, "name", None)
    if name:
        return str(name)
    w = getattr(kernel, "w", None)
    return getattr(w, "__name__", repr(w))


def resolve_second_derivative(kernel: Any, second_derivative: Any = None) -> Callable:
    """The njit ``d2w/dq2`` to use for ``kernel``, or ``ValueError`` naming the kernel.

    ``second_derivative`` may be the njit function itself, or a :class:`~sphframe.interfaces.
    Kernel` spec whose ``second_derivative()`` returns it. Without it, a ``d2wdq2`` attribute of
    the compiled kernel is used, if it has one."""
    source = kernel
    d2 = second_derivative
    if d2 is not None and hasattr(d2, "shape_functions"):  # a Kernel spec
        source, spec = d2, d2
        getter = getattr(spec, "second_derivative", None)
        try:
            d2 = getter() if getter is not None else None
        except NotImplementedError:
            d2 = None
    elif d2 is None:
        d2 = getattr(kernel, "d2wdq2", None)
    if d2 is None:
        raise ValueError(
            f"kernel {_kernel_name(source)!r} provides no second derivative d2w/dq2 "
            "(Kernel.second_derivative()), which the nabla^2 W Laplacian needs; use the "
            "Brookshaw form (laplacian_brookshaw), which needs only dw/dq"
        )
    if not callable(d2):
        raise TypeError(f"second derivative of kernel {_kernel_name(source)!r} is not callable")
    return d2


def laplacian_brookshaw(
    kernel: CompiledKernel, x, f, m, rho, nl: NeighbourList, period=None, eta: float = ETA_DEFAULT
) -> np.ndarray:
    r"""Brookshaw (1985) Laplacian

    .. math::
        \langle\nabla^2 f\rangle_i = 2\sum_j \frac{m_j}{\rho_j}(f_i - f_j)
        \frac{\mathbf{x}_{ij}\cdot\nabla_i W_{ij}}{|\mathbf{x}_{ij}|^2 + \eta^2}

    with :math:`\eta` = ``eta`` :math:`\cdot h` (default 0.01 h). ``f`` is ``(n,)`` or
    ``(n, c)`` and the result has its shape.
    """
    if not eta >= 0:
        raise ValueError(f"eta must be >= 0 (in units of h), got {eta}")
    fields, f2, scalar, per = _common.operands(kernel, x, f, m, rho, nl, period)
    # the same pair function as the diffusion equation, one component at a time
    term = PairTerm(
        terms.laplacian_brookshaw_pair, into=("lap",), constants={"eta2": (eta * kernel.h) ** 2}
    )
    out = run_components(kernel, nl, fields, f2, term, 1, per, "laplacian (brookshaw)")
    return out[:, 0] if scalar else out


def laplacian_w2(
    kernel: CompiledKernel,
    x,
    f,
    m,
    rho,
    nl: NeighbourList,
    period=None,
    second_derivative: Any = None,
) -> np.ndarray:
    r"""Second-derivative Laplacian
    :math:`\langle\nabla^2 f\rangle_i = \sum_j \frac{m_j}{\rho_j}(f_j - f_i)\nabla^2 W_{ij}`,
    :math:`\nabla^2 W = W'' + \frac{d-1}{r}W'`.

    ``second_derivative``: the kernel's njit ``d2w/dq2``, or the
    :class:`~sphframe.interfaces.Kernel` spec (its ``second_derivative()`` is used). Raises
    ``ValueError`` naming the kernel when it has none.
    """
    d2 = resolve_second_derivative(kernel, second_derivative)
    fields, f2, scalar, per = _common.operands(kernel, x, f, m, rho, nl, period)
    term = PairTerm(
        terms.laplacian_w2_pair, into=("lap",), constants={"norm": kernel.norm, "d2wdq2": d2}
    )
    out = run_components(kernel, nl, fields, f2, term, 1, per, "laplacian (w2)")
    return out[:, 0] if scalar else out


def laplacian(
    kernel: CompiledKernel,
    x,
    f,
    m,
    rho,
    nl: NeighbourList,
    period=None,
    form: int | str = "brookshaw",
    eta: float = ETA_DEFAULT,
    second_derivative: Any = None,
) -> np.ndarray:
    r"""SPH Laplacian of a scalar or vector field.

    ``form``: ``"brookshaw"`` / ``"b"`` / ``2`` (default, :func:`laplacian_brookshaw`) or
    ``"w2"`` / ``"a"`` / ``1`` (:func:`laplacian_w2`, needs ``second_derivative``).
    """
    name = _common.pick_form(form, LAPLACIAN_FORMS, "laplacian")
    if name == "w2":
        return laplacian_w2(kernel, x, f, m, rho, nl, period, second_derivative)
    return laplacian_brookshaw(kernel, x, f, m, rho, nl, period, eta)
