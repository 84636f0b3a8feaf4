"""Free-slip Adami walls are free of slip (issue 18): the viscous terms see the fluid's
velocity mirrored across the wall, tangential component kept and normal one reversed, so a
free-slip wall exerts no shear. Before, a free-slip wall presented v_w = 0 to the Morris term
and dragged on the fluid like a half-strength no-slip wall."""

from __future__ import annotations

import numpy as np

from sphframe import Simulation


def test_viscous_fluid_sliding_between_free_slip_walls_keeps_its_uniform_velocity():
    """Plates at y = 0 and y = L, both free-slip, periodic in x; the fluid starts at a uniform
    U along x under the body force F: the exact solution is u = U + F t everywhere, with no
    shear. Measured: 5e-7 U after 0.2 s (160 steps, 10 rows); the drag of a wall presenting
    v_w = 0 gave 0.94 U. The bound, 1e-4 U, is 200 times the measurement (round-off and the
    weakly compressible density noise) and 9,000 times below the drag."""
    U, F = 1e-3, 1e-4
    sim = Simulation.from_config(
        {
            "scene": {"kind": "poiseuille", "n": 10, "t_end": 0.2, "F": F},
            "boundaries": [
                {"kind": "periodic", "axes": [0]},
                {"kind": "adami_wall", "no_slip": False},
            ],
        }
    )
    st = sim.setup()
    st.particles["v"][st.free, 0] = U
    sim.run()
    u = st.particles["v"][st.free, 0]
    assert np.abs(u - (U + F * st.t)).max() < 1e-4 * U
    assert np.abs(st.particles["v"][st.free, 1]).max() < 1e-3 * U


def test_poiseuille_flow_under_a_free_slip_plate_is_the_half_channel_profile():
    """A no-slip plate at y = 0 and a free-slip plate at y = L: the flow is the lower half of
    the no-slip channel of width 2L (du/dy = 0 at the free-slip plate), whose transient series
    solution the scene compares with (``upper_wall = "free_slip"``). Measured at t = 0.5 s, 10
    rows: Linf = 0.0037 u_max (u_max = F (2L)^2 / 8 nu); a free-slip wall that drags (v_w = 0)
    gave 0.60. The bound is 1.5 times the measurement: the run is deterministic for a given
    tree, and what moves it (the kernel, the resolution, the time step) is fixed here."""
    sim = Simulation.from_config(
        {"scene": {"kind": "poiseuille", "n": 10, "upper_wall": "free_slip", "t_end": 0.5}}
    )
    result = sim.run()
    assert result.errors["Linf"] < 0.0056
    # the profile is the half channel's, not the no-slip channel's of width L
    y = sim.state.particles["x"][sim.state.free, 1]
    u = sim.state.particles["v"][sim.state.free, 0]
    assert u[np.argmax(y)] > 0.9 * sim.scene.reference(np.array([y.max()]), 0.5)[0]
