"""The grid of a study: sweeps parsed, combined and validated before any run.

A sweep is one config path and the values it takes, written as ``--set`` takes them
(``scene.n=10,20,40``, ``kernel.kind=cubic_spline,quintic_spline``). The grid is their
Cartesian product, or with ``zip`` the sweeps paired item by item. Each point's config is the
base config with the base overrides and the point's overrides applied by the same code as
``sphframe run --set`` (:func:`sphframe.config.pipeline.resolve_config` / ``resolve_data``), so a
path means the same thing in both commands.

Before anything runs, every point is validated. A sweep value that fails in *every* point it
appears in is the user's error and refuses the study (``ConfigError``: exit 2, naming the sweep);
a value that fails only with some values of another sweep leaves those points out of the study as
``refused`` rows, with the reason, which the figures list.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from sphframe.errors import ConfigError

#: a study larger than this is refused unless ``max_runs`` is raised
DEFAULT_MAX_RUNS = 1000


@dataclass(frozen=True)
class Sweep:
    """One swept path and its values (raw text, parsed as TOML like ``--set`` values)."""

    path: str
    values: tuple[str, ...]

    @property
    def text(self) -> str:
        return f"--sweep {self.path}={','.join(self.values)}"

    @classmethod
    def parse(cls, item: str) -> Sweep:
        """``PATH=V1,V2,...``; commas inside brackets, braces or quotes do not split."""
        if "=" not in item:
            raise ConfigError(
                [f"--sweep {item}: expected PATH=V1,V2,... (e.g. --sweep scene.n=10,20,40)"]
            )
        path, raw = (s.strip() for s in item.split("=", 1))
        return cls.make(path, split_values(raw), text=f"--sweep {item}")

    @classmethod
    def make(cls, path: str, values: Iterable[Any], text: str | None = None) -> Sweep:
        vals = tuple(v if isinstance(v, str) else toml_value(v) for v in values)
        vals = tuple(v.strip() for v in vals)
        where = text or f"--sweep {path}={','.join(vals)}"
        keys = path.split(".")
        if not path or any(not k for k in keys):
            raise ConfigError([f"{where}: PATH must be dotted names, e.g. kernel.h_factor"])
        if not vals or any(v == "" for v in vals):
            raise ConfigError(
                [
                    f"{where}: empty sweep (give one or more values, separated by commas)"
                    if not vals or all(v == "" for v in vals)
                    else f"{where}: an empty value (two commas in a row?)"
                ]
            )
        dup = sorted({v for v in vals if vals.count(v) > 1})
        if dup:
            raise ConfigError([f"{where}: value {dup[0]} given twice"])
        return cls(path, vals)


def split_values(raw: str) -> list[str]:
    """Split ``a,b,[1,2],{k = 1, j = 2},"x,y"`` at the commas outside brackets and quotes."""
    out: list[str] = []
    cur: list[str] = []
    depth, quote = 0, ""
    for ch in raw:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur))
    return [] if len(out) == 1 and not out[0].strip() else out


def toml_value(v: Any) -> str:
    """A Python value as the TOML text ``--set`` parses back to it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if v != v else ("inf" if v > 0 else "-inf")
        return repr(v)
    if isinstance(v, str):
        return v
    if isinstance(v, Mapping):
        return (
            "{"
            + ", ".join(
                f"{k} = {toml_value(x) if not isinstance(x, str) else _q(x)}" for k, x in v.items()
            )
            + "}"
        )
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) if not isinstance(x, str) else _q(x) for x in v) + "]"
    raise ConfigError([f"sweep value {v!r}: cannot be written as a config value"])


def _q(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def as_sweeps(sweeps: Any) -> list[Sweep]:
    """Sweeps from ``["scene.n=10,20"]``, ``{"scene.n": [10, 20]}`` or ``Sweep`` objects."""
    if isinstance(sweeps, Mapping):
        sweeps = [
            Sweep.make(p, v if isinstance(v, (list, tuple)) else [v]) for p, v in sweeps.items()
        ]
    out = [s if isinstance(s, Sweep) else Sweep.parse(s) for s in sweeps]
    if not out:
        raise ConfigError(["--sweep: a study needs at least one sweep (--sweep PATH=V1,V2)"])
    seen: dict[str, Sweep] = {}
    for s in out:
        if s.path in seen:
            raise ConfigError([f"{s.text}: path {s.path} is already swept by {seen[s.path].text}"])
        seen[s.path] = s
    return out


@dataclass
class Point:
    """One run of the grid: its settings (path -> raw value) and validated config."""

    index: int
    settings: dict[str, str]
    config: Any = None  # the validated config model, None when refused
    refused: str | None = None  # why this combination cannot run


@dataclass
class Plan:
    base: Any  # the validated base config (base overrides applied, no sweep)
    sweeps: list[Sweep]
    points: list[Point]
    zipped: bool = False
    base_overrides: list[str] = field(default_factory=list)


def resolver(base: Any, base_overrides: Sequence[str] = ()):
    """A function ``overrides -> validated config`` for a base given as a scene name, a TOML
    path, a (sparse) config dict or a validated config model."""
    from pydantic import BaseModel

    from sphframe.config.pipeline import resolve_config, resolve_data, to_dict

    sets = list(base_overrides)
    if isinstance(base, str):
        return lambda over: resolve_config(base, [*sets, *over])
    if isinstance(base, BaseModel):
        data = to_dict(base)
    elif isinstance(base, Mapping):
        data = dict(base)
    else:
        raise ConfigError(
            [
                f"study base: expected a scene name, a TOML path, a config dict or a "
                f"config model, not {type(base).__name__}"
            ]
        )
    return lambda over: resolve_data(copy.deepcopy(data), [*sets, *over])


def combinations(sweeps: list[Sweep], zipped: bool) -> list[dict[str, str]]:
    if zipped:
        lengths = {len(s.values) for s in sweeps}
        if len(lengths) > 1:
            raise ConfigError(
                [
                    "--zip: the sweeps must have as many values each; "
                    + "; ".join(f"{s.text} has {len(s.values)}" for s in sweeps)
                ]
            )
        return [
            dict(zip([s.path for s in sweeps], vals, strict=True))
            for vals in zip(*[s.values for s in sweeps], strict=True)
        ]
    return [
        dict(zip([s.path for s in sweeps], vals, strict=True))
        for vals in itertools.product(*[s.values for s in sweeps])
    ]


def grid_size(sweeps: list[Sweep], zipped: bool) -> int:
    return len(sweeps[0].values) if zipped else math.prod(len(s.values) for s in sweeps)


def plan(
    base: Any,
    sweeps: Any,
    zipped: bool = False,
    base_overrides: Sequence[str] = (),
    max_runs: int | None = None,
) -> Plan:
    """Validate the base, the sweeps and every point; raise ``ConfigError`` on the user's error."""
    sweeps = as_sweeps(sweeps)
    limit = DEFAULT_MAX_RUNS if max_runs is None else max_runs
    if limit < 1:
        raise ConfigError([f"--max-runs {limit}: must be at least 1"])
    size = (
        grid_size(sweeps, zipped) if not zipped or len({len(s.values) for s in sweeps}) == 1 else 0
    )
    if size > limit:
        shape = " x ".join(str(len(s.values)) for s in sweeps)
        raise ConfigError(
            [
                f"{' '.join(s.text for s in sweeps)}: the grid has {size:,} runs "
                f"({shape}), over the limit of {limit:,}; pass --max-runs {size} to "
                f"run it anyway"
            ]
        )
    resolve = resolver(base, base_overrides)
    base_cfg = resolve([])  # a bad base config is refused as it is, with no sweep named
    points = []
    for i, settings in enumerate(combinations(sweeps, zipped)):
        over = [f"{p}={v}" for p, v in settings.items()]
        try:
            points.append(Point(i, settings, config=resolve(over)))
        except ConfigError as exc:
            points.append(Point(i, settings, refused="; ".join(exc.problems)))
    _refuse_bad_values(sweeps, points)
    return Plan(base_cfg, sweeps, points, zipped, list(base_overrides))


def _refuse_bad_values(sweeps: list[Sweep], points: list[Point]) -> None:
    """A value that fails wherever it appears is the user's error; name its sweep."""
    bad: list[tuple[Sweep, str, str]] = []
    for s in sweeps:
        for v in s.values:
            mine = [p for p in points if p.settings[s.path] == v]
            if mine and all(p.refused for p in mine):
                why = [p.refused for p in mine if p.refused]  # all of them
                bad.append((s, v, next((w for w in why if _mentions(w, s.path)), why[0])))
    if not bad:
        return
    # when every point fails, each sweep's values "always fail": keep the sweeps whose path
    # the problem names (an unknown path, a bad value), else report them all
    named = [(s, v, why) for s, v, why in bad if _mentions(why, s.path)]
    lines = []
    for s in sweeps:
        failed = [(v, why) for t, v, why in (named or bad) if t is s]
        if len(failed) == len(s.values) > 1 and len({why for _, why in failed}) == 1:
            lines.append(f"{s.text}: every value: {failed[0][1]}")  # e.g. an unknown path
        else:
            lines += [f"{s.text}: value {v}: {why}" for v, why in failed]
    raise ConfigError(lines)


def _mentions(problem: str, path: str) -> bool:
    keys = path.split(".")
    for line in problem.split("; "):
        where = line.split(":", 1)[0].replace("[", ".").replace("]", "")
        parts = [k for k in where.split(".") if k]
        # the problem is at the path, below it, or at its parent (an unknown key is reported
        # at the section that does not allow it)
        if parts[: len(keys)] == keys or (parts and keys[: len(parts)] == parts):
            return True
    return False
