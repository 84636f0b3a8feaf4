r"""Point-membership tests of the case scene's shapes (numpy; shapely for 2D polygons, meshio
for triangle meshes).

Every shape answers one question: which of these points does it cover? The lattice fill of a
fluid region, the wall particles of a wall or obstacle and the validation of a case are all
built from that answer on the case's lattice (:mod:`.fill`, :mod:`.walls`), so a shape is a
mask function and its bounding box, nothing more.

* boxes, circles, spheres and cylinders: closed-form tests;
* 2D polygons: shapely's vectorised ``contains_xy`` (and a one-sided ``buffer`` for a
  polyline's wall band);
* closed triangle meshes (STL, OBJ, ... read by meshio): the generalised winding number of
  Jacobson, Kavan & Sorkine-Hornung (2013, ACM Trans. Graph. 32(4), 33),
  :math:`w(\mathbf p) = \frac{1}{4\pi}\sum_t \Omega_t(\mathbf p)`, with each triangle's solid
  angle from Van Oosterom & Strackee (1983, IEEE Trans. Biomed. Eng. 30, 125),

  .. math::
      \tan\frac{\Omega}{2} = \frac{\mathbf a\cdot(\mathbf b\times\mathbf c)}
      {abc + (\mathbf a\cdot\mathbf b)c + (\mathbf b\cdot\mathbf c)a + (\mathbf c\cdot\mathbf a)b},

  :math:`\mathbf a, \mathbf b, \mathbf c` the corners relative to :math:`\mathbf p`; a point
  is inside where :math:`w > \tfrac12` (1 inside a closed, outward-oriented mesh, 0 outside).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: sides of a box, by axis and direction; the names a box outline's ``open`` list takes
SIDES = {
    "x-": (0, -1),
    "x+": (0, 1),
    "y-": (1, -1),
    "y+": (1, 1),
    "z-": (2, -1),
    "z+": (2, 1),
    "left": (0, -1),
    "right": (0, 1),
    "bottom": (1, -1),
    "top": (1, 1),
}


def in_box(x: np.ndarray, lo, hi) -> np.ndarray:
    """Points with ``lo <= x <= hi`` on every axis."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return np.all((x >= lo) & (x <= hi), axis=1)


def in_ball(x: np.ndarray, centre, radius: float) -> np.ndarray:
    d = x - np.asarray(centre, dtype=float)
    return (d * d).sum(axis=1) <= radius * radius


def in_cylinder(x: np.ndarray, centre, radius: float, axis: int, length: float) -> np.ndarray:
    """A right circular cylinder along ``axis`` whose base centre is ``centre``."""
    c = np.asarray(centre, dtype=float)
    d = x - c
    along = d[:, axis]
    others = [k for k in range(x.shape[1]) if k != axis]
    r2 = (d[:, others] ** 2).sum(axis=1)
    return (r2 <= radius * radius) & (along >= 0.0) & (along <= length)


def in_polygon(x: np.ndarray, points) -> np.ndarray:
    """2D points inside (or on the boundary of) the simple polygon ``points``."""
    import shapely

    poly = shapely.Polygon(np.asarray(points, dtype=float))
    return shapely.intersects_xy(poly, x[:, 0], x[:, 1])


def polyline_band(x: np.ndarray, points, thickness: float, side: str) -> np.ndarray:
    """2D points within ``thickness`` of the polyline ``points`` on its ``side`` ('left' or
    'right' of the direction of travel): shapely's one-sided buffer (flat ends, mitred joints,
    so the band of a corner is filled)."""
    import shapely

    line = shapely.LineString(np.asarray(points, dtype=float))
    d = thickness if side == "left" else -thickness
    band = line.buffer(d, single_sided=True, cap_style="flat", join_style="mitre")
    return shapely.intersects_xy(band, x[:, 0], x[:, 1])


def polygon_width(points) -> float:
    """The smaller side of the polygon's minimum rotated rectangle (its thickness)."""
    import shapely

    rect = shapely.minimum_rotated_rectangle(shapely.Polygon(np.asarray(points, dtype=float)))
    c = np.asarray(rect.exterior.coords)[:4]
    sides = np.sqrt(((np.roll(c, -1, axis=0) - c) ** 2).sum(axis=1))
    return float(sides.min())


def polygon_simple(points) -> str | None:
    """Why ``points`` is not a usable polygon (None when it is: valid, non-zero area)."""
    import shapely

    poly = shapely.Polygon(np.asarray(points, dtype=float))
    if not poly.is_valid:
        return f"the polygon is not simple ({shapely.is_valid_reason(poly)})"
    if poly.area <= 0:
        return "the polygon has no area"
    return None


# ---- triangle meshes --------------------------------------------------------------------------
def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The points (n, 3) and triangles (m, 3) of a mesh file (any format meshio reads: STL, OBJ,
    PLY, ...); quadrilaterals are split into two triangles. Raises ``ValueError`` naming the
    file when it cannot be read or has no triangles."""
    import meshio

    try:
        mesh = meshio.read(str(path))
    except Exception as exc:  # meshio raises many types (ReadError, KeyError, ValueError)
        raise ValueError(f"cannot read mesh {str(path)!r}: {type(exc).__name__}: {exc}") from None
    tris = []
    for block in mesh.cells:
        if block.type == "triangle":
            tris.append(np.asarray(block.data))
        elif block.type == "quad":
            q = np.asarray(block.data)
            tris += [q[:, [0, 1, 2]], q[:, [0, 2, 3]]]
    if not tris:
        raise ValueError(f"mesh {str(path)!r} has no triangles")
    pts = np.asarray(mesh.points, dtype=float)[:, :3]
    tri = np.concatenate(tris).astype(np.int64)
    return merge_vertices(pts, tri)


def merge_vertices(pts: np.ndarray, tri: np.ndarray, tol: float = 1e-9):
    """Merge coincident vertices (STL stores each triangle's corners separately)."""
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-300)
    key = np.round(pts / (tol * scale)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return pts[first], inverse.reshape(-1)[tri]


def open_edges(tri: np.ndarray) -> int:
    """Edges not shared by exactly two triangles of opposite orientation: 0 for a closed,
    consistently oriented (watertight) mesh."""
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    fwd: dict[tuple[int, int], int] = {}
    for a, b in map(tuple, e):
        fwd[(a, b)] = fwd.get((a, b), 0) + 1
    bad = 0
    for (a, b), k in fwd.items():
        if k != 1 or fwd.get((b, a), 0) != 1:
            bad += 1
    return bad


def winding_number(x: np.ndarray, pts: np.ndarray, tri: np.ndarray, chunk: int = 4096):
    """The generalised winding number of the mesh at each point of ``x`` (see the module
    docstring), in chunks of points so the (points, triangles) arrays stay small."""
    A, B, C = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    out = np.empty(len(x))
    step = max(1, chunk * 256 // max(len(tri), 1))
    for s in range(0, len(x), step):
        p = x[s : s + step, None, :]
        a, b, c = A[None] - p, B[None] - p, C[None] - p
        la, lb, lc = (np.sqrt((v * v).sum(axis=2)) for v in (a, b, c))
        det = (a * np.cross(b, c)).sum(axis=2)
        den = (
            la * lb * lc
            + (a * b).sum(axis=2) * lc
            + (b * c).sum(axis=2) * la
            + (c * a).sum(axis=2) * lb
        )
        out[s : s + step] = (2.0 * np.arctan2(det, den)).sum(axis=1) / (4.0 * np.pi)
    return out


def in_mesh(x: np.ndarray, pts: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Points inside the closed mesh (winding number above 1/2), tested only within its
    bounding box."""
    inside = np.zeros(len(x), dtype=bool)
    cand = in_box(x, pts.min(axis=0), pts.max(axis=0))
    if cand.any():
        inside[cand] = np.abs(winding_number(x[cand], pts, tri)) > 0.5
    return inside
