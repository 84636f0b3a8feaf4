"""Fixtures of sphframe-scalar's tests.

The tests need the package installed (``pip install -e examples/sphframe-scalar``); without it
the test module skips itself (``test_passive_scalar.py``), unless
``SPHFRAME_EXAMPLES_REQUIRED=1`` (set by ``.ci/run``) makes that an error. (A skip raised here,
in a conftest, would stop the whole session, not skip these tests.)
"""

import pytest

from sphframe.api import registry


@pytest.fixture
def resting_box():
    from scalar_scene import RestingBox

    registry.register("scenes", RestingBox)
    yield RestingBox
    registry.unregister("scenes", "resting_box")
