"""Sphinx configuration of sphframe's docs: the Markdown pages (MyST), the API reference from
the docstrings (autodoc) and the config reference generated from the installed pydantic models
(:mod:`sphframe.sphinxext`).

Build (the ``docs`` extra), warnings as errors, as ``.ci/run`` does::

    pip install -e '.[docs]'
    sphinx-build -W --keep-going -b html docs docs/_build/html
"""

from __future__ import annotations

from sphframe.version import __version__

project = "sphframe"
author = "the sphframe authors"
copyright = "the sphframe authors"  # noqa: A001 - Sphinx's name for it
release = __version__
version = ".".join(__version__.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphframe.sphinxext",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "studies/**/README.md", "**/.ipynb_checkpoints"]

# MyST: $...$ and $$...$$ maths in the Markdown pages, ``{eval-rst}`` blocks, heading anchors
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# autodoc: members in source order; the type hints in the descriptions, not the signatures
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}

html_theme = "alabaster"
html_title = f"sphframe {release}"
