r"""Experimental data for the collapse of a water column over a dry bed (the dam break).

A column of width :math:`a` and height :math:`n^2 a` (:math:`n^2 = 2`) collapses from rest at
the back wall of a tank. Two sets of measurements are packaged with sphframe (in ``data/``):

* ``dam_break_front.csv`` — the surge-front position :math:`Z = z/a` (:math:`z` measured from
  the back wall) against :math:`T = t\sqrt{2g/a}`, in three datasets:

  - ``mm_a2.25in``: Martin, J.C. & Moyce, W.J. (1952), "An experimental study of the collapse
    of liquid columns on a rigid horizontal plane", Phil. Trans. R. Soc. A 244, 312-324,
    a = 2.25 in (digitised from their Fig. 3) — the one to validate against;
  - ``mm_a1.125in``: the same experiment with a = 1.125 in (shows a scale effect);
  - ``ko1996``: Koshizuka, S. & Oka, Y. (1996), Nucl. Sci. Eng. 123, 421-434 (column L wide
    and 2L high, Z = z/L).

* ``dam_break_column_height.csv`` — the residual height of the column at the back wall,
  :math:`H^* = \eta/(n^2 a)` against :math:`\tau = t\sqrt{g/a}` (Martin & Moyce 1952,
  :math:`n^2 = 2`, a = 2.25 in). Note the different time scale: :math:`T = \sqrt2\,\tau`.

Ritter's (1892) shallow-water solution for an instantaneous dam break over a dry bed moves its
front at :math:`2\sqrt{g h_0}` (:math:`h_0 = n^2 a`), i.e. :math:`Z = 1 + 2T` in these units: an
upper bound that every real front (which starts from rest and feels friction) stays below.
"""

from __future__ import annotations

import csv
import functools
from importlib import resources

import numpy as np

__all__ = [
    "FRONT_DATASETS",
    "DEFAULT_DATASET",
    "front",
    "column_height",
    "ritter_front",
    "header",
    "relative_rms",
]

#: the datasets in ``dam_break_front.csv``
FRONT_DATASETS = ("mm_a2.25in", "mm_a1.125in", "ko1996")
#: the dataset a simulation is validated against
DEFAULT_DATASET = "mm_a2.25in"


def _lines(name: str) -> list[str]:
    return resources.files("sphframe.reference").joinpath("data", name).read_text().splitlines()


def header(name: str = "dam_break_front.csv") -> list[str]:
    """The comment lines (``# ...``) at the top of a data file, without the ``#``."""
    return [ln[1:].strip() for ln in _lines(name) if ln.startswith("#")]


@functools.cache
def _table(name: str) -> tuple[tuple[str, ...], tuple[tuple[str, ...], ...]]:
    rows = list(csv.reader(ln for ln in _lines(name) if ln.strip() and not ln.startswith("#")))
    return tuple(rows[0]), tuple(tuple(r) for r in rows[1:])


def front(dataset: str = DEFAULT_DATASET) -> tuple[np.ndarray, np.ndarray]:
    """Surge-front data ``(T, Z)``: :math:`T = t\\sqrt{2g/a}`, :math:`Z = z/a`, sorted by T."""
    names, rows = _table("dam_break_front.csv")
    if dataset not in FRONT_DATASETS:
        raise ValueError(
            f"unknown dam-break dataset {dataset!r}; available: {', '.join(FRONT_DATASETS)}"
        )
    i_set, i_t, i_z = names.index("dataset"), names.index("T"), names.index("Z")
    sel = [(float(r[i_t]), float(r[i_z])) for r in rows if r[i_set] == dataset]
    arr = np.array(sorted(sel))
    return arr[:, 0].copy(), arr[:, 1].copy()


def column_height() -> tuple[np.ndarray, np.ndarray]:
    """Residual column height ``(tau, Hstar)``: :math:`\\tau = t\\sqrt{g/a}`,
    :math:`H^* = \\eta/(2a)` (Martin & Moyce 1952, a = 2.25 in)."""
    names, rows = _table("dam_break_column_height.csv")
    i_t, i_h = names.index("tau"), names.index("Hstar")
    arr = np.array(sorted((float(r[i_t]), float(r[i_h])) for r in rows))
    return arr[:, 0].copy(), arr[:, 1].copy()


def ritter_front(T) -> np.ndarray:
    """Ritter's (1892) dry-bed front in the same units, :math:`Z = 1 + 2T` (an upper bound)."""
    return 1.0 + 2.0 * np.asarray(T, dtype=float)


def relative_rms(T_sim, Z_sim, T_ref, Z_ref, T_max: float | None = None) -> tuple[float, int]:
    """Relative RMS of a simulated curve against reference points,
    :math:`\\sqrt{\\mathrm{mean}_k ((Z(T_k) - Z_k)/Z_k)^2}` over the points with
    :math:`T_k \\le` ``T_max`` (default: the simulated range), the simulated curve linearly
    interpolated at :math:`T_k`. Returns ``(rms, number of points used)``; NaN if none."""
    T_sim = np.asarray(T_sim, dtype=float)
    Z_sim = np.asarray(Z_sim, dtype=float)
    T_ref = np.asarray(T_ref, dtype=float)
    Z_ref = np.asarray(Z_ref, dtype=float)
    if T_sim.size == 0:
        return float("nan"), 0
    top = T_sim.max() if T_max is None else min(T_max, T_sim.max())
    use = (T_ref <= top * (1 + 1e-12)) & (T_ref >= T_sim.min())
    if not use.any():
        return float("nan"), 0
    z = np.interp(T_ref[use], T_sim, Z_sim)
    e = (z - Z_ref[use]) / Z_ref[use]
    return float(np.sqrt(np.mean(e * e))), int(use.sum())
