"""Docstrings rendered for people: no reStructuredText or LaTeX markup reaches a terminal."""

import re

import pytest

from sphframe import registry
from sphframe.text import first_sentence, latex_to_unicode, plain_text

MARKUP = re.compile(r":math:|:class:|:meth:|mathbf|``|\\")


@pytest.mark.parametrize(
    ("tex", "text"),
    [
        (r"\dot\rho = -\rho\nabla\cdot\mathbf v", "ρ̇ = −ρ∇·v"),
        (r"p = c_0^2 (\rho - \rho_0)", "p = c₀² (ρ − ρ₀)"),
        (r"\rho_i = \sum_j m_j W_{ij}", "ρᵢ = Σⱼ mⱼ Wᵢⱼ"),
        (r"\dot T = D \nabla^2 T", "Ṫ = D ∇² T"),
        (r"[0, L)^2", "[0, L)²"),
        (r"\frac{m_j}{\rho_j}", "mⱼ/ρⱼ"),
        (r"\frac{1}{2} \rho |\mathbf{v}|^2", "1/2 ρ |v|²"),
        # a script with a character that has no Unicode subscript form keeps the mark
        (r"x_{\mathrm{wall}}", "x_(wall)"),
        (r"u^{n+1}", "uⁿ⁺¹"),
        (r"h_{\rm q}", "h_q"),
    ],
)
def test_latex_to_unicode(tex, text):
    assert latex_to_unicode(tex) == text


def test_plain_text_roles_and_literals():
    rst = "Uses :class:`~sphframe.data.particles.ParticleSet` and ``group``, see :meth:`build`."
    assert plain_text(rst) == "Uses ParticleSet and group, see build."
    assert plain_text("a `link <https://example.org>`_ b") == "a link b"


def test_first_sentence_skips_citation_abbreviations_and_brackets():
    doc = "Wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231. Second sentence.\n\nMore."
    assert first_sentence(doc) == "Wall of Adami, Hu & Adams (2012), J. Comput. Phys. 231."
    linear = "Linear (Morris et al. 1997)."
    assert first_sentence(f"{linear} Then more.") == linear
    assert first_sentence("Tait's equation of state (Monaghan 1994):\n\n.. math::") == (
        "Tait's equation of state (Monaghan 1994)"
    )
    assert first_sentence(None) == ""


def test_every_installed_plugin_summary_is_plain_text():
    """The summaries `sphframe plugins` and the TUI show carry no markup (issue 17 item 7)."""
    for info in registry.all_plugins():
        if info.cls is None:
            continue
        summary = info.cls.summary()
        assert summary, info.name
        assert not MARKUP.search(summary), (info.name, summary)
    continuity = registry.get("equations", "continuity").summary()
    assert continuity.startswith("Continuity equation ρ̇ = −ρ∇·v")
