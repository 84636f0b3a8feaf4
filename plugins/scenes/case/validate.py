"""The checks a case passes before any particle is built (:func:`problems`).

Each problem is one line naming the part by its index in ``scene.geometry`` and its name, with
the rule it breaks: a part in a dimension it has no shape in, a point with the wrong number of
components, an unusable shape (a self-intersecting polygon, an open or unreadable mesh), a
part outside the domain, a part thinner than dx, an empty fluid region, fluid that overlaps a
wall (unless ``remove_overlap``), fluid that walls leave open to the domain's edge on an axis
that is not periodic, and a ``reference`` the case's geometry does not fit. The scene's model
validator raises them as one ``ValueError``, which the config pipeline reports as a
``ConfigError`` (exit 2, nothing written).
"""

from __future__ import annotations

import numpy as np

#: the wall thickness (in lattice cells) the geometric checks use: they run before the kernel
#: is known, and need only to see a wall (a polyline's band) as closed
CHECK_LAYERS = 2


def _vectors(scene) -> list[str]:
    out = []
    dim = scene.dim
    for name in ("lo", "hi"):
        v = getattr(scene.domain, name)
        if len(v) != dim:
            out.append(f"scene.domain.{name}: {v} has {len(v)} components; dim = {dim} needs {dim}")
    g = scene.gravity
    if g is not None and len(g) != dim:
        out.append(f"scene.gravity: {g} has {len(g)} components; dim = {dim} needs {dim}")
    for ax in scene.periodic:
        if ax >= dim:
            out.append(f"scene.periodic: axis {ax} does not exist in {dim}D")
    for k, part in enumerate(scene.geometry):
        if dim not in part.dims:
            dims = " or ".join(f"{d}D" for d in part.dims)
            out.append(f"{part.label(k)}: exists only in {dims}, the case is {dim}D")
            continue
        for name in part.vectors:
            v = getattr(part, name)
            if len(v) != dim:
                out.append(f"{part.label(k)}: {name} = {v} has {len(v)} components, not {dim}")
        v = getattr(part, "velocity", None)
        if v is not None and len(v) != dim:
            out.append(f"{part.label(k)}: velocity = {v} has {len(v)} components, not {dim}")
    return out


def _shapes(scene) -> list[str]:
    out = []
    lo = np.asarray(scene.domain.lo, dtype=float)
    hi = np.asarray(scene.domain.hi, dtype=float)
    if np.any(hi <= lo):
        return [f"scene.domain: hi {scene.domain.hi} must exceed lo {scene.domain.lo}"]
    tol = 1e-9 * float((hi - lo).max())
    dx = scene.dx
    for ax in scene.periodic:
        cells = (hi[ax] - lo[ax]) / dx
        if abs(cells - round(cells)) > 1e-6:
            out.append(
                f"scene.periodic: the domain's length along axis {ax} ({hi[ax] - lo[ax]:g} m) "
                f"is not a whole number of spacings dx = {dx:g} m ({cells:.4f}): a periodic "
                "lattice must close on itself"
            )
    if scene.c0 is None and scene.flow_speed is None and scene.free_fall_speed() == 0:
        out.append(
            "scene.c0: without gravity (or fluid height) there is no free-fall speed to set "
            "the sound speed from: give scene.c0 or scene.flow_speed"
        )
    if not any(p.role == "fluid" for p in scene.geometry):
        out.append("scene.geometry: a case needs at least one fluid region (fluid_box, ...)")
    for k, part in enumerate(scene.geometry):
        bad = part.problem()
        if bad:
            out.append(f"{part.label(k)}: {bad}")
            continue
        plo, phi = part.bounds()
        if np.any(plo < lo - tol) or np.any(phi > hi + tol):
            out.append(
                f"{part.label(k)}: lies outside the domain (its extent "
                f"{np.round(plo, 9).tolist()} to {np.round(phi, 9).tolist()}, the domain "
                f"{scene.domain.lo} to {scene.domain.hi}): every part must be inside it"
            )
            continue
        t = part.thickness()
        if t < dx * (1 - 1e-9):
            out.append(
                f"{part.label(k)}: is {t:.4g} m thin, thinner than dx = {dx:g} m: "
                "no lattice row would represent it"
            )
    return out


def _geometry(scene) -> list[str]:
    from .walls import layout, leaks

    lay = layout(scene, CHECK_LAYERS)
    out = []
    for k, pts in lay.fluid.items():
        part = scene.geometry[k]
        if not pts.any():
            why = (
                "a solid or an earlier region takes all of it"
                if lay.covered[k].any()
                else f"it holds no lattice point (spacing dx = {scene.dx:g} m)"
            )
            out.append(f"{part.label(k)}: the fluid region is empty: {why}")
        n = lay.overlap.get(k, 0)
        if n and not scene.remove_overlap:
            out.append(
                f"{part.label(k)}: overlaps a wall ({n} of its particles would lie inside "
                "a wall part); move it, or set scene.remove_overlap = true to remove them"
            )
    for k, sides in leaks(scene, lay).items():
        out.append(
            f"{scene.geometry[k].label(k)}: the walls leave this fluid open to the domain's edge "
            f"at {', '.join(sides)}, and that axis is not periodic: close it with a wall or "
            "add the axis to scene.periodic"
        )
    return out


def _reference(scene) -> list[str]:
    if scene.reference != "martin_moyce":
        return []
    fluid = [p for p in scene.geometry if p.role == "fluid"]
    col = fluid[0] if fluid else None
    lo = np.asarray(scene.domain.lo, dtype=float)
    if col is None or col.kind != "fluid_box":
        return ["scene.reference: 'martin_moyce' needs the first fluid part to be a fluid_box"]
    g = scene.gravity_vector()
    out = []
    if not (g[1] < 0 and all(c == 0 for i, c in enumerate(g) if i != 1)):
        out.append("scene.reference: 'martin_moyce' needs gravity along -y")
    if np.any(np.abs(np.asarray(col.lo[:2]) - lo[:2]) > 1e-12) or np.any(lo != 0):
        out.append(
            "scene.reference: 'martin_moyce' needs the domain to start at 0 and the column "
            f"(its first fluid part) at the domain's corner; the column starts at {col.lo}"
        )
    a = col.hi[0] - col.lo[0]
    if abs(a / scene.dx - round(a / scene.dx)) > 1e-6:
        out.append(
            f"scene.reference: 'martin_moyce' needs the column width a = {a:g} m to be a "
            f"whole number of spacings dx = {scene.dx:g} m"
        )
    return out


#: the problems of the cases validated last, by their dump (and their mesh files' times)
_SEEN: dict[str, tuple[str, ...]] = {}


def _key(scene) -> str:
    import os

    stamps = []
    for part in scene.geometry:
        if hasattr(part, "file"):
            try:
                stamps.append(str(os.stat(part.file).st_mtime_ns))
            except OSError:
                stamps.append("-")
    return scene.model_dump_json() + "|".join(stamps)


def problems(scene) -> list[str]:
    """Every mistake found in the case (see the module docstring), or []: the dimension and
    shape checks first; the lattice checks only when those pass. A case is validated several
    times as a config is loaded: its result is kept (the last 32 cases), so its lattice is
    built once."""
    key = _key(scene)
    if key not in _SEEN:
        out = _vectors(scene)
        if not out:
            out = _shapes(scene)
        if not out:
            out = _geometry(scene) + _reference(scene)
        if len(_SEEN) >= 32:
            _SEEN.pop(next(iter(_SEEN)))
        _SEEN[key] = tuple(out)
    return list(_SEEN[key])
