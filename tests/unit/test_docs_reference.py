"""The generated reference (``sphframe.sphinxext``) and the API page cover what they claim."""

from __future__ import annotations

import re
from pathlib import Path

from sphframe import api, interfaces, registry
from sphframe.config.models import FixedTimeStep, OutputConfig
from sphframe.sphinxext import fields_table, plugins_rst, scenes_rst, split_unit

DOCS = Path(__file__).parents[2] / "docs"


def test_units_come_from_the_descriptions_trailing_brackets():
    assert split_unit("time step [s]") == ("time step", "s")
    assert split_unit("tank length in units of a [-]") == ("tank length in units of a", "-")
    assert split_unit("reference density rho0 [kg/m^3]") == ("reference density rho0", "kg/m^3")
    assert split_unit("output folder; {scene} and {time} expand") == (
        "output folder; {scene} and {time} expand",
        "",
    )


def _rows(lines):
    """The list-table rows of generated lines, as lists of cells."""
    rows, row = [], None
    for line in lines:
        if line.startswith("   * - "):
            row = [line[7:]]
            rows.append(row)
        elif line.startswith("     - ") and row is not None:
            row.append(line[7:])
    return rows


def test_a_fields_table_shows_type_default_unit_bounds_and_description():
    rows = _rows(fields_table(FixedTimeStep))
    assert rows[0] == ["field", "type", "default", "unit", "bounds", "description"]
    assert rows[1:] == [["``dt``", "``float``", "``0.0001``", "``s``", "``> 0``", "time step"]]
    out = {r[0]: r for r in _rows(fields_table(OutputConfig, skip=()))}
    assert out["``snapshots``"][1:5] == ["``int``", "``10``", "\\-", "``>= 0, <= 100000``"]
    assert out["``folder``"][2] == '``"runs/{scene}-{time}"``'
    assert out["``checkpoint_every``"][1:3] == ["``float | str | None``", "``unset``"]


def test_every_first_party_plugin_has_its_section_with_every_field():
    text = "\n".join(plugins_rst("sphframe"))
    for group in registry.GROUPS:
        for name, pi in registry.discover(group).items():
            if pi.distribution != "sphframe":
                assert f".. _sphframe-{group}-{name}:" not in text
                continue
            assert f".. _sphframe-{group}-{name}:" in text, (group, name)
            assert pi.cls is not None
            section = text.split(f".. _sphframe-{group}-{name}:")[1].split(".. _sphframe-")[0]
            for field, fi in pi.cls.model_fields.items():
                if field != "kind" and not fi.exclude:
                    assert f"   * - ``{fi.alias or field}``" in section, (name, field)


def test_every_scene_lists_its_sections():
    text = "\n".join(scenes_rst())
    for name in registry.available("scenes"):
        cls = registry.get("scenes", name)
        section = text.split(f"Scene ``{name}``")[1].split("Scene ``")[0]
        for s in (*cls.sections, "output"):
            assert f"   * - ``{s}``" in section, (name, s)


def test_a_description_never_starts_markup_by_accident():
    # |dv| in particle_shifting's field is not a substitution; roles are kept
    from sphframe.sphinxext import _cell

    assert _cell("cap on |dv| [-]") == "cap on \\|dv\\| [-]"
    assert _cell("a*b with :math:`c_0^2` and ``x_y``") == "a\\*b with :math:`c_0^2` and ``x_y``"


def test_the_api_reference_documents_everything_in_the_public_api():
    from sphframe.sphinxext import api_rst

    assert ".. sphframe-api::" in (DOCS / "api.rst").read_text()
    text = "\n".join(api_rst())
    (excluded,) = re.findall(r":exclude-members: (.*)", text)
    excluded_names = {n.strip() for n in excluded.split(",")}
    # what the sphframe.api section leaves out is documented under sphframe.interfaces
    assert excluded_names == (set(api.__all__) & set(interfaces.__all__)) | {"CONTEXT_NAMES"}
    assert ".. autodata:: sphframe.api.CONTEXT_NAMES" in text
    assert ".. automodule:: sphframe.interfaces\n   :members:\n   :imported-members:" in text
    api_section = ".. automodule:: sphframe.api\n   :members:\n   :undoc-members:\n"
    assert api_section + "   :imported-members:" in text
    # the modules in __all__ (autodoc does not document a module as a member) have their own
    modules = {n for n in api.__all__ if type(getattr(api, n)).__name__ == "module"}
    assert modules == {"registry", "terms", "eos_checks"}
    for name in modules:
        assert f".. automodule:: {getattr(api, name).__name__}\n" in text, name


def test_a_summary_that_introduces_a_formula_brings_the_formula():
    text = "\n".join(plugins_rst("sphframe", ["equations"]))
    tait = text.split(".. _sphframe-equations-tait:")[1].split(".. _sphframe-")[0]
    assert "Tait's equation of state" in tait
    assert "\n.. math:: " in tait and "\\frac{\\rho_0 c_0^2}{\\gamma}" in tait
