"""Config validation that needs no scene: plugin unions, error formatting, overrides, merging.

Scene-level configs (``config_model``, ``load_config`` of a full scene) are tested with the
scenes."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from sphframe import registry
from sphframe.config import models, pipeline
from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep, OutputConfig
from sphframe.errors import ConfigError
from sphframe.interfaces import Kernel


def _holder() -> type[BaseModel]:
    """A one-field model ``kernel: <union of registered kernels>``, as a scene config has."""
    return create_model(
        "Holder",
        __config__=ConfigDict(extra="forbid"),
        kernel=(models.plugin_union("kernels"), ...),
    )


def _errors(model: type[BaseModel], data: dict[str, Any]) -> list[str]:
    with pytest.raises(ValidationError) as info:
        model.model_validate(data)
    return pipeline._format_errors(info.value, data)


class AcmeGauss(Kernel):
    r"""A third-party kernel with a parameter of its own: a Gaussian of adjustable width,
    truncated at 3h, :math:`w(q) = e^{-(q/\mathrm{width})^2}` (only its config is used here)."""

    kind: Literal["acme_gauss"] = "acme_gauss"
    support: ClassVar[float] = 3.0
    width: float = Field(1.0, gt=0, le=5, description="Gaussian width in units of h [-]")

    def sigma(self, dim: int) -> float:  # pragma: no cover - not evaluated here
        return math.pi ** (-dim / 2)

    def shape_functions(self):  # pragma: no cover - not evaluated here
        raise NotImplementedError


@pytest.fixture
def acme(isolated_registry):
    registry.register("kernels", AcmeGauss)
    yield AcmeGauss


# ---- the kernel union ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "kind", ["cubic_spline", "lucy_quartic", "liu_quartic", "quintic_spline", "wendland_c2"]
)
def test_union_validates_each_first_party_kernel_by_kind(kind: str) -> None:
    k = _holder().model_validate({"kernel": {"kind": kind}}).kernel
    assert type(k) is registry.get("kernels", kind)
    assert k.kind == kind


def test_union_fills_the_chosen_kernels_own_defaults() -> None:
    k = _holder().model_validate({"kernel": {"kind": "quintic_spline"}}).kernel
    assert k.h_factor == 1.0
    assert _holder().model_validate({"kernel": {"kind": "lucy_quartic"}}).kernel.h_factor == 2.6


def test_out_of_range_parameter_is_reported_at_its_path() -> None:
    assert _errors(_holder(), {"kernel": {"kind": "cubic_spline", "h_factor": -1}}) == [
        "kernel.h_factor: Input should be greater than 0"
    ]
    assert _errors(_holder(), {"kernel": {"kind": "wendland_c2", "h_factor": 11}}) == [
        "kernel.h_factor: Input should be less than or equal to 10"
    ]


def test_unknown_key_is_rejected() -> None:
    assert _errors(_holder(), {"kernel": {"kind": "cubic_spline", "hfactor": 1.3}}) == [
        "kernel.hfactor: Extra inputs are not permitted"
    ]
    assert _errors(_holder(), {"kernel": {"kind": "cubic_spline"}, "kernal": {}}) == [
        "kernal: Extra inputs are not permitted"
    ]


def test_unknown_kind_names_the_kinds_there_are() -> None:
    [line] = _errors(_holder(), {"kernel": {"kind": "gaussian"}})
    assert line.startswith("kernel: kind 'gaussian' is not installed; the kinds there are: ")
    for kind in ("cubic_spline", "quintic_spline", "wendland_c2"):
        assert kind in line


def test_a_plugin_of_a_known_package_that_is_not_installed_names_the_package() -> None:
    [line] = _errors(_holder(), {"kernel": {"kind": "passive_scalar"}})
    assert "kind 'passive_scalar' is not installed" in line
    assert "sphframe-scalar" in line and "examples/sphframe-scalar" in line


def test_missing_kind_is_reported() -> None:
    [line] = _errors(_holder(), {"kernel": {"h_factor": 1.3}})
    assert line.startswith("kernel: ") and "'kind'" in line


def test_plugin_spec_rejects_unknown_keys_and_validates_assignment() -> None:
    cls = registry.get("kernels", "cubic_spline")
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        cls(hfactor=1.0)
    k = cls()
    with pytest.raises(ValidationError, match="greater than 0"):
        k.h_factor = 0.0


def test_kernel_parameters_round_trip_through_the_union() -> None:
    k = registry.get("kernels", "liu_quartic")(h_factor=1.7)
    again = _holder().model_validate({"kernel": k.parameters()}).kernel
    assert again == k and k.parameters() == {"kind": "liu_quartic", "h_factor": 1.7}


def test_json_schema_lists_every_kernel_with_its_descriptions() -> None:
    schema = _holder().model_json_schema()
    mapping = schema["properties"]["kernel"]["discriminator"]["mapping"]
    assert set(mapping) == set(registry.available("kernels"))
    lucy = schema["$defs"]["LucyQuartic"]
    assert lucy["properties"]["h_factor"]["default"] == 2.6
    assert "support radius" in lucy["properties"]["h_factor"]["description"]
    assert lucy["additionalProperties"] is False


# ---- a third-party kernel -----------------------------------------------------------------
def test_registered_kernel_validates_and_appears_in_the_schema(acme) -> None:
    holder = _holder()
    k = holder.model_validate({"kernel": {"kind": "acme_gauss", "width": 2.0}}).kernel
    assert isinstance(k, AcmeGauss) and k.width == 2.0
    assert _errors(holder, {"kernel": {"kind": "acme_gauss", "width": -2}}) == [
        "kernel.width: Input should be greater than 0"
    ]
    schema = holder.model_json_schema()
    assert "acme_gauss" in schema["properties"]["kernel"]["discriminator"]["mapping"]
    props = schema["$defs"]["AcmeGauss"]["properties"]
    assert props["width"]["description"] == "Gaussian width in units of h [-]"


def test_unregistered_kernel_no_longer_validates(acme) -> None:
    registry.unregister("kernels", "acme_gauss")
    [line] = _errors(_holder(), {"kernel": {"kind": "acme_gauss"}})
    assert "kind 'acme_gauss'" in line


def test_union_of_an_empty_group_is_a_config_error(fake_plugins) -> None:
    fake_plugins.keep_installed = False
    registry.refresh()
    with pytest.raises(ConfigError, match="kernels: no plugins installed"):
        models.plugin_union("kernels")


def test_union_of_a_single_plugin_is_that_plugin(fake_plugins) -> None:
    from sphframe_plugins.kernels.cubic_spline import CubicSpline

    fake_plugins.keep_installed = False
    fake_plugins.add("kernels", "cubic_spline", CubicSpline, dist="sphframe")
    assert models.plugin_union("kernels") is CubicSpline


# ---- time step and output sections --------------------------------------------------------
def test_time_step_union_and_ranges() -> None:
    holder = create_model(
        "T", __config__=ConfigDict(extra="forbid"), time_step=(models.TimeStep, ...)
    )
    assert isinstance(
        holder.model_validate({"time_step": {"kind": "fixed"}}).time_step, FixedTimeStep
    )
    ts = holder.model_validate({"time_step": {"kind": "adaptive", "cfl": 0.2}}).time_step
    assert isinstance(ts, AdaptiveTimeStep) and ts.cfl == 0.2
    assert _errors(holder, {"time_step": {"kind": "fixed", "dt": 0}}) == [
        "time_step.dt: Input should be greater than 0"
    ]
    assert _errors(holder, {"time_step": {"kind": "adaptive", "cfl": 2}}) == [
        "time_step.cfl: Input should be less than or equal to 1"
    ]


def test_output_config_defaults_and_strictness() -> None:
    out = OutputConfig()
    assert out.vtk and out.plots and out.snapshots == 10
    with pytest.raises(ValidationError, match="Extra inputs"):
        OutputConfig(snapshot=3)
    with pytest.raises(ValidationError, match="greater than or equal to 0"):
        OutputConfig(snapshots=-1)


# ---- overrides and merging ----------------------------------------------------------------
def test_set_value_parses_toml_values() -> None:
    data: dict[str, Any] = {"kernel": {"kind": "cubic_spline"}}
    pipeline.set_value(data, "kernel.h_factor", "1.5")
    pipeline.set_value(data, "output.vtk", "false")
    pipeline.set_value(data, "output.folder", "runs/a b")  # not TOML: taken as a string
    pipeline.set_value(data, "scene.n", "20")
    assert data == {
        "kernel": {"kind": "cubic_spline", "h_factor": 1.5},
        "output": {"vtk": False, "folder": "runs/a b"},
        "scene": {"n": 20},
    }


def test_set_value_changing_kind_drops_the_old_plugins_parameters() -> None:
    data = {"kernel": {"kind": "cubic_spline", "h_factor": 1.5}}
    pipeline.set_value(data, "kernel.kind", "quintic_spline")
    assert data == {"kernel": {"kind": "quintic_spline"}}
    pipeline.set_value(data, "kernel.kind", "quintic_spline")
    assert data == {"kernel": {"kind": "quintic_spline"}}


def test_set_value_into_lists_and_through_values() -> None:
    data: dict[str, Any] = {"equations": [{"kind": "a", "c": 1}], "dim": 2}
    pipeline.set_value(data, "equations.0.c", "3")
    assert data["equations"][0]["c"] == 3
    with pytest.raises(ConfigError, match="dim: is a value, cannot set dim.x"):
        pipeline.set_value(data, "dim.x", "1")


def test_merge_keeps_defaults_unless_the_kind_changes() -> None:
    defaults = {"kernel": {"kind": "cubic_spline", "h_factor": 1.2}, "output": {"vtk": True}}
    same = pipeline._merge(defaults, {"kernel": {"h_factor": 1.5}})
    assert same["kernel"] == {"kind": "cubic_spline", "h_factor": 1.5}
    other = pipeline._merge(defaults, {"kernel": {"kind": "lucy_quartic"}})
    assert other["kernel"] == {"kind": "lucy_quartic"}
    assert other["output"] == {"vtk": True}
    assert defaults["kernel"] == {"kind": "cubic_spline", "h_factor": 1.2}  # not mutated


def test_to_dict_drops_none_values() -> None:
    class M(BaseModel):
        a: int | None = None
        b: list[dict[str, Any]] = [{"x": None, "y": 1}]

    assert pipeline.to_dict(M()) == {"b": [{"y": 1}]}


def test_load_config_and_toml_errors_without_a_scene(tmp_path) -> None:
    with pytest.raises(ConfigError, match="scene.kind: Field required"):
        pipeline.load_config({"kernel": {"kind": "cubic_spline"}})
    with pytest.raises(ConfigError, match="scene.kind: unknown scene 'nope'"):
        pipeline.load_config({"scene": "nope"})
    with pytest.raises(ConfigError, match="no such file"):
        pipeline.load_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[kernel\nkind = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        pipeline.load_toml(bad)


def test_dumped_config_leaves_derived_scene_values_out():
    # dam_break derives t_end from T_end; a dumped config that froze t_end would make a later
    # edit of T_end in the file silently do nothing
    import math
    import tomllib

    from sphframe.config.pipeline import load_config, to_toml

    data = tomllib.loads(to_toml(load_config({"scene": "dam_break"})))
    assert "t_end" not in data["scene"] and data["scene"]["T_end"] == 3.5
    data["scene"]["T_end"] = 1.0
    scene = load_config(data).scene
    assert math.isclose(scene.t_end, math.sqrt(scene.a / (2 * scene.g)))


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_a_non_finite_number_is_named_as_such_not_by_the_bound_it_failed(value):
    # issue 18, item 9: NaN fails every comparison, so pydantic names the first bound it tried
    with pytest.raises(ConfigError) as info:
        pipeline.resolve_config("dam_break", [f"kernel.h_factor={value}"])
    (line,) = info.value.problems
    assert line.startswith("kernel.h_factor: ") and "is not a finite number" in line
