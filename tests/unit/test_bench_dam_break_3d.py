"""``sphframe bench dam_break --dim 3``: the 3D row (sizes chosen from the 3D tank's count)."""

from __future__ import annotations

import contextlib
import io

from sphframe.bench import dam_break as bench
from sphframe.cli import main


def test_resolution_for_a_3d_target_is_the_closest_count():
    n = bench.resolution_for(5000, dim=3)
    counts = {k: bench.particles_for(k, dim=3) for k in (n - 1, n, n + 1)}
    assert all(abs(counts[n] - 5000) <= abs(c - 5000) for c in counts.values()), counts
    # the 2D search is unchanged by the dimension option
    assert bench.particles_for(10, dim=2) < bench.particles_for(10, dim=3)


def test_bench_prints_a_3d_row():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main(["bench", "dam_break", "--dim", "3", "--sizes", "3000", "--steps", "2"])
    text = out.getvalue()
    assert rc == 0 and "dam break 3D" in text, text
    n = bench.resolution_for(3000, dim=3)
    assert f"{bench.particles_for(n, dim=3):,}" in text, text
