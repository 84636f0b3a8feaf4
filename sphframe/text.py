"""Docstring text for people: reStructuredText roles and LaTeX maths rendered as plain Unicode.

The docstrings carry Sphinx markup (``:math:`\\dot\\rho```, ``:class:`~a.B```, double
back-quoted literals). Terminal front ends (``sphframe plugins``, the TUI's pickers and forms)
show :func:`plain_text` of them, and plugin tables show :func:`first_sentence`, so that no
``:math:``, ``\\mathbf`` or stray backslash reaches a user. The maths is rendered the way one
would type it in a plain-text e-mail: Greek letters and operators as Unicode, sub- and
superscripts as Unicode where every character has a sub/superscript form, and as ``_i`` or
``^(n+1)`` where not.
"""

from __future__ import annotations

import re
import unicodedata

__all__ = ["first_sentence", "latex_to_unicode", "plain_text"]

_SYMBOLS = {
    # Greek, lower then upper case
    "alpha": "α",
    "beta": "β",
    "gamma": "γ",
    "delta": "δ",
    "epsilon": "ε",
    "varepsilon": "ε",
    "zeta": "ζ",
    "eta": "η",
    "theta": "θ",
    "kappa": "κ",
    "lambda": "λ",
    "mu": "μ",
    "nu": "ν",
    "xi": "ξ",
    "pi": "π",
    "rho": "ρ",
    "sigma": "σ",
    "tau": "τ",
    "phi": "φ",
    "varphi": "φ",
    "chi": "χ",
    "psi": "ψ",
    "omega": "ω",
    "Gamma": "Γ",
    "Delta": "Δ",
    "Theta": "Θ",
    "Lambda": "Λ",
    "Xi": "Ξ",
    "Pi": "Π",
    "Sigma": "Σ",
    "Phi": "Φ",
    "Psi": "Ψ",
    "Omega": "Ω",
    # operators and relations
    "nabla": "∇",
    "cdot": "·",
    "times": "×",
    "sum": "Σ",
    "prod": "Π",
    "int": "∫",
    "partial": "∂",
    "le": "≤",
    "leq": "≤",
    "ge": "≥",
    "geq": "≥",
    "ne": "≠",
    "neq": "≠",
    "approx": "≈",
    "sim": "~",
    "propto": "∝",
    "infty": "∞",
    "pm": "±",
    "mp": "∓",
    "to": "→",
    "rightarrow": "→",
    "leftarrow": "←",
    "sqrt": "√",
    "ldots": "…",
    "cdots": "⋯",
    "dots": "…",
    "in": "∈",
    "forall": "∀",
    "max": "max",
    "min": "min",
    "exp": "exp",
    "log": "log",
    "ln": "ln",
    "sin": "sin",
    "cos": "cos",
    "quad": " ",
    "qquad": " ",
    "lvert": "|",
    "rvert": "|",
    "langle": "⟨",
    "rangle": "⟩",
}

#: accents written over the next symbol, as Unicode combining characters
_ACCENTS = {
    "dot": "\u0307",
    "ddot": "\u0308",
    "hat": "\u0302",
    "tilde": "\u0303",
    "bar": "\u0304",
    "vec": "\u20d7",
}

#: commands that only change the font: their argument is kept as it is
_FONTS = ("mathbf", "mathrm", "mathit", "mathcal", "boldsymbol", "text", "textrm", "operatorname")

_SUB = dict(
    zip("0123456789+-=()aehijklmnoprstuvx", "₀₁₂₃₄₅₆₇₈₉₊₋₌₍₎ₐₑₕᵢⱼₖₗₘₙₒₚᵣₛₜᵤᵥₓ", strict=True)
)
_SUP = dict(
    zip(
        "0123456789+-=()abcdefghijklmnoprstuvwxyzT",
        "⁰¹²³⁴⁵⁶⁷⁸⁹⁺⁻⁼⁽⁾ᵃᵇᶜᵈᵉᶠᵍʰⁱʲᵏˡᵐⁿᵒᵖʳˢᵗᵘᵛʷˣʸᶻᵀ",
        strict=True,
    )
)

_COMMAND = re.compile(r"\\([A-Za-z]+|.)")


def _group(s: str, i: int) -> tuple[str, int]:
    """The LaTeX argument starting at ``s[i]`` (after spaces): a braced group's contents, a
    command with its own argument when it is an accent or a font, or one character; and the
    index after it."""
    while i < len(s) and s[i] == " ":
        i += 1
    if i >= len(s):
        return "", i
    if s[i] == "{":
        depth, j = 1, i + 1
        while j < len(s) and depth:
            depth += {"{": 1, "}": -1}.get(s[j], 0)
            j += 1
        return s[i + 1 : j - 1], j
    if s[i] == "\\":
        m = _COMMAND.match(s, i)
        assert m is not None
        if m.group(1) in _ACCENTS or m.group(1) in _FONTS:
            arg, j = _group(s, m.end())
            return s[i : m.end()] + "{" + arg + "}", j
        return m.group(0), m.end()
    return s[i], i + 1


def _script(text: str, table: dict[str, str], mark: str) -> str:
    if text and all(c in table for c in text):
        return "".join(table[c] for c in text)
    return mark + (text if len(text) == 1 else f"({text})")


def latex_to_unicode(tex: str) -> str:
    """LaTeX maths as plain Unicode text: ``\\dot\\rho = -\\rho\\nabla\\cdot\\mathbf v`` reads
    ``ρ̇ = −ρ∇·v``; ``c_0^2`` reads ``c₀²``; ``\\frac{a}{b}`` reads ``a/b``."""
    out: list[str] = []
    i = 0
    while i < len(tex):
        c = tex[i]
        if c == "\\":
            m = _COMMAND.match(tex, i)
            assert m is not None
            name, i = m.group(1), m.end()
            if name in _ACCENTS:
                arg, i = _group(tex, i)
                out.append(latex_to_unicode(arg) + _ACCENTS[name])
            elif name in _FONTS:
                arg, i = _group(tex, i)
                out.append(latex_to_unicode(arg))
            elif name == "frac":
                num, i = _group(tex, i)
                den, i = _group(tex, i)
                num, den = latex_to_unicode(num), latex_to_unicode(den)
                wrap = lambda t: t if len(t) == 1 or t.isalnum() else f"({t})"  # noqa: E731
                out.append(f"{wrap(num)}/{wrap(den)}")
            elif name in ("left", "right", "big", "Big", "bigl", "bigr", "rm", "it", "bf"):
                continue
            elif name in (",", ";", " ", "!"):
                out.append(" " if name != "!" else "")
            else:
                out.append(_SYMBOLS.get(name, name))
        elif c in "_^":
            arg, i = _group(tex, i + 1)
            table, mark = (_SUB, "_") if c == "_" else (_SUP, "^")
            out.append(_script(latex_to_unicode(arg).strip(), table, mark))
        elif c in "{}":
            i += 1
        elif c == "-":
            out.append("−")
            i += 1
        elif c == "~":
            out.append(" ")
            i += 1
        else:
            out.append(c)
            i += 1
    # NFC composes a letter and its accent where Unicode has one character for both (Ṫ)
    return unicodedata.normalize("NFC", re.sub(r" {2,}", " ", "".join(out)))


_MATH = re.compile(r":math:`([^`]*)`")
_ROLE = re.compile(r":(?:py:)?(?:class|meth|func|attr|mod|obj|data|exc|ref|doc|term):`([^`]*)`")
_LITERAL = re.compile(r"``([^`]*)``")
_LINK = re.compile(r"`([^`<]*?)\s*<[^>]*>`_+")


def _role_target(text: str) -> str:
    """What Sphinx shows for a cross-reference: ``~a.b.C`` shows ``C``; ``title <target>`` the
    title; anything else as written."""
    if "<" in text and text.endswith(">"):
        return text[: text.index("<")].strip()
    if text.startswith("~"):
        return text[1:].rsplit(".", 1)[-1]
    return text.lstrip("!")


def plain_text(rst: str) -> str:
    """reStructuredText (a docstring, a field description) as plain text: maths rendered by
    :func:`latex_to_unicode`, cross-references by their shown name, literals unquoted, links
    by their text, and whitespace runs (line breaks included) collapsed to one space."""
    text = _MATH.sub(lambda m: latex_to_unicode(m.group(1)), rst)
    text = _ROLE.sub(lambda m: _role_target(m.group(1)), text)
    text = _LITERAL.sub(r"\1", text)
    text = _LINK.sub(r"\1", text)
    text = text.replace("\\", "")
    return " ".join(text.split())


# a sentence ends at a full stop followed by a capital, unless the word before it is
# capitalised (an abbreviation in a citation: "J. Comput. Phys.") or the stop is inside
# brackets
_STOP = re.compile(r"\.\s+(?=[A-Z])")


def first_sentence(doc: str | None) -> str:
    """The first sentence of a docstring's first paragraph, as plain text (:func:`plain_text`),
    without a trailing colon (a first paragraph that introduces a formula block)."""
    paragraph = (doc or "").strip().split("\n\n", 1)[0]
    text = plain_text(paragraph)
    depth = 0
    for i, c in enumerate(text):
        if c in "([":
            depth += 1
        elif c in ")]":
            depth = max(0, depth - 1)
        elif c == "." and depth == 0 and _STOP.match(text, i):
            word = text[:i].rsplit(" ", 1)[-1]
            if not word[:1].isupper():
                text = text[: i + 1]
                break
    return text.rstrip(" :;,")
