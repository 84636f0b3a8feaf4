"""The composed simulation config, built from the registry.

A config has one section per component a scene uses (``kernel``, ``neighbour_search``,
``equations``, ``boundaries``, ``integrator``, ``time_step``) plus ``scene`` and ``output``
(and, for a scene with a fluid, ``gauges``: :mod:`sphframe.config.gauges`). Each plugin
section is a discriminated union (tag ``kind``) over the registered plugins of its group, so a
third-party plugin's parameters validate and appear in the JSON schema with no edit here.
Sections a scene does not use do not exist in its config ("leave out what a scene does not need").

Reading, overriding, filling in defaults and validating a config (what the CLI, the TUI and
studies share) live in :mod:`sphframe.config.pipeline`.
"""

from __future__ import annotations

import functools
import math
import re
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    TypeAdapter,
    create_model,
    field_validator,
    model_validator,
)

from sphframe import registry
from sphframe.config.gauges import Gauge
from sphframe.errors import ConfigError

#: config section -> plugin group (from the interfaces, through the registry)
SECTION_GROUPS = registry.SECTION_GROUPS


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
    cfl: float = Field(
        0.125, gt=0, le=1, description="acoustic coefficient C_a (of R = kappa h) [-]"
    )
    # Morris et al. (1997): dt <= 0.125 h^2 / nu for the quintic spline, whose support is 3h;
    # written for R = 3h that is 0.125 / 9 = 0.0139, safe for every first-party kernel
    viscous: float = Field(0.0139, gt=0, le=1, description="viscous coefficient C_nu [-]")
    force: float = Field(0.125, gt=0, le=1, description="force coefficient C_f [-]")
    diffusion: float = Field(0.03, gt=0, le=1, description="diffusion coefficient C_D [-]")
    criteria: dict[str, Annotated[float, Field(gt=0, le=10)]] = Field(
        default_factory=dict,
        description="coefficients of further criteria by name (those "
        "that other equations declare in their dt_criteria), overriding their defaults [-]",
    )
    dt_max: float = Field(1.0, gt=0, description="upper bound on dt [s]")

    #: the named criteria whose coefficients are fields of this model
    FIELD_OF_CRITERION: ClassVar[dict[str, str]] = {
        "acoustic": "cfl",
        "viscous": "viscous",
        "force": "force",
        "diffusion": "diffusion",
    }

    def coefficient(self, criterion: str, default: float) -> float:
        """The configured coefficient of a named criterion (else ``default``)."""
        if criterion in self.criteria:
            return self.criteria[criterion]
        name = self.FIELD_OF_CRITERION.get(criterion)
        return float(getattr(self, name)) if name else default


TimeStep = Annotated[FixedTimeStep | AdaptiveTimeStep, Field(discriminator="kind")]


class OutputConfig(_Strict):
    """Where and what a run writes."""

    folder: str = Field(
        "runs/{scene}-{time}", description="output folder; {scene} and {time} expand"
    )
    snapshots: int = Field(
        10, ge=0, le=100000, description="number of snapshots written over the run"
    )
    vtk: bool = Field(True, description="also write VTK (.vtu) files that ParaView opens")
    plots: bool = Field(True, description="write PNG figures of the final state and the reference")
    frames: int = Field(
        0,
        ge=0,
        le=24,
        description="small multiples: this many snapshots (evenly spaced, the first and the "
        "last included) drawn to scale side by side in plots/frames_FIELD.png; 0: none",
    )
    animation: bool = Field(
        False,
        description="write plots/animation_FIELD.gif of every snapshot (and .mp4 as well when "
        "ffmpeg is installed); more snapshots (output.snapshots) give a smoother one",
    )
    checkpoint_every: float | str | None = Field(
        None,
        description="write a checkpoint every this many simulated seconds (0.05, > 0) or "
        "steps ('200 steps'); unset: none (see sphframe run --resume)",
    )

    # before pydantic's coercion, which would make true the time 1.0 s
    @field_validator("checkpoint_every", mode="before")
    @classmethod
    def _every(cls, v):
        parse_every(v)
        return v


def parse_every(value: Any) -> tuple[float | None, int | None]:
    """``checkpoint_every`` as (seconds, steps); (None, None) when unset. One rule for every
    spelling: leaving it unset is the only way to turn checkpoints off, and a value given must
    be a positive time (``0.05``, ``"0.05 s"``) or a positive number of steps (``"200 steps"``):
    ``0``, ``"0 s"``, ``"0 steps"`` and booleans are refused."""
    if value is None:
        return None, None
    if isinstance(value, bool):
        raise ValueError("checkpoint_every must be a time in seconds or 'N steps'")
    if isinstance(value, (int, float)):
        if not math.isfinite(value) or value <= 0:
            raise ValueError(f"checkpoint_every = {value!r} must be a positive time [s]")
        return float(value), None
    m = re.fullmatch(r"\s*(\d+)\s*steps?\s*", str(value))
    if m and int(m[1]) > 0:
        return None, int(m[1])
    m = re.fullmatch(r"\s*([0-9.eE+-]+)\s*s\s*", str(value))
    if m:
        try:
            t = float(m[1])
        except ValueError:
            t = math.nan
        if math.isfinite(t) and t > 0:
            return t, None
    raise ValueError(
        f"checkpoint_every = {value!r}: give a time in seconds (0.05, "
        f"'0.05 s') or a number of steps ('200 steps')"
    )


def plugin_union(group: str) -> Any:
    """Discriminated union over the usable plugins of ``group``."""
    classes = [registry.get(group, n) for n in registry.available(group)]
    if not classes:
        raise ConfigError([f"{group}: no plugins installed"])
    if len(classes) == 1:
        return classes[0]
    # a union over classes known only at run time: X | Y needs them written out
    return Annotated[Union[tuple(classes)], Field(discriminator="kind")]  # noqa: UP007


def clear_cache() -> None:
    """Forget the config models (the registry calls this when its plugins change)."""
    config_model.cache_clear()
    _union_adapter.cache_clear()


@functools.cache
def config_model(scene: str) -> type[BaseModel]:
    """The config model of one scene: only the sections it uses."""
    scene_cls = registry.get("scenes", scene)
    fields: dict[str, Any] = {"scene": (scene_cls, Field(description=scene_cls.summary()))}
    for section in scene_cls.sections:
        if section == "time_step":
            fields[section] = (TimeStep, Field(description="time-step policy"))
        elif section in ("equations", "boundaries"):
            union = plugin_union(SECTION_GROUPS[section])
            fields[section] = (
                list[union],  # type: ignore[valid-type]  # made at run time
                Field(default_factory=list),
            )
        elif section in SECTION_GROUPS:
            fields[section] = (plugin_union(SECTION_GROUPS[section]), ...)
        else:
            raise ConfigError([f"scene {scene!r} declares unknown section {section!r}"])
    fields["output"] = (OutputConfig, Field(default_factory=OutputConfig))
    if scene_cls.has_fluid:
        fields["gauges"] = (
            list[Gauge],
            Field(
                default_factory=list,
                description="gauges sampled over the run (probe, height, front, force; "
                "see docs/gauges.md)",
            ),
        )

    def _check(self):
        kernel = getattr(self, "kernel", None)
        if kernel is not None:
            kernel.check_dimension(self.scene.dim)
        self.scene.validate_composition(self)
        return self

    model = create_model(
        f"{scene_cls.__name__}Config",
        __config__=ConfigDict(extra="forbid", validate_assignment=False),
        # pydantic accepts the decorated validator, though its annotation says a plain callable
        __validators__={"_check": model_validator(mode="after")(_check)},  # type: ignore[dict-item]
        **fields,
    )
    model.__doc__ = f"Configuration of the {scene!r} scene."
    return model


@functools.cache
def _union_adapter() -> TypeAdapter:
    scenes = registry.available("scenes")
    members = tuple(Annotated[config_model(s), Tag(s)] for s in scenes)

    def scene_kind(v: Any) -> str | None:
        sc = v.get("scene") if isinstance(v, dict) else getattr(v, "scene", None)
        return sc.get("kind") if isinstance(sc, dict) else getattr(sc, "kind", None)

    # a union of the scenes' config models, built at run time: a value, not a type the checker
    # can read (pydantic >= 2.14 types TypeAdapter's argument as a type form)
    union: Any = Annotated[Union[members], Discriminator(scene_kind)]  # noqa: UP007
    return TypeAdapter(union)


def json_schema(scene: str | None = None) -> dict[str, Any]:
    """JSON schema of one scene's config, or of the union over all scenes."""
    if scene is not None:
        return config_model(scene).model_json_schema()
    return _union_adapter().json_schema()


registry.on_refresh(clear_cache)
