"""``--set`` with the index after a list's last item appends an item (an equation added to a
scene's default list, e.g. a third-party passive scalar in the dam break)."""

import pytest

from sphframe.config.pipeline import apply_overrides, resolve_config
from sphframe.errors import ConfigError


def test_index_after_the_last_appends_an_equation():
    cfg = resolve_config(
        "dam_break",
        ["equations.5.alpha=0.1", "equations.5.kind=artificial_viscosity", "scene.n=10"],
    )
    kinds = [e.kind for e in cfg.equations]
    assert kinds == [
        "continuity",
        "delta_sph",
        "tait",
        "momentum",
        "artificial_viscosity",
        "artificial_viscosity",
    ]
    assert cfg.equations[5].alpha == 0.1 and cfg.equations[4].alpha == 0.05


def test_an_index_beyond_that_is_refused():
    with pytest.raises(ConfigError, match=r"equations\.6\.kind: no such list item"):
        apply_overrides({"scene": {"kind": "dam_break"}}, ["equations.6.kind=momentum"])
    with pytest.raises(ConfigError, match=r"equations\[5\]"):  # an item without a kind
        resolve_config("dam_break", ["equations.5.alpha=0.1"])
