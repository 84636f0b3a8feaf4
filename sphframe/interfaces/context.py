"""What a scene builds its particles from: the resolved spacing, smoothing length, dimension,
kernel and equation of state of one composed simulation (:class:`BuildContext`).

A scene is a builder, not a run: :meth:`~sphframe.interfaces.Scene.build` takes everything that
depends on the composition from this context, so the same scene object builds the right
particles for any kernel or equation of state, and can be built again for another run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.interfaces import EquationOfState, Kernel, Scene

__all__ = ["BuildContext"]


@dataclass(frozen=True, eq=False)
class BuildContext:
    r"""The composition a scene builds for.

    ``dx``: the initial particle spacing (the scene's :meth:`~sphframe.interfaces.Scene.spacing`);
    ``h``: the smoothing length :math:`h = h_\mathrm{factor}\,\Delta x`; ``dim``: the spatial
    dimension; ``kernel``: the composed kernel; ``eos``: the composed
    :class:`~sphframe.interfaces.EquationOfState`, or ``None`` when the composition has none.
    """

    dx: float
    h: float
    dim: int
    kernel: Kernel
    eos: EquationOfState | None = None

    @classmethod
    def for_scene(
        cls, scene: Scene, kernel: Kernel, eos: EquationOfState | None = None
    ) -> BuildContext:
        """The context of ``scene`` composed with ``kernel`` (and ``eos``)."""
        dx = float(scene.spacing())
        return cls(dx=dx, h=kernel.h_factor * dx, dim=int(scene.dim), kernel=kernel, eos=eos)

    @property
    def radius(self) -> float:
        r"""The kernel's support radius :math:`\kappa h`."""
        return self.kernel.radius(self.h)

    def require_eos(self, who: str) -> EquationOfState:
        """The equation of state, or ``ValueError`` saying that ``who`` needs one."""
        if self.eos is None:
            raise ValueError(
                f"equations: {who} needs an equation of state (an "
                "EquationOfState plugin such as 'tait' or 'linear_eos')"
            )
        return self.eos
