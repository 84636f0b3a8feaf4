r"""Richardson extrapolation and Roache's grid convergence index (GCI) of a study's quantity.

A user's own case rarely has an analytic answer. Three or more runs that differ only in
resolution still estimate the discretisation error of any scalar they report (an error norm,
a probe value, a front position at a time), if the runs are in the *asymptotic range*, where
:math:`f(h) = f_0 + C h^p` holds with one order p.

With the spacings :math:`h_1 < h_2 < h_3` (1 the finest), values :math:`f_i`, the ratios
:math:`r_{21} = h_2/h_1`, :math:`r_{32} = h_3/h_2` and the differences
:math:`\varepsilon_{21} = f_2 - f_1`, :math:`\varepsilon_{32} = f_3 - f_2`:

* the *convergence ratio* :math:`R = \varepsilon_{21}/\varepsilon_{32}` says which regime the
  three runs are in: :math:`R < 0` oscillatory; otherwise monotone convergence when the
  observed order below is positive (for a constant refinement ratio: :math:`0 < R < 1`), else
  divergent (Stern et al. 2001, *J. Fluids Eng.* 123:793);
* the *observed order* p solves
  :math:`p \ln r_{21} = \ln|\varepsilon_{32}/\varepsilon_{21}| + \ln((r_{21}^p - s)/(r_{32}^p - s))`
  with :math:`s = \operatorname{sign}(\varepsilon_{32}/\varepsilon_{21})`, by fixed-point
  iteration;
  for a constant ratio the second term is zero (Celik et al. 2008, *J. Fluids Eng.* 130:078001);
* the *extrapolated value* is :math:`f_{ext} = (r_{21}^p f_1 - f_2)/(r_{21}^p - 1)`, and the
  *estimated error* of the finest run :math:`|f_1 - f_{ext}| = |\varepsilon_{21}|/(r_{21}^p-1)`;
* Roache's *GCI* of the finest run is :math:`F_s |\varepsilon_{21}/f_1| / (r_{21}^p - 1)`, a
  relative band, with the safety factor :math:`F_s = 1.25` for three or more grids
  (Roache 1998, *Verification and Validation in Computational Science and Engineering*, and
  Roache 1994, *J. Fluids Eng.* 116:405; 3 for two grids, not offered here). ``gci_abs`` is the
  same band in the quantity's units (:math:`F_s` times the estimated error).

The estimate is flagged (``asymptotic`` False, ``flag`` saying why) when the three runs are
oscillatory or divergent, when the two finest agree to round-off while the coarser differs (no
order can be observed), or when the observed order is not positive and finite. With more than
three resolutions the estimate uses the finest three; the order of every consecutive triple
is listed (``orders``), coarsest last, and the estimate is flagged too when the order of the
finest three and that of the next three differ by more than a factor 1.5 (or the next is not
positive): the coarser runs are not in the asymptotic range, so the finer may not be either.
With three resolutions only, nothing tells a sequence that is not yet asymptotic from one
that is: an unflagged estimate from three runs is a hypothesis, not a check.

What it estimates is the distance of the finest run from the limit of the runs as the
resolution grows with everything else fixed (for SPH: h/dx, the time step, the model). An
error that does not vanish with resolution there (SPH's discretisation error at a fixed h/dx,
a model error against an experiment) is invisible to it: for an error against a reference, an
extrapolated value far from 0 says so.

Only the arithmetic is here; :func:`estimates` applies it to the families of a study
(runs that differ only in the swept resolution).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

#: Roache's safety factor for three or more grids
SAFETY_FACTOR = 1.25
#: orders of consecutive triples differing by more than this factor are flagged
ORDER_SPREAD = 1.5
#: differences below this fraction of the values' size are round-off
ROUNDOFF = 1e-12


@dataclass(frozen=True)
class Richardson:
    """The estimate for one family's quantity (``h``, ``values`` finest first)."""

    quantity: str
    h: tuple[float, ...]
    values: tuple[float, ...]
    convergence: str  # monotone, oscillatory, divergent, converged, degenerate
    ratio: float  # R = eps21 / eps32
    order: float  # observed order p (NaN where none)
    extrapolated: float  # f_ext (NaN where it cannot be estimated)
    error: float  # estimated error of the finest run, |f1 - f_ext|
    gci: float  # Roache's GCI of the finest run (relative, Fs |eps21 / f1| / (r^p - 1))
    gci_abs: float  # Fs * error, in the quantity's units
    safety_factor: float = SAFETY_FACTOR
    orders: tuple[float, ...] = ()  # the order of each consecutive triple, finest first
    flag: str = ""  # why the estimate is not in the asymptotic range ("" when it is)
    labels: tuple[str, ...] = field(default=(), compare=False)  # the runs' resolutions

    @property
    def asymptotic(self) -> bool:
        """Not flagged: no sign that the runs are outside the asymptotic range."""
        return not self.flag

    @property
    def checked(self) -> bool:
        """Whether the asymptotic range was checked (four or more resolutions: a second
        triple's order to compare); three resolutions only assume it."""
        return len(self.orders) > 1

    @property
    def note(self) -> str:
        """The flag, or what an unflagged estimate rests on."""
        if self.flag:
            return self.flag
        if not self.checked and self.convergence == "monotone":
            return "three resolutions: the asymptotic range is assumed, not checked (add a fourth)"
        return ""

    def as_dict(self) -> dict[str, Any]:
        return {
            "quantity": self.quantity,
            "h": list(self.h),
            "values": list(self.values),
            "resolutions": list(self.labels),
            "convergence": self.convergence,
            "ratio": self.ratio,
            "order": self.order,
            "orders": list(self.orders),
            "extrapolated": self.extrapolated,
            "estimated_error": self.error,
            "gci": self.gci,
            "gci_abs": self.gci_abs,
            "safety_factor": self.safety_factor,
            "asymptotic": self.asymptotic,
            "checked": self.checked,
            "flag": self.flag,
            "note": self.note,
        }


def observed_order(r21: float, r32: float, e21: float, e32: float) -> float:
    """The order p of three runs (Celik et al. 2008, eq. 3): a fixed-point iteration, exact in
    one step for a constant refinement ratio. NaN when the differences do not define one."""
    if e21 == 0.0 or e32 == 0.0:
        return math.nan
    q = e32 / e21
    s = 1.0 if q > 0 else -1.0
    ln21 = math.log(r21)
    p = math.log(abs(q)) / ln21
    if abs(r21 - r32) <= 1e-12 * r21:
        return p
    for _ in range(200):
        try:
            new = (math.log(abs(q)) + math.log((r21**p - s) / (r32**p - s))) / ln21
        except (ValueError, ZeroDivisionError, OverflowError):
            return math.nan
        if abs(new - p) <= 1e-13 * max(1.0, abs(p)):
            return new
        p = new
    return math.nan  # no fixed point: the three runs define no single order


def richardson(
    h: Sequence[float],
    values: Sequence[float],
    quantity: str = "",
    safety_factor: float = SAFETY_FACTOR,
    labels: Sequence[str] = (),
) -> Richardson:
    """The estimate from three or more runs of spacings ``h`` (any order) and their
    ``values``. ``ValueError`` for fewer than three distinct positive spacings."""
    pairs = sorted(zip(h, values, labels or [""] * len(h), strict=True), key=lambda t: t[0])
    hs = tuple(float(a) for a, _, _ in pairs)
    fs = tuple(float(b) for _, b, _ in pairs)
    labs = tuple(str(c) for _, _, c in pairs)
    if len(hs) < 3 or len(set(hs)) < len(hs) or hs[0] <= 0:
        raise ValueError(
            f"a Richardson estimate needs three or more distinct positive spacings; got {hs}"
        )
    if not all(math.isfinite(f) for f in fs):
        raise ValueError(f"a Richardson estimate needs finite values; got {fs}")

    def triple(k: int) -> tuple[float, float, float, float]:
        return hs[k + 1] / hs[k], hs[k + 2] / hs[k + 1], fs[k + 1] - fs[k], fs[k + 2] - fs[k + 1]

    orders = tuple(observed_order(*triple(k)) for k in range(len(hs) - 2))
    r21, _, e21, e32 = triple(0)
    scale = max(abs(f) for f in fs[:3])
    tiny = ROUNDOFF * scale if scale > 0 else 0.0
    nan = math.nan
    base = dict(quantity=quantity, h=hs, values=fs, labels=labs, safety_factor=safety_factor)
    if abs(e21) <= tiny and abs(e32) <= tiny:
        return Richardson(
            **base,  # type: ignore[arg-type]
            convergence="converged",
            ratio=nan,
            order=nan,
            extrapolated=fs[0],
            error=0.0,
            gci=0.0,
            gci_abs=0.0,
            orders=orders,
            flag="",
        )
    if abs(e21) <= tiny or abs(e32) <= tiny:
        return Richardson(
            **base,  # type: ignore[arg-type]
            convergence="degenerate",
            ratio=nan if abs(e32) <= tiny else e21 / e32,
            order=nan,
            extrapolated=nan,
            error=nan,
            gci=nan,
            gci_abs=nan,
            orders=orders,
            flag="two of the three finest values agree to round-off: no order can be observed",
        )
    ratio = e21 / e32
    p = orders[0]
    # same-signed differences: converging when the order is positive (for a constant ratio
    # r that is R < 1; with unequal ratios the finest two may differ more and still converge)
    convergence = (
        "oscillatory" if ratio < 0 else "monotone" if math.isfinite(p) and p > 0 else "divergent"
    )
    flag = ""
    if convergence == "divergent":
        flag = (
            f"divergent: the differences do not shrink with the spacing (R = {ratio:.3g}, "
            f"p = {p:.3g})"
        )
    elif convergence == "oscillatory":
        flag = f"oscillatory: the differences change sign (R = {ratio:.3g} < 0)"
    elif len(orders) > 1 and not (
        math.isfinite(orders[1])
        and orders[1] > 0
        and max(p, orders[1]) / min(p, orders[1]) <= ORDER_SPREAD
    ):
        flag = (
            f"the order is not settled: {p:.3g} from the finest three, {orders[1]:.3g} "
            "from the next three"
        )
    if convergence == "divergent" or not math.isfinite(p) or p <= 0:
        est = ext = gci = gabs = nan
    else:
        rp = r21**p
        est = abs(e21) / (rp - 1.0)
        ext = (rp * fs[0] - fs[1]) / (rp - 1.0)
        gci = safety_factor * abs(e21 / fs[0]) / (rp - 1.0) if fs[0] != 0 else nan
        gabs = safety_factor * est
    return Richardson(
        **base,  # type: ignore[arg-type]
        convergence=convergence,
        ratio=ratio,
        order=p,
        extrapolated=ext,
        error=est,
        gci=gci,
        gci_abs=gabs,
        orders=orders,
        flag=flag,
    )


# ---- a study's families ---------------------------------------------------------------------
def check_estimate(quantity: str, resolution: str | None, sweeps: Sequence[str]) -> None:
    """``ConfigError`` (before any run) when a study asked for an estimate sweeps no
    resolution."""
    if resolution is None:
        from sphframe.errors import ConfigError

        raise ConfigError(
            [
                f"--estimate {quantity}: needs a swept resolution (scene.n, scene.dx, ...) "
                "over three or more values; this study sweeps " + ", ".join(sweeps)
            ]
        )


def quantity_value(rec: dict[str, Any], name: str) -> float:
    """The scalar ``name`` of one run: one of its reported errors or values
    (``errors.NAME`` or ``NAME``), else a number of its record (``mean_neighbours``)."""
    errors = rec.get("errors") or {}
    key = name.removeprefix("errors.")
    v = errors.get(key, rec.get(name))
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return math.nan
    return float(v)


def spacing(path: str, raw: str) -> float:
    """The spacing h of a run from its swept resolution: the value itself for a spacing
    (``scene.dx``), its inverse for a count of particles per length (``scene.n``)."""
    from sphframe.study.plots import number

    v = number(raw)
    if not (math.isfinite(v) and v > 0):
        return math.nan
    return v if path.split(".")[-1] in ("dx", "spacing", "h") else 1.0 / v


def estimates(table: Any, quantity: str) -> dict[str, Richardson | str]:
    """One estimate per family of ``table`` (its runs that differ only in the resolution),
    or the reason there is none (a string: too few resolutions finished, or no run reports
    ``quantity``, naming what they report). ``ConfigError`` when the study sweeps no
    resolution (:func:`check_estimate`)."""
    check_estimate(quantity, table.resolution, table.sweeps)
    along = table.resolution
    assert along is not None, "check_estimate refuses a study without a resolution"
    ok = [r for r in table.records if r["outcome"] == "ok"]
    missing = ""
    if ok and not any(math.isfinite(quantity_value(r, quantity)) for r in ok):
        missing = (
            f"no run reports {quantity}; they report "
            + ", ".join(table.error_names())
            + " (or a number of the record such as mean_neighbours)"
        )
    others = [p for p in table.sweeps if p != along]
    fams: dict[str, list[dict[str, Any]]] = {}
    for r in table.records:
        key = ", ".join(r["settings"][p] for p in others) if others else table.scene
        fams.setdefault(key, []).append(r)
    out: dict[str, Richardson | str] = {}
    for key, runs in fams.items():
        good = [
            r
            for r in runs
            if r["outcome"] == "ok"
            and math.isfinite(quantity_value(r, quantity))
            and math.isfinite(spacing(along, r["settings"][along]))
        ]
        if missing:
            out[key] = missing
            continue
        if len({r["settings"][along] for r in good}) < 3:
            out[key] = (
                f"{len(good)} finished run(s) with {quantity}: an estimate needs three "
                "resolutions or more"
            )
            continue
        out[key] = richardson(
            [spacing(along, r["settings"][along]) for r in good],
            [quantity_value(r, quantity) for r in good],
            quantity=quantity,
            labels=[r["settings"][along] for r in good],
        )
    return out


def apply_to_errors(table: Any, quantity: str, found: dict[str, Richardson | str]) -> None:
    """Make each run's plotted error its distance from its family's extrapolated value,
    ``|f - f_ext|`` in the quantity's units (the work-precision diagram then shows the
    estimated error); runs of a family without an estimate get NaN (left out of the figures,
    with the reason). The table's ``error_name`` says so."""
    along = table.resolution
    others = [p for p in table.sweeps if p != along]
    for r in table.records:
        key = ", ".join(r["settings"][p] for p in others) if others else table.scene
        est = found.get(key)
        if isinstance(est, Richardson) and math.isfinite(est.extrapolated):
            r["error"] = abs(quantity_value(r, quantity) - est.extrapolated)
        else:
            r["error"] = math.nan
    table.error_name = f"|{quantity} - extrapolated|"
