r"""Gauges: what a run measures over time at places the user chooses (``[[gauges]]``).

Every fluid scene's config takes a top-level list of gauges next to ``output``; each is
sampled at its own interval ``every`` (seconds of simulated time) and written to the run folder
as ``gauges/NAME.csv`` and ``plots/gauge_NAME.png`` (:mod:`sphframe.solver.gauges` measures,
:mod:`sphframe.io.output` writes). Four kinds, discriminated by ``kind``:

``probe``
    pressure, density or velocity at a point, kernel-interpolated and Shepard-normalised over
    the fluid particles in reach, :math:`\langle f\rangle(\mathbf x) = \sum_j f_j V_j W(\mathbf
    x - \mathbf x_j) / \sum_j V_j W(\mathbf x - \mathbf x_j)`, as DualSPHysics's MeasureTool
    computes its point values (Crespo et al. 2015, Comput. Phys. Commun. 187, 204, and the
    DualSPHysics user guide): it applies this kernel correction where the kernel sum
    exceeds a limit (``-kclimit``; 0.5, the default its developers give and the value of
    their CaseDambreak example) and writes a dummy value elsewhere. Here the limit is
    ``min_kernel_sum`` (0.5 too) and a reading below it is NaN (too little fluid there).
``height``
    the water depth along a vertical line, in the manner of DualSPHysics's water-level gauge
    (the highest point along the line where the kernel-summed fluid mass still exceeds a
    limit, half the reference mass of a particle in 3D and 0.4 of it in 2D, which its
    developers found closer to experiments there): see :class:`HeightGauge`.
``front``
    the fluid's front: its largest coordinate along ``axis`` plus half a spacing (the far edge
    of the outermost particle's cell, as the dam-break scene measures its front).
``force``
    the force the fluid exerts on a named fixed part (a wall, an obstacle; the parts are the
    scene's :meth:`~sphframe.interfaces.Scene.parts`): see :class:`ForceGauge`.

A gauge may name a measured series as its ``reference`` (:class:`Reference`: a CSV file of
time and value with their units); its error against that series joins the run's errors.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

#: a gauge's name: it names a file (``gauges/NAME.csv``) and the run's errors (``NAME.rms``)
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"

#: units a reference series may be given in, by quantity: the factor to SI
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "pressure": {"Pa": 1.0, "hPa": 1e2, "kPa": 1e3, "MPa": 1e6, "mbar": 1e2, "bar": 1e5},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3},
    "velocity": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "force": {"N": 1.0, "kN": 1e3, "N/m": 1.0, "kN/m": 1e3},
}
#: a dimensionless series: the scale (``time_scale``, ``value_scale``) gives its SI unit
DIMENSIONLESS = "-"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Reference(_Strict):
    r"""A measured (or otherwise known) series to compare a gauge with: a CSV file.

    The file has a header row naming its columns; lines starting with ``#`` and blank lines
    are skipped; the columns ``time`` and ``value`` hold numbers, times strictly increasing.
    In SI units the series is :math:`t = t_\mathrm{file}\,u_t\,s_t` and :math:`f =
    f_\mathrm{file}\,u_f\,s_f + f_0`, with :math:`u` the unit's factor (``time_unit``,
    ``value_unit``; ``'-'``: dimensionless, factor 1), :math:`s` the scales and :math:`f_0`
    ``value_offset``; ``t_min`` and ``t_max`` (in seconds, after the conversion) keep only the
    rows within them. A dimensionless series (the dam break's :math:`Z = z/a` against
    :math:`T = t\sqrt{2g/a}`) is given with ``'-'`` and the scales that make it SI.
    """

    file: str = Field(..., description="the CSV file (relative to the config file's folder)")
    time: str = Field("t", description="the column of the times")
    value: str = Field("value", description="the column of the values")
    time_unit: str = Field("s", description="unit of the time column: s, ms, min or '-'")
    value_unit: str = Field(
        ..., description="unit of the value column (m, cm, mm; Pa, kPa, bar; N, N/m; ...) or '-'"
    )
    time_scale: float = Field(1.0, gt=0, description="times are multiplied by this [-]")
    value_scale: float = Field(1.0, description="values are multiplied by this (not 0) [-]")
    value_offset: float = Field(0.0, description="then this is added (SI units) [SI]")
    t_min: float | None = Field(
        None, description="compare only from this time on [s] (after the unit and scale)"
    )
    t_max: float | None = Field(
        None, description="compare only up to this time [s] (after the unit and scale)"
    )

    @field_validator("value_scale")
    @classmethod
    def _nonzero(cls, v: float) -> float:
        if v == 0 or not math.isfinite(v):
            raise ValueError(f"value_scale = {v!r} must be a finite number other than 0")
        return v

    def series(self, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        """The series ``(t [s], value [SI])``; ``ValueError`` naming the file and the rule when
        it is missing, unreadable, or its unit does not measure ``quantity``."""
        units = UNITS[quantity]
        if self.value_unit != DIMENSIONLESS and self.value_unit not in units:
            raise ValueError(
                f"reference.value_unit {self.value_unit!r} is not a unit of {quantity} "
                f"(one of: {', '.join(units)}, or '-' with value_scale)"
            )
        if self.time_unit != DIMENSIONLESS and self.time_unit not in UNITS["time"]:
            raise ValueError(
                f"reference.time_unit {self.time_unit!r} is not a unit of time "
                f"(one of: {', '.join(UNITS['time'])}, or '-' with time_scale)"
            )
        t, f = read_series(Path(self.file), self.time, self.value)
        ut = 1.0 if self.time_unit == DIMENSIONLESS else UNITS["time"][self.time_unit]
        uf = 1.0 if self.value_unit == DIMENSIONLESS else units[self.value_unit]
        t, f = t * ut * self.time_scale, f * uf * self.value_scale + self.value_offset
        keep = np.ones(len(t), dtype=bool)
        if self.t_min is not None:
            keep &= t >= self.t_min * (1 - 1e-12)
        if self.t_max is not None:
            keep &= t <= self.t_max * (1 + 1e-12)
        if not keep.any():
            raise ValueError(
                f"reference: no time of {self.file!r} lies within t_min = {self.t_min} to "
                f"t_max = {self.t_max} s"
            )
        return t[keep], f[keep]


def read_series(path: Path, time: str, value: str) -> tuple[np.ndarray, np.ndarray]:
    """The columns ``time`` and ``value`` of a CSV file with a header row (``#`` comments and
    blank lines skipped); ``ValueError`` with the file, the line and the rule."""
    if not path.is_file():
        raise ValueError(f"reference.file {str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"reference.file {str(path)!r} cannot be read ({exc})") from None
    rows = [
        (k, line)
        for k, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows:
        raise ValueError(f"reference.file {str(path)!r} is empty")
    header = [c.strip() for c in next(csv.reader([rows[0][1]]))]
    for col in (time, value):
        if col not in header:
            raise ValueError(
                f"reference.file {str(path)!r} has no column {col!r} (its header: "
                f"{', '.join(map(repr, header))})"
            )
    it, iv = header.index(time), header.index(value)
    ts, vs = [], []
    for k, line in rows[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        try:
            t, v = float(cells[it]), float(cells[iv])
        except (IndexError, ValueError):
            raise ValueError(
                f"reference.file {str(path)!r} line {k}: {line.strip()!r} has no numbers in "
                f"columns {time!r} and {value!r}"
            ) from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise ValueError(f"reference.file {str(path)!r} line {k}: not a finite number")
        ts.append(t)
        vs.append(v)
    if len(ts) < 2:
        raise ValueError(f"reference.file {str(path)!r} needs at least two rows of data")
    t_arr = np.asarray(ts)
    if np.any(np.diff(t_arr) <= 0):
        k = int(np.argmax(np.diff(t_arr) <= 0)) + 1
        raise ValueError(
            f"reference.file {str(path)!r}: the times must increase strictly (row {k + 1} of "
            f"the data, t = {ts[k]:g}, follows t = {ts[k - 1]:g})"
        )
    return t_arr, np.asarray(vs)


class _Gauge(_Strict):
    """What every gauge has: a name, its sampling interval and an optional reference."""

    #: the quantity a gauge measures (the units its reference may use)
    quantity_kind: ClassVar[str] = "length"

    name: str = Field(
        ...,
        pattern=NAME_PATTERN,
        description="unique name: the CSV gauges/NAME.csv, the figure plots/gauge_NAME.png "
        "and the errors NAME.rms, NAME.rel_rms, NAME.max (a letter, then letters, digits, _)",
    )
    every: float = Field(
        ..., gt=0, description="sampling interval [s of simulated time] (and t = 0, and the end)"
    )
    reference: Reference | None = Field(
        None, description="a measured series to compare with (its error joins the run's)"
    )

    @model_validator(mode="after")
    def _reference_reads(self):
        if self.reference is not None:
            try:
                self.reference.series(self.measures())
            except ValueError as exc:
                raise ValueError(f"gauge {self.name!r}: {exc}") from None
        return self

    def measures(self) -> str:
        """The quantity measured (a key of :data:`UNITS`)."""
        return self.quantity_kind

    def unit(self, dim: int) -> str:
        """The SI unit of the readings."""
        return {
            "length": "m",
            "pressure": "Pa",
            "density": "kg/m^3",
            "velocity": "m/s",
            "force": "N/m" if dim == 2 else "N",
        }[self.measures()]

    def label(self) -> str:
        """What the readings are, for a figure's axis and the CSV header."""
        return self.measures()


class ProbeGauge(_Gauge):
    r"""A point probe: :math:`\langle f\rangle(\mathbf x) = \sum_j f_j V_j W_j /
    \sum_j V_j W_j` over the fluid particles within the kernel support of ``point``
    (:math:`V_j = m_j/\rho_j`), NaN where :math:`\sum_j V_j W_j` < ``min_kernel_sum``."""

    kind: Literal["probe"] = "probe"
    point: list[float] = Field(
        ..., min_length=1, max_length=3, description="the point [m] (dim coordinates)"
    )
    quantity: Literal["p", "rho", "vx", "vy", "vz", "speed"] = Field(
        "p",
        description="p: pressure [Pa]; rho: density [kg/m^3]; vx, vy, vz: a velocity "
        "component, speed: its magnitude [m/s]",
    )
    min_kernel_sum: float = Field(
        0.5,
        gt=0,
        le=1,
        description="least kernel sum sum_j V_j W_j for a reading (else NaN: no fluid); "
        "DualSPHysics MeasureTool's -kclimit [-]",
    )

    def measures(self) -> str:
        return {"p": "pressure", "rho": "density"}.get(self.quantity, "velocity")

    def label(self) -> str:
        return self.quantity


class HeightGauge(_Gauge):
    r"""The water depth along a vertical line.

    The line stands at ``position`` (the coordinates along the axes other than the vertical
    one, in order: x in 2D; x, z in 3D with y up) from ``bottom`` to ``top`` (default: the
    scene's domain box along the vertical, else the particles' extent). The vertical is the
    direction against gravity (the axis of the largest gravity component; the last axis with
    no gravity). Along the line, at steps of :math:`\Delta x/4`, the Shepard kernel sum
    :math:`S(\mathbf x) = \sum_j V_j W(\mathbf x - \mathbf x_j)` over the fluid is evaluated:
    1 in the bulk, 0 in the air and :math:`\tfrac12` on a flat free surface (half the kernel's
    support filled). The surface is the highest point where :math:`S` falls through
    ``threshold`` (linear interpolation between the two samples around it) and the reading
    is its height above ``bottom``; 0 when :math:`S` < ``threshold`` all along (a dry line).
    Within a support of a wall the fluid's sum is cut by the wall: place the line farther
    from walls than the kernel's support.
    """

    kind: Literal["height"] = "height"
    position: list[float] = Field(
        ...,
        min_length=0,
        max_length=2,
        description="horizontal position of the line [m] (dim - 1 coordinates)",
    )
    threshold: float = Field(
        0.5, gt=0, lt=1, description="kernel sum S at the free surface [-] (1/2: flat surface)"
    )
    bottom: float | None = Field(
        None, description="lower end of the line [m]; default: the domain's bottom"
    )
    top: float | None = Field(None, description="upper end of the line [m]; default: the top")

    def label(self) -> str:
        return "height"

    @model_validator(mode="after")
    def _ends(self):
        if self.bottom is not None and self.top is not None and self.top <= self.bottom:
            raise ValueError(
                f"gauge {self.name!r}: top = {self.top:g} must be above bottom = {self.bottom:g}"
            )
        return self


class FrontGauge(_Gauge):
    """The front: the fluid's largest coordinate along ``axis`` plus half a spacing."""

    kind: Literal["front"] = "front"
    axis: int = Field(0, ge=0, le=2, description="the axis (0 x, 1 y, 2 z) [-]")

    def label(self) -> str:
        return "front"


class ForceGauge(_Gauge):
    r"""The force the fluid exerts on a fixed part, component ``component``.

    By Newton's third law it is minus the momentum rate that the part's particles impose on
    the fluid: :math:`\mathbf F = -\sum_{i\in\mathrm{fluid}} m_i \sum_{j\in\mathrm{part}}
    \mathbf a_{ij}`, with :math:`\mathbf a_{ij}` the pair accelerations of the composed
    equations that write ``dv`` (pressure, viscosity, artificial viscosity ...: the pair
    terms the solver itself evaluates, see :mod:`sphframe.solver.gauges`). For the
    momentum equation (symmetric pressure gradient, Morris viscosity) that is

    .. math:: \mathbf F = \sum_{i}\sum_{j\in\mathrm{part}} m_i m_j\Big[\Big(
              \frac{p_i}{\rho_i^2} + \frac{p_j}{\rho_j^2}\Big)\nabla_i W_{ij}
              - \nu\Big(\frac1{\rho_i} + \frac1{\rho_j}\Big)\frac{\mathbf x_{ij}\cdot
              \nabla_i W_{ij}}{r_{ij}^2 + \eta^2}\mathbf v_{ij}\Big],

    with the wall's pressure and velocity from the Adami boundary. Per unit width (N/m) in
    2D, N in 3D. With Filho's modified pressure the hydrostatic part of the pressure is not
    carried by the particles, so the gauge then gives the force of the modified pressure only.
    """

    quantity_kind: ClassVar[str] = "force"

    kind: Literal["force"] = "force"
    part: str = Field(..., description="the part: a name among the scene's parts (e.g. wall)")
    component: Literal["x", "y", "z", "magnitude"] = Field(
        "x", description="the component recorded (or the magnitude)"
    )

    def label(self) -> str:
        return f"F_{self.component}" if self.component != "magnitude" else "|F|"


#: the gauge models by their ``kind`` (what a front end offers to add)
GAUGE_KINDS: dict[str, type[_Gauge]] = {
    cls.model_fields["kind"].default: cls
    for cls in (ProbeGauge, HeightGauge, FrontGauge, ForceGauge)
}

Gauge = Annotated[ProbeGauge | HeightGauge | FrontGauge | ForceGauge, Field(discriminator="kind")]


def vertical_axis(gravity: Any, dim: int) -> tuple[int, float]:
    """The vertical axis and its upward sign: against the largest gravity component (the
    last axis, upwards, without gravity)."""
    g = np.zeros(dim)
    if gravity is not None:
        gv = np.asarray(gravity, dtype=float).reshape(-1)[:dim]
        g[: len(gv)] = gv
    if not np.any(g):
        return dim - 1, 1.0
    ax = int(np.argmax(np.abs(g)))
    return ax, -1.0 if g[ax] > 0 else 1.0


def check_gauges(gauges: list[Any], scene: Any) -> list[str]:
    """What can be checked before any particle exists, as ``path: message`` lines naming each
    gauge by its index and name (empty: nothing wrong): unique names, points with the scene's
    dimension inside its domain box, a front axis and a force component the dimension has."""
    seen: dict[str, int] = {}
    dim = scene.dim
    box = scene.box()
    gravity = scene.constants().get("g")
    problems = []
    for k, g in enumerate(gauges):
        where = f"gauges[{k}]: gauge {g.name!r}"
        if g.name in seen:
            problems.append(
                f"{where}: the name {g.name!r} is also gauges[{seen[g.name]}]'s; gauge names "
                f"must be unique"
            )
        seen.setdefault(g.name, k)
        if isinstance(g, ProbeGauge):
            if g.quantity == "vz" and dim < 3:
                problems.append(f"{where}: quantity 'vz' does not exist in {dim}D")
            if len(g.point) != dim:
                problems.append(
                    f"{where}: point {g.point} has {len(g.point)} coordinates; the scene is {dim}D"
                )
            elif box is not None and not _inside(g.point, box):
                problems.append(f"{where}: point {g.point} is outside the domain {_box_text(box)}")
        elif isinstance(g, HeightGauge):
            if len(g.position) != dim - 1:
                problems.append(
                    f"{where}: position {g.position} has {len(g.position)} coordinates; a "
                    f"vertical line in {dim}D needs {dim - 1} (the axes other than the "
                    f"vertical one)"
                )
            elif box is not None:
                up, _ = vertical_axis(gravity, dim)
                lo = np.delete(np.asarray(box[0], float), up)
                hi = np.delete(np.asarray(box[1], float), up)
                if not _inside(g.position, (lo, hi)):
                    problems.append(
                        f"{where}: position {g.position} is outside the domain "
                        f"{_box_text(box)} (horizontal axes)"
                    )
        elif isinstance(g, FrontGauge) and g.axis >= dim:
            problems.append(f"{where}: axis {g.axis} does not exist in {dim}D")
        elif isinstance(g, ForceGauge) and g.component == "z" and dim < 3:
            problems.append(f"{where}: component 'z' does not exist in {dim}D")
    return problems


def _inside(point: Any, box: tuple[Any, Any]) -> bool:
    p = np.asarray(point, dtype=float)
    lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
    return bool(np.all(p >= lo) and np.all(p <= hi))


def _box_text(box: tuple[Any, Any]) -> str:
    lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
    return " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi, strict=True))


def resolve_reference_files(data: dict[str, Any], folder: Path) -> None:
    """Make the relative ``reference.file`` of each gauge in a config dict read from a file in
    ``folder`` relative to that folder (in place), so a config runs from anywhere and the run
    folder's ``config.toml`` still finds its reference."""
    gauges = data.get("gauges")
    if not isinstance(gauges, list):
        return
    for g in gauges:
        ref = g.get("reference") if isinstance(g, dict) else None
        if isinstance(ref, dict) and isinstance(ref.get("file"), str):
            p = Path(ref["file"])
            if not p.is_absolute():
                ref["file"] = str((folder / p).absolute())


__all__ = [
    "DIMENSIONLESS",
    "ForceGauge",
    "FrontGauge",
    "Gauge",
    "HeightGauge",
    "NAME_PATTERN",
    "ProbeGauge",
    "Reference",
    "UNITS",
    "check_gauges",
    "read_series",
    "resolve_reference_files",
    "vertical_axis",
]
