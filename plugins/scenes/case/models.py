"""The parts of a case: fluid regions, walls and obstacles, as pydantic models (one per
``kind``), each with its shape's membership test (:mod:`.shapes`).

A part is data: its fields, the dimensions it exists in, its bounding box, its thickness and
which points it covers. A fluid region covers the points it is filled at; a wall or an
obstacle covers its *solid*: where fluid may not be and where its wall particles are taken
from (:mod:`.walls`). Walls and obstacles differ only in what happens to fluid inside them:
fluid inside an obstacle is not filled (a subtraction); fluid inside a wall is a mistake in
the case, refused unless the case says ``remove_overlap = true``.
"""

from __future__ import annotations

import abc
import functools
import os
from typing import Annotated, ClassVar, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from . import shapes

Vector = list[float]


class Part(BaseModel, abc.ABC):
    """What every part has: a kind, a name, the dimensions it exists in."""

    model_config = ConfigDict(extra="forbid")

    #: "fluid", "wall" or "obstacle"
    role: ClassVar[str] = ""
    #: the spatial dimensions the shape exists in
    dims: ClassVar[tuple[int, ...]] = (2, 3)
    #: the fields holding a point (checked to have dim components)
    vectors: ClassVar[tuple[str, ...]] = ()

    kind: str
    name: str = Field("", description="the part's name (in messages, gauges and figures) [-]")

    def label(self, index: int) -> str:
        name = f" {self.name!r}" if self.name else ""
        return f"scene.geometry[{index}]{name} ({self.kind})"

    @abc.abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The shape's bounding box (lo, hi)."""

    def thickness(self) -> float:
        """The shape's smallest extent, compared with dx (inf: a surface, no thickness)."""
        lo, hi = self.bounds()
        return float((hi - lo).min())

    @abc.abstractmethod
    def covers(self, x: np.ndarray, band: float) -> np.ndarray:
        """Mask of the points of ``x`` (n, dim) the part covers; ``band`` is the thickness of
        a surface part's wall (a polyline's)."""

    def problem(self) -> str | None:
        """A shape-specific mistake (an unusable polygon, an open mesh), or None."""
        return None


# ---- shapes -----------------------------------------------------------------------------------
class _Box(Part):
    vectors: ClassVar[tuple[str, ...]] = ("lo", "hi")
    lo: Vector = Field(description="lower corner [m]")
    hi: Vector = Field(description="upper corner [m]")

    def bounds(self):
        return np.asarray(self.lo, dtype=float), np.asarray(self.hi, dtype=float)

    def covers(self, x, band):
        return shapes.in_box(x, self.lo, self.hi)

    def problem(self):
        if any(h <= lo for lo, h in zip(self.lo, self.hi, strict=False)):
            return "hi must exceed lo on every axis"
        return None


class _Polygon(Part):
    dims: ClassVar[tuple[int, ...]] = (2,)
    points: list[Annotated[Vector, Field(min_length=2, max_length=2)]] = Field(
        min_length=3, description="corners [[x, y], ...] of a simple polygon, in order [m]"
    )

    def bounds(self):
        p = np.asarray(self.points, dtype=float)
        return p.min(axis=0), p.max(axis=0)

    def thickness(self):
        return shapes.polygon_width(self.points)

    def covers(self, x, band):
        return shapes.in_polygon(x, self.points)

    def problem(self):
        return shapes.polygon_simple(self.points)


class _Round(Part):
    vectors: ClassVar[tuple[str, ...]] = ("centre",)
    centre: Vector = Field(description="centre [m]")
    radius: float = Field(gt=0, description="radius [m]")

    def bounds(self):
        c = np.asarray(self.centre, dtype=float)
        return c - self.radius, c + self.radius

    def covers(self, x, band):
        return shapes.in_ball(x, self.centre, self.radius)


class _Cylinder(Part):
    dims: ClassVar[tuple[int, ...]] = (3,)
    vectors: ClassVar[tuple[str, ...]] = ("centre",)
    centre: Vector = Field(description="centre of the base [m]")
    radius: float = Field(gt=0, description="radius [m]")
    axis: Literal[0, 1, 2] = Field(1, description="axis: 0 = x, 1 = y (up), 2 = z [-]")
    length: float = Field(gt=0, description="length along the axis from the base [m]")

    def bounds(self):
        c = np.asarray(self.centre, dtype=float)
        lo, hi = c - self.radius, c + self.radius
        lo[self.axis], hi[self.axis] = c[self.axis], c[self.axis] + self.length
        return lo, hi

    def covers(self, x, band):
        return shapes.in_cylinder(x, self.centre, self.radius, self.axis, self.length)


@functools.lru_cache(maxsize=16)
def _mesh(path: str, mtime: float) -> tuple[np.ndarray, np.ndarray]:
    return shapes.read_mesh(path)


class _Mesh(Part):
    dims: ClassVar[tuple[int, ...]] = (3,)
    file: str = Field(
        description="triangle mesh file (STL, OBJ, ...: any format meshio reads), relative "
        "to the working folder [-]"
    )
    scale: float = Field(1.0, gt=0, description="factor on the file's coordinates [-]")
    offset: Vector = Field([0.0, 0.0, 0.0], description="shift after scaling [m]")

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Points (scaled and shifted) and triangles; ``ValueError`` when unreadable."""
        try:
            mtime = os.stat(self.file).st_mtime
        except OSError as exc:
            raise ValueError(f"cannot read mesh {self.file!r}: {exc.strerror}") from None
        pts, tri = _mesh(self.file, mtime)
        return pts * self.scale + np.asarray(self.offset, dtype=float), tri

    def bounds(self):
        pts, _ = self.mesh()
        return pts.min(axis=0), pts.max(axis=0)

    def covers(self, x, band):
        pts, tri = self.mesh()
        return shapes.in_mesh(x, pts, tri)

    def problem(self):
        try:
            _, tri = self.mesh()
        except ValueError as exc:
            return str(exc)
        bad = shapes.open_edges(tri)
        if bad:
            return (
                f"the mesh {self.file!r} is not closed ({bad} edges not shared by exactly two "
                "consistently oriented triangles): a solid needs a watertight mesh"
            )
        return None


# ---- fluid regions ------------------------------------------------------------------------------
class _Fluid(Part):
    role: ClassVar[str] = "fluid"
    velocity: Vector | None = Field(None, description="initial velocity (default: at rest) [m/s]")


class FluidBox(_Fluid, _Box):
    """A box of fluid; with ``compress`` (the default, under gravity along -y) its lattice
    rows are compressed hydrostatically so it starts at rest (as the built-in tank scenes)."""

    kind: Literal["fluid_box"] = "fluid_box"
    compress: bool = Field(
        True,
        description="compress the rows hydrostatically (m/rho = the space each fills; "
        "needs gravity along -y) [-]",
    )


class FluidPolygon(_Fluid, _Polygon):
    """A 2D polygon of fluid."""

    kind: Literal["fluid_polygon"] = "fluid_polygon"


class FluidCylinder(_Fluid, _Cylinder):
    """A 3D cylinder of fluid."""

    kind: Literal["fluid_cylinder"] = "fluid_cylinder"


class FluidSphere(_Fluid, _Round):
    """A 3D sphere of fluid."""

    dims: ClassVar[tuple[int, ...]] = (3,)
    kind: Literal["fluid_sphere"] = "fluid_sphere"


# ---- walls --------------------------------------------------------------------------------------
class _Solid(Part):
    role: ClassVar[str] = "wall"


class WallBox(_Solid, _Box):
    """The outline of a box (a tank): walls outside each face, the inside free, except the
    ``open`` sides (nothing there, nor beyond them)."""

    kind: Literal["wall_box"] = "wall_box"
    open: list[Literal["x-", "x+", "y-", "y+", "z-", "z+", "left", "right", "bottom", "top"]] = (
        Field(["top"], description="sides left open (x-, x+, y-, y+, z-, z+; top = y+) [-]")
    )

    def covers(self, x, band):
        solid = ~shapes.in_box(x, self.lo, self.hi)
        for side in self.open:
            axis, sign = shapes.SIDES[side]
            solid &= x[:, axis] <= self.hi[axis] if sign > 0 else x[:, axis] >= self.lo[axis]
        return solid

    def thickness(self):
        return float((np.asarray(self.hi) - np.asarray(self.lo)).min())

    def problem(self):
        bad = super().problem()
        if bad:
            return bad
        if any(shapes.SIDES[s][0] >= len(self.lo) for s in self.open):
            return f"open sides {self.open} name an axis the case does not have"
        return None


class WallPolyline(_Solid):
    """A 2D polyline wall (a slope, a beach, an open tank of any outline): wall layers on
    its ``side`` ('left' or 'right' of the direction from the first point to the last)."""

    dims: ClassVar[tuple[int, ...]] = (2,)
    kind: Literal["wall_polyline"] = "wall_polyline"
    points: list[Annotated[Vector, Field(min_length=2, max_length=2)]] = Field(
        min_length=2, description="points [[x, y], ...] along the wall surface [m]"
    )
    side: Literal["left", "right"] = Field(
        "right", description="side of the line the wall's layers are on [-]"
    )

    def bounds(self):
        p = np.asarray(self.points, dtype=float)
        return p.min(axis=0), p.max(axis=0)

    def thickness(self):
        return float("inf")  # a surface: its layers give it thickness

    def covers(self, x, band):
        return shapes.polyline_band(x, self.points, band, self.side)


class WallPolygon(_Solid, _Polygon):
    """A 2D solid polygon wall (its inside is solid)."""

    kind: Literal["wall_polygon"] = "wall_polygon"


class WallMesh(_Solid, _Mesh):
    """A 3D wall from a closed triangle mesh: its inside is solid (``solid = 'inside'``), or
    its outside (``'outside'``: a container whose inside holds the fluid)."""

    kind: Literal["wall_mesh"] = "wall_mesh"
    solid: Literal["inside", "outside"] = Field("inside", description="which side is solid [-]")

    def covers(self, x, band):
        inside = super().covers(x, band)
        return inside if self.solid == "inside" else ~inside


# ---- obstacles ----------------------------------------------------------------------------------
class _Obstacle(_Solid):
    role: ClassVar[str] = "obstacle"


class ObstacleBox(_Obstacle, _Box):
    """A solid box inside the fluid."""

    kind: Literal["obstacle_box"] = "obstacle_box"


class ObstaclePolygon(_Obstacle, _Polygon):
    """A solid 2D polygon inside the fluid."""

    kind: Literal["obstacle_polygon"] = "obstacle_polygon"


class ObstacleCircle(_Obstacle, _Round):
    """A solid 2D disc inside the fluid."""

    dims: ClassVar[tuple[int, ...]] = (2,)
    kind: Literal["obstacle_circle"] = "obstacle_circle"


class ObstacleSphere(_Obstacle, _Round):
    """A solid 3D sphere inside the fluid."""

    dims: ClassVar[tuple[int, ...]] = (3,)
    kind: Literal["obstacle_sphere"] = "obstacle_sphere"


class ObstacleCylinder(_Obstacle, _Cylinder):
    """A solid 3D cylinder inside the fluid."""

    kind: Literal["obstacle_cylinder"] = "obstacle_cylinder"


class ObstacleMesh(_Obstacle, _Mesh):
    """A solid from a closed triangle mesh (STL, OBJ, ...)."""

    kind: Literal["obstacle_mesh"] = "obstacle_mesh"


#: every part model, in the order the docs list them
PART_MODELS: tuple[type[Part], ...] = (
    FluidBox,
    FluidPolygon,
    FluidCylinder,
    FluidSphere,
    WallBox,
    WallPolyline,
    WallPolygon,
    WallMesh,
    ObstacleBox,
    ObstaclePolygon,
    ObstacleCircle,
    ObstacleCylinder,
    ObstacleSphere,
    ObstacleMesh,
)

AnyPart = Annotated[
    Union[  # noqa: UP007
        FluidBox,
        FluidPolygon,
        FluidCylinder,
        FluidSphere,
        WallBox,
        WallPolyline,
        WallPolygon,
        WallMesh,
        ObstacleBox,
        ObstaclePolygon,
        ObstacleCircle,
        ObstacleCylinder,
        ObstacleSphere,
        ObstacleMesh,
    ],
    Field(discriminator="kind"),
]
