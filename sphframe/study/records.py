"""The table of a study: one record per run, written as CSV, JSON and a rich table.

A record holds the run's swept settings (one column per swept path, the value as written),
its outcome (``ok``, ``refused``, ``unstable``, ``error``) and reason, the chosen error
(``error``, named by ``error_name``) and every error the scene reported (``errors.NAME``), the
wall time without compilation (``wall_s``: the minimum over the repeats; ``wall_all_s`` each of
them), the worker's CPU time over the same steps (``cpu_s``, ``cpu_all_s``), the deterministic
work counts (``pair_interactions``: listed pairs of each pair loop summed over its calls;
``particle_updates``: free particles advanced summed over the steps; ``rate_evaluations``;
``neighbour_builds``), the warm-up's start-up time (``startup_s``: setup, numba compilation or
cache loading, first step), the run's whole time in its worker (``elapsed_s``: warm-up, repeats
and error evaluation), steps, particles, particle-steps per second, mean neighbours per
particle, the time-step range and the share of steps each dt limit was active, and whether it
came from the cache.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: the measured figures, in column order (after the settings, outcome and errors)
FIGURES = (
    "wall_s",
    "cpu_s",
    "pair_interactions",
    "particle_updates",
    "startup_s",
    "steps",
    "t",
    "particles",
    "free_particles",
    "particle_steps_per_s",
    "mean_neighbours",
    "dt_min",
    "dt_max",
    "dt_limits",
    "rate_evaluations",
    "neighbour_builds",
    "numba_threads",
    "elapsed_s",
    "cached",
    "key",
)


#: the cost axes of a study (``--cost``): record key, axis label, short name
COSTS: dict[str, tuple[str, str, str]] = {
    "cpu": ("cpu_s", "CPU time [s] of the worker (one numba thread), compilation excluded", "CPU"),
    "wall": ("wall_s", "wall time [s] (stepping, compilation excluded)", "wall"),
    "pairs": ("pair_interactions", "pair interactions evaluated", "pairs"),
}
#: the default cost: the worker's CPU time, which other load on the machine barely moves
DEFAULT_COST = "cpu"


def check_cost(cost: str) -> str:
    """``cost`` if it is one of :data:`COSTS`; ``ConfigError`` naming the choices if not."""
    if cost not in COSTS:
        from sphframe.errors import ConfigError

        raise ConfigError([f"--cost {cost}: not a cost axis; choose one of {', '.join(COSTS)}"])
    return cost


def cost_of(rec: dict[str, Any], cost: str = DEFAULT_COST) -> float:
    """The run's cost on the ``cost`` axis (NaN when it has none: a failed run)."""
    v = rec.get(COSTS[cost][0])
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


@dataclass
class StudyTable:
    """The records of a study and what it was run on."""

    scene: str
    sweeps: list[str]  # swept paths, in order
    records: list[dict[str, Any]]
    error_name: str | None
    resolution: str | None = None  # the swept path plotted as resolution (or None)
    dt_path: str | None = None  # the swept time-step path (or None)
    meta: dict[str, Any] = field(default_factory=dict)  # base config, versions, command
    cost: str = DEFAULT_COST  # the cost axis of the figures and the picks (COSTS)
    #: the quantity estimated by Richardson extrapolation (``--estimate``), and per family
    #: its :class:`~sphframe.study.richardson.Richardson` or why there is none
    estimate_name: str | None = None
    estimates: dict[str, Any] = field(default_factory=dict)

    def cost_of(self, rec: dict[str, Any]) -> float:
        return cost_of(rec, self.cost)

    # ---- access ---------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.records)

    def __getitem__(self, i: int) -> dict[str, Any]:
        return self.records[i]

    @property
    def ok(self) -> list[dict[str, Any]]:
        return [r for r in self.records if r["outcome"] == "ok"]

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.records if r["outcome"] != "ok"]

    def error_names(self) -> list[str]:
        names: dict[str, None] = {}
        for r in self.records:
            names.update(dict.fromkeys(r.get("errors", {})))
        return list(names)

    def label(self, rec: dict[str, Any], paths: list[str] | None = None) -> str:
        paths = self.sweeps if paths is None else paths
        return ", ".join(f"{_short(p)}={rec['settings'][p]}" for p in paths)

    # ---- flat rows --------------------------------------------------------------------------
    def columns(self) -> list[str]:
        return [
            "run",
            *self.sweeps,
            "outcome",
            "reason",
            "error_name",
            "error",
            *FIGURES,
            *(f"errors.{n}" for n in self.error_names()),
        ]

    def rows(self) -> list[dict[str, Any]]:
        """One flat dict per run (the CSV's rows, ``to_pandas``'s frame)."""
        out = []
        for r in self.records:
            row = {
                "run": r["run"],
                **{p: r["settings"][p] for p in self.sweeps},
                "outcome": r["outcome"],
                "reason": r.get("reason", ""),
                "error_name": self.error_name,
                "error": r.get("error", math.nan),
            }
            for k in FIGURES:
                row[k] = r.get(k)
            row["dt_limits"] = _limits_text(r.get("dt_limits"))
            for n, v in r.get("errors", {}).items():
                row[f"errors.{n}"] = v
            out.append(row)
        return out

    def to_pandas(self):
        """The rows as a ``pandas.DataFrame`` (pandas is not a dependency of sphframe)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "StudyTable.to_pandas() needs pandas (pip install pandas); "
                "StudyTable.rows() gives the same rows as dicts"
            ) from None
        return pd.DataFrame(self.rows(), columns=self.columns())

    # ---- files ----------------------------------------------------------------------------
    def csv_text(self) -> str:
        buf = io.StringIO()
        w = csv.DictWriter(
            buf, fieldnames=self.columns(), extrasaction="ignore", lineterminator="\n"
        )
        w.writeheader()
        for row in self.rows():
            w.writerow({k: _csv_cell(v) for k, v in row.items()})
        return buf.getvalue()

    def json_data(self) -> dict[str, Any]:
        from sphframe.io.manifest import jsonable

        return jsonable(
            {
                "scene": self.scene,
                "sweeps": self.sweeps,
                "error_name": self.error_name,
                "resolution": self.resolution,
                "dt_path": self.dt_path,
                "cost": self.cost,
                **(
                    {
                        "estimate": {
                            "quantity": self.estimate_name,
                            "families": {
                                k: v if isinstance(v, str) else v.as_dict()
                                for k, v in self.estimates.items()
                            },
                        }
                    }
                    if self.estimate_name
                    else {}
                ),
                **self.meta,
                "runs": self.records,
            }
        )

    def write(self, folder: str | Path) -> list[Path]:
        """``study.csv`` and ``study.json`` in ``folder``, each written aside and renamed."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        out = []
        for name, text in (
            ("study.csv", self.csv_text()),
            ("study.json", json.dumps(self.json_data(), indent=1)),
        ):
            dest = folder / name
            tmp = dest.with_name(f".{name}.tmp")
            tmp.write_text(text)
            tmp.replace(dest)
            out.append(dest)
        return out

    def estimate_table(self):
        """The Richardson estimates as a rich table (one row per family), or None."""
        if not self.estimate_name:
            return None
        from rich.markup import escape
        from rich.table import Table

        q = escape(self.estimate_name)
        t = Table(
            title=f"Richardson estimate of {q} (finest three resolutions; GCI with Fs = 1.25)",
            title_justify="left",
            header_style="bold",
        )
        for c in ("family", "resolutions", "values", "order p", "extrapolated",
                  "est. error (finest)", "GCI (finest)", "convergence"):  # fmt: skip
            t.add_column(c, justify="left" if c in ("family", "convergence") else "right")
        for fam, est in self.estimates.items():
            if isinstance(est, str):
                t.add_row(escape(fam), "", "", "", "", "", "", escape(est), style="yellow")
                continue
            orders = ", ".join(_g(o) for o in est.orders)
            t.add_row(
                escape(fam),
                escape(", ".join(est.labels)),
                escape(", ".join(f"{v:.4g}" for v in est.values)),
                _g(est.order) + (f" ({orders})" if len(est.orders) > 1 else ""),
                f"{est.extrapolated:.6g}" if _finite(est.extrapolated) else "-",
                _e(est.error),
                f"{100 * est.gci:.3g} %" if _finite(est.gci) else "-",
                escape(est.convergence + (f": {est.note}" if est.note else "")),
                style=None if est.asymptotic else "yellow",
            )
        return t

    def rich_table(self, title: str | None = None):
        from rich.markup import escape
        from rich.table import Table

        t = Table(
            title=title or f"sphframe study {self.scene}", title_justify="left", header_style="bold"
        )
        t.add_column("#", justify="right")
        for p in self.sweeps:
            t.add_column(escape(_short(p)))
        t.add_column(escape(self.error_name or "error"), justify="right")
        for c in (
            "wall",
            "CPU",
            "pairs",
            "startup",
            "steps",
            "particles",
            "pt-steps/s",
            "nbrs",
            "dt limit",
        ):
            t.add_column(c, justify="right" if c != "dt limit" else "left")
        t.add_column("outcome")
        for r in self.records:
            style = None if r["outcome"] == "ok" else "red"
            why = r["outcome"] + (" (cached)" if r.get("cached") else "")
            if r["outcome"] != "ok":
                why = f"{r['outcome']}: {_clip(r.get('reason', ''), 60)}"
            t.add_row(
                str(r["run"]),
                *(escape(r["settings"][p]) for p in self.sweeps),
                _e(r.get("error")),
                _s(r.get("wall_s")),
                _s(r.get("cpu_s")),
                _g(r.get("pair_interactions")),
                _s(r.get("startup_s")),
                _i(r.get("steps")),
                _i(r.get("particles")),
                _g(r.get("particle_steps_per_s")),
                _g(r.get("mean_neighbours"), 3),
                escape(_limits_text(r.get("dt_limits"), 2)),
                escape(why),
                style=style,
            )
        return t


# ---- formatting -----------------------------------------------------------------------------
def _short(path: str) -> str:
    return path.removeprefix("scene.")


def _limits_text(limits: Any, top: int | None = None) -> str:
    if not isinstance(limits, dict) or not limits:
        return ""
    items = sorted(limits.items(), key=lambda kv: -kv[1])
    parts = [f"{k} {100 * v:.0f}%" for k, v in items[:top]]
    return "; ".join(parts) + ("; ..." if top is not None and len(items) > top else "")


def _csv_cell(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return ""
    if v is None:
        return ""
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return v


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _e(v: Any) -> str:
    return f"{v:.3e}" if _finite(v) else "-"


def _s(v: Any) -> str:
    if not _finite(v):
        return "-"
    return f"{v:.3f} s" if v >= 0.01 else f"{v * 1e3:.3g} ms"


def _i(v: Any) -> str:
    return f"{int(v):,}" if _finite(v) else "-"


def _g(v: Any, digits: int = 3) -> str:
    return f"{v:.{digits}g}" if _finite(v) else "-"


def _clip(s: str, n: int) -> str:
    s = " ".join(str(s).split())
    return s if len(s) <= n else s[: n - 1] + "…"
