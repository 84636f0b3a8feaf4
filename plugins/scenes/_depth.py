"""The depth direction (z) of the 3D free-surface scenes: its boundary choice, checked against
the composition, and the mid-depth slice their figures show (numpy only)."""

from __future__ import annotations

from typing import Any

from pydantic import Field

#: the periodic boundary a depth-periodic 3D tank adds to its defaults
PERIODIC_Z = {"kind": "periodic", "axes": [2]}


def depth_boundary_field(depth: str) -> Any:
    """The 3D scenes' ``depth_boundary`` parameter, ``Literal["walls", "periodic"]``, default
    ``"walls"``; ``depth`` is the scene's name for its depth in the description."""
    return Field(
        "walls",
        description=f"3D only: walls at z = 0 and z = {depth}, or periodic in "
        "z (then the boundaries need 'periodic' with axes = [2])",
    )


def depth_defaults(scene, defaults: dict[str, Any]) -> dict[str, Any]:
    """``defaults`` with a periodic z axis added to the boundaries when ``scene`` is a 3D tank
    periodic in its depth (``depth_boundary = 'periodic'``)."""
    if scene.dim == 3 and scene.depth_boundary == "periodic":
        defaults["boundaries"] = [*defaults["boundaries"], dict(PERIODIC_Z)]
    return defaults


def _periodic_z(config) -> bool:
    return any(2 in getattr(b, "periodic_axes", lambda: ())() for b in config.boundaries)


def require_3d_for_periodic_depth(scene) -> None:
    """``depth_boundary = 'periodic'`` only makes sense in 3D (the scenes' model validator)."""
    if scene.depth_boundary == "periodic" and scene.dim != 3:
        raise ValueError(f"scene.depth_boundary: 'periodic' needs dim = 3 (dim is {scene.dim})")


def check_depth(scene, config, who: str) -> None:
    r"""Refuse a composition whose boundaries disagree with ``scene.depth_boundary``: a 3D tank
    with depth walls must not also be periodic in z (the walls would sit inside the periodic
    box); a depth-periodic one needs z periodic, over a depth of at least two kernel support
    radii (the minimum image then finds every neighbour once)."""
    if scene.dim != 3:
        return
    periodic = _periodic_z(config)
    if scene.depth_boundary == "walls" and periodic:
        raise ValueError(
            f"boundaries: {who} has walls across its depth "
            "(scene.depth_boundary = 'walls'): a periodic z axis (axis 2) "
            "needs scene.depth_boundary = 'periodic'"
        )
    if scene.depth_boundary == "periodic":
        if not periodic:
            raise ValueError(
                "boundaries: scene.depth_boundary = 'periodic' needs "
                "{'kind': 'periodic', 'axes': [2]} among the boundaries"
            )
        dx = scene.spacing()
        depth = scene.box()[1][2]
        radius = config.kernel.radius(config.kernel.h_factor * dx)
        if depth < 2.0 * radius * (1 - 1e-12):
            raise ValueError(
                f"scene.depth: a periodic depth of {depth:.4g} m "
                f"({scene.layers_z()} particle layers) is shorter than two "
                f"kernel support radii ({2 * radius:.4g} m); make it deeper"
            )


def mid_depth_layer(scene, x, dx: float):
    """Mask of the lattice layer of ``x`` nearest the mid-depth plane z = D/2 of a 3D tank, for
    its side view (:func:`sphframe.io.preview.lattice_slice`)."""
    from sphframe.io.preview import lattice_slice

    return lattice_slice(x, 2, 0.5 * scene.box()[1][2], dx)[0]
