"""The one config API of sphframe: what ``sphframe run``, ``sphframe tui`` and scripts share.

A config goes from what a user wrote to a validated model in four steps, all here:

1. **read** a target: a scene name (``{"scene": {"kind": NAME}}``) or a TOML file
   (:func:`read_target`, :func:`_read_toml`);
2. **edit** it with the override grammar ``PATH=VALUE`` (:func:`apply_overrides`,
   :func:`set_value`): VALUE is parsed as TOML (else taken as a string), a changed ``kind``
   starts that plugin from its own defaults, and an index into a list the user has not
   written (``equations.0.alpha``) starts from the scene's default list;
3. **fill in** the scene's defaults under what the user wrote (:func:`defaults_for`,
   :func:`_merge`): a section whose ``kind`` changed is replaced, not merged;
4. **validate** the whole model (:func:`validate_data`, :func:`load_config`); problems are
   ``path: message`` lines (:class:`~sphframe.config.models.ConfigError`), the same text everywhere.

The models themselves (one per scene, built from the registry) live in
:mod:`sphframe.config.models`;
the terminal UI edits a sparse dict with exactly these functions, so its config for a set of
edits is the one ``sphframe run SCENE --set ... --dump-config`` prints.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from sphframe import registry
from sphframe.config.gauges import check_gauges
from sphframe.config.models import OutputConfig, config_model
from sphframe.errors import ConfigError

__all__ = [
    "ConfigError",
    "read_target",
    "apply_overrides",
    "set_value",
    "defaults_for",
    "merged",
    "validate_data",
    "load_config",
    "resolve_config",
    "load_toml",
    "to_dict",
    "to_toml",
    "save_toml",
    "diff_toml",
    "check_scene",
]


# ---- filling in defaults, validating, writing -----------------------------------------------
def _merge(defaults: dict[str, Any], user: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(defaults)
    for key, value in user.items():
        base = out.get(key)
        if isinstance(value, dict) and isinstance(base, dict):
            if "kind" in value and value.get("kind") != base.get("kind"):
                out[key] = copy.deepcopy(value)  # another plugin: do not inherit parameters
            else:
                out[key] = _merge(base, value)
        else:
            out[key] = copy.deepcopy(value)
    return out


#: plugins known to come with a distribution of their own: the hint for one not installed
KNOWN_DISTRIBUTIONS = {
    "passive_scalar": "sphframe-scalar, the example package (pip install examples/sphframe-scalar)"
}


def _not_installed(kind: str, expected: str) -> str:
    """The message for a ``kind`` that no installed plugin of its section has (with the
    closest installed name when one is close: a misspelling)."""
    hint = KNOWN_DISTRIBUTIONS.get(kind)
    tail = f"; it comes with {hint}" if hint else ""
    names = re.findall(r"'([^']+)'", expected)
    close = difflib.get_close_matches(kind, names, n=1, cutoff=0.6)
    mean = f"; did you mean {close[0]!r}?" if close and not hint else ""
    return f"kind {kind!r} is not installed{tail}; the kinds there are: {expected}{mean}"


#: pydantic's error types of a numeric bound (ge, gt, le, lt)
_BOUNDS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}


def _format_errors(exc: ValidationError, data: Any) -> list[str]:
    lines = []
    for err in exc.errors():
        path, node = [], data
        for item in err["loc"]:
            # discriminated unions add the tag to the location: drop it when it is the kind
            if isinstance(node, dict) and node.get("kind") == item and item not in node:
                continue
            if isinstance(node, dict) and isinstance(item, str) and item.startswith("function-"):
                continue
            path.append(f"[{item}]" if isinstance(item, int) else str(item))
            if isinstance(node, dict):
                node = node.get(item)
            elif isinstance(node, list) and isinstance(item, int) and item < len(node):
                node = node[item]
            else:
                node = None
        where = ".".join(path).replace(".[", "[") or "(config)"
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        if err["type"] == "union_tag_invalid":
            msg = _not_installed(str(err["ctx"]["tag"]), str(err["ctx"]["expected_tags"]))
        elif err["type"] == "union_tag_not_found":
            msg = msg.replace("Input tag", "kind")
        value = err.get("input")
        if isinstance(value, float) and not math.isfinite(value) and err["type"] in _BOUNDS:
            # NaN fails every comparison: pydantic names whichever bound it tried first
            msg = f"{value!r} is not a finite number ({msg[0].lower()}{msg[1:]})"
        lines.append(f"{where}: {msg}")
    return lines


def defaults_for(scene: str, scene_params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The full default config (as a dict) of a scene."""
    scene_cls = registry.get("scenes", scene)
    try:
        sc = scene_cls(**(scene_params or {}))
    except ValidationError as exc:
        raise ConfigError(
            [f"scene.{line}" for line in _format_errors(exc, scene_params or {})]
        ) from None
    d = {"scene": sc.parameters(), **copy.deepcopy(sc.defaults())}
    d.setdefault("output", OutputConfig().model_dump())
    return d


def load_config(data: dict[str, Any] | BaseModel) -> BaseModel:
    """Validate a config dict (scene defaults filled in) into the scene's config model."""
    if isinstance(data, BaseModel):
        return data
    scene = data.get("scene") if isinstance(data, dict) else None
    if isinstance(scene, str):
        data = {**data, "scene": {"kind": scene}}
        scene = data["scene"]
    if not isinstance(scene, dict) or "kind" not in scene:
        raise ConfigError(
            [f"scene.kind: Field required (one of: {', '.join(registry.available('scenes'))})"]
        )
    kind = scene["kind"]
    if kind not in registry.available("scenes"):
        raise ConfigError(
            [
                f"scene.kind: unknown scene {kind!r}; available: "
                f"{', '.join(registry.available('scenes'))}"
            ]
        )
    scene_params = {k: v for k, v in scene.items()}
    defaults = defaults_for(kind, scene_params)
    merged = _merge(defaults, data)
    try:
        cfg = config_model(kind).model_validate(merged)
    except ValidationError as exc:
        raise ConfigError(_format_errors(exc, merged)) from None
    problems = check_gauges(getattr(cfg, "gauges", []), cfg.scene)  # type: ignore[attr-defined]  # run-time model
    if problems:
        raise ConfigError(problems)
    return cfg


def load_toml(path: str | Path) -> BaseModel:
    """Read and validate a TOML config file."""
    from sphframe.config.read import read_toml

    return load_config(read_toml(path))


def to_dict(cfg: BaseModel) -> dict[str, Any]:
    """A config as plain data (TOML-ready: no None values)."""
    data = cfg.model_dump(mode="json", by_alias=True)
    if data.get("gauges") == []:  # no gauges: the config reads as it did before there were any
        del data["gauges"]
    if "scene" in data:  # a scene may leave derived values out (dam_break's t_end from T_end)
        data["scene"] = cfg.scene.parameters()  # type: ignore[attr-defined]  # run-time model
    return _drop_none(data)


def _drop_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_drop_none(v) for v in obj]
    return obj


def to_toml(cfg: BaseModel) -> str:
    import tomli_w

    return tomli_w.dumps(to_dict(cfg))


def save_toml(cfg: BaseModel, path: str | Path) -> Path:
    """Write a config as TOML atomically (a temporary file renamed into place)."""
    path = Path(path)
    text = to_toml(cfg)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)  # a full disk leaves no half-written temporary file
        raise
    return path


def set_value(data: dict[str, Any], dotted: str, raw: str) -> None:
    """Apply one ``--set path=value`` override (value parsed as TOML, else taken as a string).

    A list index one past the end appends an item: with the dam break's five equations,
    ``equations.5.kind=passive_scalar`` adds a sixth."""
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    keys = dotted.split(".")
    node: Any = data
    for i, key in enumerate(keys[:-1]):
        if isinstance(node, list):
            if int(key) == len(node):  # one past the last item: append one (equations.5.kind)
                node.append({})
            node = node[int(key)]
            continue
        node = node.setdefault(key, {})
        if not isinstance(node, (dict, list)):
            raise ConfigError([f"{'.'.join(keys[: i + 1])}: is a value, cannot set {dotted}"])
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif last == "kind" and isinstance(node, dict) and node.get("kind") != value:
        node.clear()  # another plugin: start from its own defaults
        node["kind"] = value
    else:
        node[last] = value


# ---- reading a target and applying overrides (``sphframe run TARGET --set ...``) ------------
def _looks_like_file(target: str) -> bool:
    p = Path(target)
    return (
        p.suffix.lower() == ".toml"
        or "/" in target
        or "\\" in target
        or (p.is_file() and target not in registry.discover("scenes"))
    )


def _read_toml(path: Path) -> dict[str, Any]:
    from sphframe.config.read import read_toml

    return read_toml(path)


def check_scene(name: str, target: bool = False) -> None:
    """Raise ``ConfigError`` naming the problem when ``name`` is not a usable scene."""
    found = registry.discover("scenes")
    ok = registry.available("scenes")
    if name in ok:
        return
    if name in found:
        pi = found[name]
        why = pi.error or f"also claimed by {', '.join(pi.clash_with)}"
        raise ConfigError([f"scene: {name!r} ({pi.distribution}) cannot be used: {why}"])
    close = difflib.get_close_matches(name, list(found), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    tail = " (a TOML file needs the .toml suffix or a path)" if target else ""
    raise ConfigError(
        [f"scene: unknown scene {name!r}; {hint}available: {', '.join(ok) or 'none'}{tail}"]
    )


def _check_scene_params(scene: dict[str, Any]) -> None:
    """Validate the scene's own parameters first, so that their errors read ``scene.n: ...``
    (the scene's defaults depend on them)."""
    cls = registry.get("scenes", scene["kind"])
    try:
        cls.model_validate(scene)
    except ValidationError as exc:
        lines = _format_errors(exc, scene)
        raise ConfigError(
            [ln if ln.startswith("(config)") else f"scene.{ln}" for ln in lines]
        ) from None


def _prefill_lists(data: dict[str, Any], keys: list[str]) -> None:
    """An override that reaches into a list the user has not written (``equations.0.alpha``)
    starts from the scene's default list, so that index 0 means the default's first item."""
    node: Any = data
    defaults: Any = None
    path: list[str] = []
    for key in keys[:-1]:
        if isinstance(node, list):
            try:
                node = node[int(key)]
            except (ValueError, IndexError):
                return
            path.append(key)
            continue
        if not isinstance(node, dict):
            return
        if key not in node:
            if defaults is None:
                scene = data.get("scene")
                if not isinstance(scene, dict) or "kind" not in scene:
                    return
                check_scene(scene["kind"])
                try:
                    _check_scene_params(scene)
                    defaults = defaults_for(scene["kind"], {k: v for k, v in scene.items()})
                except ConfigError:  # reported by validation, with every other problem
                    defaults = defaults_for(scene["kind"])
            d: Any = defaults
            for k in [*path, key]:
                if isinstance(d, dict):
                    d = d.get(k)
                elif isinstance(d, list):
                    try:
                        d = d[int(k)]
                    except (ValueError, IndexError):
                        d = None
                else:
                    d = None
            if not isinstance(d, list):
                return
            node[key] = copy.deepcopy(d)
        node = node[key]
        path.append(key)


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``--set PATH=VALUE`` items to a (sparse) config dict, in place.

    Items that change a plugin's ``kind`` are applied first, so ``--set kernel.h_factor=1.5
    --set kernel.kind=quintic_spline`` keeps ``h_factor`` whatever the order on the line.
    """
    parsed = []
    for item in overrides:
        if "=" not in item:
            raise ConfigError([f"--set {item}: expected PATH=VALUE (e.g. --set scene.n=20)"])
        path, raw = item.split("=", 1)
        path, raw = path.strip(), raw.strip()
        keys = path.split(".")
        if not path or any(not k for k in keys):
            raise ConfigError([f"--set {item}: PATH must be dotted names, e.g. kernel.h_factor"])
        parsed.append((keys, path, raw))
    parsed.sort(key=lambda p: (p[0][-1] != "kind", len(p[0]) if p[0][-1] == "kind" else 0))
    for keys, path, raw in parsed:
        _prefill_lists(data, keys)
        try:
            set_value(data, path, raw)
        except ConfigError:
            raise
        except IndexError:
            raise ConfigError(
                [
                    f"{path}: no such list item (items are numbered from 0; the "
                    "index after the last appends one)"
                ]
            ) from None
        except (ValueError, TypeError, AttributeError, KeyError) as exc:
            raise ConfigError(
                [f"{path}: cannot set this path ({type(exc).__name__}: {exc})"]
            ) from None
        except RecursionError:
            raise ConfigError([f"{path}: the value is nested too deeply"]) from None
    return data


def resolve_config(target: str, overrides: Sequence[str] = (), out: str | None = None):
    """The validated config of ``sphframe run TARGET [--set ...] [--out DIR]``."""
    return resolve_data(read_target(target), overrides, out)


def resolve_data(data: dict[str, Any], overrides: Sequence[str] = (), out: str | None = None):
    """The validated config of a (sparse) config dict with ``--set`` overrides applied to it
    (in place); :func:`resolve_config` after it has read its target (``sphframe study`` calls
    it with a script's dict)."""
    apply_overrides(data, list(overrides))
    if out is not None:
        data.setdefault("output", {})
        if not isinstance(data["output"], dict):
            raise ConfigError(["output: must be a table"])
        data["output"]["folder"] = str(out)
    return validate_data(data)


def read_target(target: str) -> dict[str, Any]:
    """The sparse config dict of ``sphframe run TARGET``: a TOML file's contents or a scene."""
    if _looks_like_file(target):
        data = _read_toml(Path(target))
        if not isinstance(data.get("scene"), (dict, str)):
            raise ConfigError(
                [
                    f"{target}: scene: missing; a config needs a [scene] table with "
                    f"kind = one of {', '.join(registry.available('scenes'))}"
                ]
            )
        if isinstance(data["scene"], str):
            data["scene"] = {"kind": data["scene"]}
        if isinstance(data["scene"].get("kind"), str):
            check_scene(data["scene"]["kind"])
        return data
    check_scene(target, target=True)
    return {"scene": {"kind": target}}


def validate_data(data: dict[str, Any]) -> BaseModel:
    """Validate a sparse config dict (after overrides): the scene first, so that its errors
    read ``scene.n: ...``, then the whole model with the scene's defaults filled in.

    Every independent problem is reported at once: when the scene's own parameters are
    invalid, the other sections are still checked (over the defaults of the scene's default
    parameters) and their problems follow the scene's in one :class:`ConfigError`."""
    scene = data.get("scene")
    if isinstance(scene, dict) and isinstance(scene.get("kind"), str):
        check_scene(scene["kind"])  # --set scene.kind=... may have changed it
        try:
            _check_scene_params(scene)
        except ConfigError as exc:
            raise ConfigError([*exc.problems, *_section_problems(scene["kind"], data)]) from None
    return load_config(data)


def _section_problems(kind: str, data: dict[str, Any]) -> list[str]:
    """The problems of every section but the scene, over the defaults of the scene's default
    parameters (what can be checked while the scene's own are invalid). Only the sections'
    own fields: the checks of the whole composition wait for a valid scene, since they may
    depend on its parameters."""
    defaults = defaults_for(kind)
    rest = {k: v for k, v in data.items() if k != "scene"}
    candidate = {**_merge(defaults, rest), "scene": defaults["scene"]}
    try:
        config_model(kind).model_validate(candidate)
    except ValidationError as exc:
        return [
            ln
            for ln in _format_errors(exc, candidate)
            if not ln.startswith(("scene.", "scene:", "(config)"))
        ]
    return []


def merged(data: dict[str, Any]) -> dict[str, Any]:
    """The scene's defaults with ``data`` over them, validated or not (what a form shows).

    When the scene's own parameters are invalid, the defaults of its default parameters are
    used, so that every section still has values to show.
    """
    scene = data.get("scene")
    if not isinstance(scene, dict):
        scene = {}
    kind: Any = scene.get("kind")  # unchecked: defaults_for refuses what is not a scene's name
    try:
        defaults = defaults_for(kind, dict(scene))
    except (ConfigError, ValueError, TypeError):
        defaults = defaults_for(kind)
    return _merge(defaults, data)


def diff_toml(
    old: str, new: str, old_name: str = "scene defaults", new_name: str = "this config"
) -> str:
    """A unified diff of two TOML texts ('' when they are equal)."""
    lines = difflib.unified_diff(
        old.splitlines(), new.splitlines(), old_name, new_name, lineterm="", n=1
    )
    return "\n".join(lines)
