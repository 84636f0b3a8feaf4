"""The composed simulation config, built from the registry.

A config has one section per component a scene uses (``kernel``, ``neighbour_search``,
``equations``, ``boundaries``, ``integrator``, ``time_step``) plus ``scene`` and ``output``. Each
plugin section is a discriminated union (tag ``kind``) over the registered plugins of its group,
so a third-party plugin's parameters validate and appear in the JSON schema with no edit here.
Sections a scene does not use do not exist in its config ("leave out what a scene does not need").

Loading merges the scene's defaults under what the user wrote: a section whose ``kind`` the user
changed is replaced, not merged, so parameters of the default plugin do not leak into another.
"""

from __future__ import annotations

import copy
import functools
import tomllib
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, TypeAdapter, ValidationError
from pydantic import create_model, model_validator

from . import registry

SECTION_GROUPS = {
    "kernel": "kernels",
    "neighbour_search": "neighbour_search",
    "equations": "equations",
    "boundaries": "boundaries",
    "integrator": "integrators",
}
ALL_SECTIONS = (*SECTION_GROUPS, "time_step")


class ConfigError(ValueError):
    """A config that does not validate; ``problems`` holds one ``path: message`` line each."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid configuration:\n  " + "\n  ".join(problems))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class FixedTimeStep(_Strict):
    """A constant time step."""

    kind: Literal["fixed"] = "fixed"
    dt: float = Field(1e-4, gt=0, description="time step [s]")


class AdaptiveTimeStep(_Strict):
    r"""dt = min over the active stability limits, each written for the kernel support radius.

    Limits (support radius :math:`R = \kappa h`):
    acoustic :math:`C_a R / (c_0 + |v|_{max})`, viscous :math:`C_\nu R^2 / \nu`,
    force :math:`C_f \sqrt{R / |a|_{max}}`, diffusion :math:`C_D R^2 / D`.
    """

    kind: Literal["adaptive"] = "adaptive"
    cfl: float = Field(0.125, gt=0, le=1, description="acoustic coefficient C_a (of R = kappa h) [-]")
    # Morris et al. (1997): dt <= 0.125 h^2 / nu for the quintic spline, whose support is 3h;
    # written for R = 3h that is 0.125 / 9 = 0.0139, safe for every first-party kernel
    viscous: float = Field(0.0139, gt=0, le=1, description="viscous coefficient C_nu [-]")
    force: float = Field(0.125, gt=0, le=1, description="force coefficient C_f [-]")
    diffusion: float = Field(0.03, gt=0, le=1, description="diffusion coefficient C_D [-]")
    criteria: dict[str, Annotated[float, Field(gt=0, le=10)]] = Field(
        default_factory=dict, description="coefficients of further criteria by name (those "
        "that other equations declare in their dt_criteria), overriding their defaults [-]")
    dt_max: float = Field(1.0, gt=0, description="upper bound on dt [s]")

    #: the named criteria whose coefficients are fields of this model
    FIELD_OF_CRITERION: ClassVar[dict[str, str]] = {
        "acoustic": "cfl", "viscous": "viscous", "force": "force", "diffusion": "diffusion"}

    def coefficient(self, criterion: str, default: float) -> float:
        """The configured coefficient of a named criterion (else ``default``)."""
        if criterion in self.criteria:
            return self.criteria[criterion]
        name = self.FIELD_OF_CRITERION.get(criterion)
        return float(getattr(self, name)) if name else default


TimeStep = Annotated[Union[FixedTimeStep, AdaptiveTimeStep], Field(discriminator="kind")]


class OutputConfig(_Strict):
    """Where and what a run writes."""

    folder: str = Field("runs/{scene}-{time}", description="output folder; {scene} and {time} expand")
    snapshots: int = Field(10, ge=0, le=100000, description="number of snapshots written over the run")
    vtk: bool = Field(True, description="also write VTK (.vtu) files that ParaView opens")
    plots: bool = Field(True, description="write PNG figures of the final state and the reference")


def plugin_union(group: str) -> Any:
    """Discriminated union over the usable plugins of ``group``."""
    classes = [registry.get(group, n) for n in registry.available(group)]
    if not classes:
        raise ConfigError([f"{group}: no plugins installed"])
    if len(classes) == 1:
        return classes[0]
    return Annotated[Union[tuple(classes)], Field(discriminator="kind")]


def clear_cache() -> None:
    config_model.cache_clear()
    _union_adapter.cache_clear()


@functools.lru_cache(maxsize=None)
def config_model(scene: str) -> type[BaseModel]:
    """The config model of one scene: only the sections it uses."""
    scene_cls = registry.get("scenes", scene)
    fields: dict[str, Any] = {"scene": (scene_cls, Field(description=scene_cls.summary()))}
    for section in scene_cls.sections:
        if section == "time_step":
            fields[section] = (TimeStep, Field(description="time-step policy"))
        elif section in ("equations", "boundaries"):
            fields[section] = (list[plugin_union(SECTION_GROUPS[section])], Field(default_factory=list))
        elif section in SECTION_GROUPS:
            fields[section] = (plugin_union(SECTION_GROUPS[section]), ...)
        else:
            raise ConfigError([f"scene {scene!r} declares unknown section {section!r}"])
    fields["output"] = (OutputConfig, Field(default_factory=OutputConfig))

    def _check(self):
        kernel = getattr(self, "kernel", None)
        if kernel is not None:
            kernel.check_dimension(self.scene.dim)
        self.scene.validate_composition(self)
        return self

    model = create_model(
        f"{scene_cls.__name__}Config",
        __config__=ConfigDict(extra="forbid", validate_assignment=False),
        __validators__={"_check": model_validator(mode="after")(_check)},
        **fields,
    )
    model.__doc__ = f"Configuration of the {scene!r} scene."
    return model


@functools.lru_cache(maxsize=None)
def _union_adapter() -> TypeAdapter:
    scenes = registry.available("scenes")
    members = tuple(Annotated[config_model(s), Tag(s)] for s in scenes)

    def scene_kind(v: Any) -> str | None:
        sc = v.get("scene") if isinstance(v, dict) else getattr(v, "scene", None)
        return sc.get("kind") if isinstance(sc, dict) else getattr(sc, "kind", None)

    return TypeAdapter(Annotated[Union[members], Discriminator(scene_kind)])


def json_schema(scene: str | None = None) -> dict[str, Any]:
    """JSON schema of one scene's config, or of the union over all scenes."""
    if scene is not None:
        return config_model(scene).model_json_schema()
    return _union_adapter().json_schema()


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
            msg = msg[len("Value error, "):]
        if err["type"] == "union_tag_invalid" or err["type"] == "union_tag_not_found":
            msg = msg.replace("Input tag", "kind")
        lines.append(f"{where}: {msg}")
    return lines


def defaults_for(scene: str, scene_params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The full default config (as a dict) of a scene."""
    scene_cls = registry.get("scenes", scene)
    try:
        sc = scene_cls(**(scene_params or {}))
    except ValidationError as exc:
        raise ConfigError([f"scene.{line}" for line in _format_errors(exc, scene_params or {})]) from None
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
        raise ConfigError(["scene.kind: Field required (one of: "
                           f"{', '.join(registry.available('scenes'))})"])
    kind = scene["kind"]
    if kind not in registry.available("scenes"):
        raise ConfigError([f"scene.kind: unknown scene {kind!r}; available: "
                           f"{', '.join(registry.available('scenes'))}"])
    scene_params = {k: v for k, v in scene.items()}
    defaults = defaults_for(kind, scene_params)
    merged = _merge(defaults, data)
    try:
        return config_model(kind).model_validate(merged)
    except ValidationError as exc:
        raise ConfigError(_format_errors(exc, merged)) from None


def load_toml(path: str | Path) -> BaseModel:
    """Read and validate a TOML config file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError([f"{path}: no such file"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{path}: not valid TOML ({exc})"]) from None
    return load_config(data)


def to_dict(cfg: BaseModel) -> dict[str, Any]:
    """A config as plain data (TOML-ready: no None values)."""
    data = cfg.model_dump(mode="json", by_alias=True)
    if "scene" in data:  # a scene may leave derived values out (dam_break's t_end from T_end)
        data["scene"] = cfg.scene.parameters()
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
    tmp.write_text(text)
    tmp.replace(path)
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
            raise ConfigError([f"{'.'.join(keys[:i + 1])}: is a value, cannot set {dotted}"])
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif last == "kind" and isinstance(node, dict) and node.get("kind") != value:
        node.clear()  # another plugin: start from its own defaults
        node["kind"] = value
    else:
        node[last] = value
