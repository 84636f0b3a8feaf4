r"""The SPH operators as library functions over any kernel and any CSR neighbour list.

Every function takes ``(kernel, x, ..., nl, period=None)``: a
:class:`~sphframe.compile.kernel_eval.CompiledKernel` (``Kernel.compiled(h, dim)``), positions of
shape ``(n, dim)``, the fields, a :class:`~sphframe.data.neighbours.NeighbourList` holding all pairs
within the kernel support (row i includes i) and optional box lengths (0 = not periodic;
default ``nl.period``). Each operator is a pair function of :mod:`sphframe.ops.terms` run
through :func:`sphframe.ops.run.run_terms`: the framework's generated loop, which gathers over
row i (no writes to j) with the kernel's njit shape functions compiled in, so a third-party
kernel runs in the same loops as a built-in one, and a simulation runs the same code.

============================  ====================================================
module                        functions
============================  ====================================================
:mod:`.density`               ``summation_density``, ``shepard_density``
:mod:`.approximation`         ``approximate``
:mod:`.gradient`              ``gradient(form=1|2|3)``, ``gradient_plain``,
                              ``gradient_difference``, ``gradient_symmetric``
:mod:`.divergence`            ``divergence(form=1|2)``, ``divergence_plain``,
                              ``divergence_difference``
:mod:`.laplacian`             ``laplacian(form="w2"|"brookshaw")``, ``laplacian_w2``,
                              ``laplacian_brookshaw``
:mod:`.continuity`            ``continuity(form=1|2|3)``, ``continuity_direct``,
                              ``continuity_difference``, ``continuity_monaghan``
============================  ====================================================

The function names shadow the module names on the package (``sphframe.ops.gradient`` is the
function); import other names from a module with ``from sphframe.ops.gradient import ...``.
Importing this package imports numba (compilation happens on first call). See
``docs/operators.md`` for the formulas and their measured accuracy.
"""

from sphframe.ops.approximation import approximate
from sphframe.ops.continuity import (
    CONTINUITY_FORMS,
    continuity,
    continuity_difference,
    continuity_direct,
    continuity_monaghan,
)
from sphframe.ops.density import shepard_density, summation_density
from sphframe.ops.divergence import (
    DIVERGENCE_FORMS,
    divergence,
    divergence_difference,
    divergence_plain,
)
from sphframe.ops.gradient import (
    GRADIENT_FORMS,
    gradient,
    gradient_difference,
    gradient_plain,
    gradient_symmetric,
)
from sphframe.ops.laplacian import (
    ETA_DEFAULT,
    LAPLACIAN_FORMS,
    laplacian,
    laplacian_brookshaw,
    laplacian_w2,
    resolve_second_derivative,
)

__all__ = [
    "approximate",
    "summation_density",
    "shepard_density",
    "gradient",
    "gradient_plain",
    "gradient_difference",
    "gradient_symmetric",
    "GRADIENT_FORMS",
    "divergence",
    "divergence_difference",
    "divergence_plain",
    "DIVERGENCE_FORMS",
    "laplacian",
    "laplacian_brookshaw",
    "laplacian_w2",
    "resolve_second_derivative",
    "LAPLACIAN_FORMS",
    "ETA_DEFAULT",
    "continuity",
    "continuity_direct",
    "continuity_difference",
    "continuity_monaghan",
    "CONTINUITY_FORMS",
]
