"""Fixtures of sphframe-scalar's tests.

The tests need the package installed (``pip install -e examples/sphframe-scalar``); without it
they are skipped, unless ``SPHFRAME_EXAMPLES_REQUIRED=1`` (set by ``.ci/run``) makes that an
error.
"""

import os

import pytest

if os.environ.get("SPHFRAME_EXAMPLES_REQUIRED") == "1":
    import sphframe_scalar  # noqa: F401
else:
    pytest.importorskip("sphframe_scalar",
                        reason="install it: pip install -e examples/sphframe-scalar")

from sphframe.api import registry  # noqa: E402


@pytest.fixture
def resting_box():
    from scalar_scene import RestingBox

    registry.register("scenes", RestingBox)
    yield RestingBox
    registry.unregister("scenes", "resting_box")
