"""The plugin registry, driven by fake entry points (see ``fake_plugins`` in conftest.py)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib import metadata
from typing import Literal

import numba
import pytest

from sphframe import cli, interfaces, registry
from sphframe.errors import PluginError
from sphframe.interfaces import Kernel
from sphframe.testing import kernels as kc
from sphframe_plugins.kernels.cubic_spline import CubicSpline
from sphframe_plugins.kernels.shapes import cubic_dwdq, cubic_w

FIRST_PARTY_KERNELS = {
    "cubic_spline",
    "lucy_quartic",
    "liu_quartic",
    "quintic_spline",
    "wendland_c2",
}


class AcmeCubic(CubicSpline):
    """A third-party kernel (a renamed cubic spline)."""

    kind: Literal["acme_cubic"] = "acme_cubic"


class BadNorm(CubicSpline):
    """A kernel whose 2D constant is 10/(6 pi) instead of 10/(7 pi)."""

    kind: Literal["bad_norm"] = "bad_norm"

    def sigma(self, dim: int) -> float:
        return 10 / (6 * math.pi) if dim == 2 else super().sigma(dim)


@numba.njit
def _leaky_w(q):
    """The cubic spline with a tail of 1e-3 on [2, 2.2)."""
    return cubic_w(q) if q < 2.0 else (1e-3 if q < 2.2 else 0.0)


class Leaky(CubicSpline):
    """A kernel that is non-zero on [2, 2.2) though it declares support 2."""

    kind: Literal["leaky"] = "leaky"

    def shape_functions(self):
        return _leaky_w, cubic_dwdq


class Misnamed(CubicSpline):
    kind: Literal["something_else"] = "something_else"


# ---- discovery ----------------------------------------------------------------------------
def test_first_party_kernels_are_discovered_from_entry_points() -> None:
    registry.refresh()
    found = registry.discover("kernels")
    assert FIRST_PARTY_KERNELS <= set(found)
    for name in FIRST_PARTY_KERNELS:
        assert found[name].status == "ok", found[name].error
        assert found[name].distribution == "sphframe"


def test_broken_plugin_is_listed_with_its_error_and_others_still_load(fake_plugins) -> None:
    fake_plugins.add("kernels", "missing_module", value="acme_sph_not_installed.kernels:K")
    fake_plugins.add("kernels", "missing_attr", value="math:NoSuchKernel")
    fake_plugins.add("kernels", "not_a_kernel", value="collections:OrderedDict")
    fake_plugins.add("kernels", "misnamed", Misnamed)
    fake_plugins.add("kernels", "acme_cubic", AcmeCubic)

    found = registry.discover("kernels")
    assert found["missing_module"].status == "broken"
    assert found["missing_module"].error.startswith("ModuleNotFoundError")
    assert found["missing_attr"].error.startswith("AttributeError")
    assert "not name a subclass of sphframe.interfaces.Kernel" in found["not_a_kernel"].error
    assert (
        "kind tag 'something_else' differs from entry-point name 'misnamed'"
        in found["misnamed"].error
    )
    assert found["acme_cubic"].status == "ok"
    assert found["acme_cubic"].distribution == "acme-sph"
    assert registry.available("kernels") == sorted(FIRST_PARTY_KERNELS | {"acme_cubic"})
    with pytest.raises(PluginError, match="missing_module.*broken.*ModuleNotFoundError"):
        registry.get("kernels", "missing_module")
    assert {"missing_module", "acme_cubic"} <= {p.name for p in registry.all_plugins()}


def test_plugins_command_lists_broken_plugins(fake_plugins, capsys) -> None:
    fake_plugins.add("kernels", "missing_module", value="acme_sph_not_installed.kernels:K")
    assert cli.main(["plugins", "--group", "kernels"]) == 0
    out = capsys.readouterr().out
    assert "missing_module" in out and "broken" in out and "cubic_spline" in out


def test_a_name_claimed_by_two_distributions_is_a_clash(fake_plugins) -> None:
    fake_plugins.add("kernels", "acme_cubic", AcmeCubic, dist="acme-sph")
    fake_plugins.add("kernels", "acme_cubic", AcmeCubic, dist="other-sph")
    fake_plugins.add("kernels", "cubic_spline", CubicSpline, dist="copycat-sph")

    found = registry.discover("kernels")
    assert found["acme_cubic"].status == "clash"
    assert found["acme_cubic"].clash_with[0].startswith("other-sph")
    assert "acme_cubic" not in registry.available("kernels")
    assert "wendland_c2" in registry.available("kernels")
    with pytest.raises(PluginError, match="claimed by acme-sph and by other-sph"):
        registry.get("kernels", "acme_cubic")
    # a third-party plugin under a built-in's name never disables the built-in: the built-in
    # keeps the name, and the clash is reported with both distributions
    assert found["cubic_spline"].status == "ok"
    assert found["cubic_spline"].distribution == "sphframe"
    assert found["cubic_spline"].shadowed[0].startswith("copycat-sph 1.0")
    assert registry.get("kernels", "cubic_spline") is CubicSpline


@pytest.mark.parametrize("first", [True, False], ids=["built-in-first", "third-party-first"])
def test_a_built_in_name_claimed_by_a_third_party_keeps_the_built_in(
    fake_plugins, first, capsys
) -> None:
    class Copycat(CubicSpline):
        """A copycat kernel."""

    ep = fake_plugins.add("kernels", "cubic_spline", Copycat, dist="copycat-sph")
    if not first:  # the third-party entry point is seen before the built-in one
        fake_plugins.extra["kernels"].remove(ep)
        installed = fake_plugins._installed
        fake_plugins._installed = lambda g: ([ep] if g == "kernels" else []) + list(installed(g))
        registry.refresh()
    assert registry.get("kernels", "cubic_spline") is CubicSpline
    assert registry.info("kernels", "cubic_spline").shadowed[0].startswith("copycat-sph")
    from sphframe.config.pipeline import load_config

    assert load_config({"scene": "diffusion"}).kernel.kind == "cubic_spline"  # still works
    assert cli.main(["plugins", "--group", "kernels"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "copycat-sph" in out and "sphframe" in out and "clash" in out


def test_the_same_distribution_seen_twice_is_not_a_clash(fake_plugins) -> None:
    ep = fake_plugins.add("kernels", "acme_cubic", AcmeCubic)
    fake_plugins.extra["kernels"].append(ep)
    registry.refresh()
    assert registry.discover("kernels")["acme_cubic"].status == "ok"


def test_in_process_registration_clashing_with_an_entry_point_is_reported(fake_plugins) -> None:
    fake_plugins.add("kernels", "acme_cubic", AcmeCubic)
    registry.register("kernels", AcmeCubic)
    info = registry.info("kernels", "acme_cubic")
    assert info.status == "clash" and "registered in-process" in info.clash_with[0]


def test_disable_autoload_skips_third_party_distributions(fake_plugins, monkeypatch) -> None:
    fake_plugins.add("kernels", "acme_cubic", AcmeCubic)
    assert "acme_cubic" in registry.available("kernels")
    monkeypatch.setenv(registry.AUTOLOAD_ENV, "1")
    registry.refresh()
    assert registry.available("kernels") == sorted(FIRST_PARTY_KERNELS)
    monkeypatch.setenv(registry.AUTOLOAD_ENV, "0")
    registry.refresh()
    assert "acme_cubic" in registry.available("kernels")


def test_discovery_is_cached_until_refresh(fake_plugins, monkeypatch) -> None:
    calls = []
    inner = registry._entry_points
    monkeypatch.setattr(registry, "_entry_points", lambda g: calls.append(g) or inner(g))
    registry.refresh()
    registry.discover("kernels")
    registry.available("kernels")
    registry.get("kernels", "cubic_spline")
    assert calls == ["kernels"]
    registry.refresh()
    registry.discover("kernels")
    assert calls == ["kernels", "kernels"]


# ---- get ----------------------------------------------------------------------------------
def test_get_by_name_and_by_class() -> None:
    assert registry.get("kernels", "cubic_spline") is CubicSpline
    assert registry.get("kernels", CubicSpline) is CubicSpline
    assert registry.get("kernels", AcmeCubic) is AcmeCubic  # a class need not be registered


def test_get_rejects_unknown_names_wrong_classes_and_groups() -> None:
    with pytest.raises(
        PluginError, match="no kernels plugin named 'nope'; available: .*cubic_spline"
    ):
        registry.get("kernels", "nope")
    with pytest.raises(PluginError, match="subclass of sphframe.interfaces.NeighbourSearch"):
        registry.get("neighbour_search", CubicSpline)
    with pytest.raises(PluginError, match="unknown plugin group 'kernel'"):
        registry.discover("kernel")


def test_register_and_unregister_in_process(isolated_registry) -> None:
    registry.register("kernels", AcmeCubic)
    assert registry.get("kernels", "acme_cubic") is AcmeCubic
    assert registry.info("kernels", "acme_cubic").distribution == "<in-process>"
    registry.unregister("kernels", "acme_cubic")
    assert "acme_cubic" not in registry.available("kernels")
    with pytest.raises(PluginError):
        registry.register("kernels", type("NotAKernel", (), {"kind_name": lambda: "x"}))


# ---- first-party entry points -------------------------------------------------------------
def _own_entry_points() -> list[metadata.EntryPoint]:
    eps = metadata.distribution(registry.OWN_DISTRIBUTION).entry_points
    return sorted(
        (ep for ep in eps if ep.group in registry.GROUPS.values()),
        key=lambda ep: (ep.group, ep.name),
    )


@pytest.mark.parametrize("ep", _own_entry_points(), ids=lambda ep: f"{ep.group}:{ep.name}")
def test_first_party_entry_point_name_equals_kind(ep: metadata.EntryPoint) -> None:
    group = next(g for g, epg in registry.GROUPS.items() if epg == ep.group)
    cls = ep.load()
    assert registry._check_class(cls, group, ep.name) is None
    assert cls.kind_name() == ep.name
    assert cls.group == group


def test_all_first_party_kernels_are_declared() -> None:
    names = {ep.name for ep in _own_entry_points() if ep.group == "sphframe.kernels"}
    assert names == FIRST_PARTY_KERNELS


def test_discovery_imports_neither_numba_nor_matplotlib() -> None:
    code = """
import json, sys
import sphframe
from sphframe import registry
from sphframe.config import models as config
from pydantic import TypeAdapter
plugins = registry.all_plugins()
for group in registry.GROUPS:
    registry.available(group)
for name in registry.available("kernels"):
    k = registry.get("kernels", name)()
    k.radius(1.0), k.sigma(k.dimensions[-1]), k.parameters()
TypeAdapter(config.plugin_union("kernels")).json_schema()
heavy = sorted(m for m in ("numba", "matplotlib", "llvmlite", "textual") if m in sys.modules)
print(json.dumps({"heavy": heavy, "broken": [p.name for p in plugins if p.status != "ok"]}))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["heavy"] == [], f"discovery imported {report['heavy']}"


# ---- wrong kernels are caught -------------------------------------------------------------
@pytest.fixture
def wrong_kernels(fake_plugins):
    fake_plugins.add("kernels", "bad_norm", BadNorm)
    fake_plugins.add("kernels", "leaky", Leaky)
    return fake_plugins


def test_wrong_normalisation_is_caught_by_the_checks(wrong_kernels) -> None:
    kernel = registry.get("kernels", "bad_norm")()
    results = {r.label: r for r in kc.check_kernel(kernel, dims=[1, 2])}
    assert results["normalisation 1D"].passed
    bad = results["normalisation 2D"]
    assert not bad.passed
    assert bad.message.startswith("normalisation 2D: ∫W dV = 1.16666")  # 7/6
    assert "expected 1 ± 1e-06" in bad.message


def test_kernel_non_zero_beyond_support_is_caught_by_the_checks(wrong_kernels) -> None:
    kernel = registry.get("kernels", "leaky")()
    results = {r.label: r for r in kc.check_kernel(kernel, dims=[3])}
    assert not results["compact support 3D"].passed
    assert "max |W| = " in results["compact support 3D"].message
    assert results["normalisation 3D"].passed


@pytest.mark.parametrize(
    "name, dim, fragment",
    [
        ("bad_norm", "2", "normalisation 2D"),
        ("leaky", "1", "compact support 1D"),
    ],
)
def test_check_kernel_command_fails_on_a_wrong_kernel(
    wrong_kernels, capsys, name, dim, fragment
) -> None:
    assert cli.main(["check", "kernel", name, "--dim", dim]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and fragment in out


def test_check_kernel_command_passes_a_good_kernel(capsys) -> None:
    assert cli.main(["check", "kernel", "cubic_spline", "--dim", "1"]) == 0
    assert "all 13 checks passed" in capsys.readouterr().out


def test_check_kernel_command_rejects_a_missing_dimension(capsys) -> None:
    assert cli.main(["check", "kernel", "wendland_c2", "--dim", "1"]) == 1
    assert "lucy_quartic" in capsys.readouterr().out


def test_check_kernel_command_on_unknown_or_broken_kernel(fake_plugins, capsys) -> None:
    fake_plugins.add("kernels", "missing_module", value="acme_sph_not_installed.kernels:K")
    assert cli.main(["check", "kernel", "missing_module"]) == cli.EXIT_USAGE
    assert cli.main(["check", "kernel", "nope"]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "broken" in err and "no kernels plugin named 'nope'" in err


def test_every_interface_is_an_abc_of_plugin_specs() -> None:
    for group, name in (
        ("kernels", "Kernel"),
        ("neighbour_search", "NeighbourSearch"),
        ("equations", "Equation"),
        ("boundaries", "Boundary"),
        ("integrators", "Integrator"),
        ("scenes", "Scene"),
    ):
        base = getattr(interfaces, name)
        assert base.group == group
        if name in ("Equation", "Boundary"):
            # concrete bases: a component does its work through pair_terms and/or evaluate
            assert issubclass(base, interfaces.PluginSpec)
            continue
        with pytest.raises(TypeError):
            base()  # abstract
    assert issubclass(Kernel, interfaces.PluginSpec)
