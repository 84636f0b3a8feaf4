"""The TUI's plugin pickers show plain text: no ``:math:``, ``mathbf`` or backslash (issue 19),
for every installed plugin, a third-party one with maths in its docstring included."""

from __future__ import annotations

import re
from typing import Literal

from sphframe import registry
from sphframe_plugins.kernels.cubic_spline import CubicSpline
from sphframe_tui.widgets.picker import entry_text, group_entries, time_step_entries

MARKUP = re.compile(r":math:|:class:|:meth:|mathbf|``|\\")


class MathsKernel(CubicSpline):
    r"""A kernel whose docstring is all markup: :math:`W = \sigma_d \mathbf{x}^2`, see
    :class:`~sphframe.interfaces.Kernel` and ``h_factor``."""

    kind: Literal["maths_kernel"] = "maths_kernel"


def test_no_picker_entry_shows_markup(fake_plugins):
    fake_plugins.add("kernels", "maths_kernel", MathsKernel, dist="maths-sph")
    shown = []
    for group in registry.GROUPS:
        for entry in group_entries(group):
            shown.append(entry_text(entry).plain)
    shown += [entry_text(e).plain for e in time_step_entries()]
    assert len(shown) > 30
    bad = [text for text in shown if MARKUP.search(text)]
    assert not bad, bad
    (mine,) = [t for t in shown if "maths_kernel" in t]
    assert "W = σ_d x²" in mine and "see Kernel and h_factor" in mine
