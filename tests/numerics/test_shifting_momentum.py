"""Particle shifting's advection correction is not pairwise momentum-conserving; its net
momentum rate obeys the documented bound (issue 18).

The correction :math:`A_i = \\sum_j V_j(\\mathbf v_j - \\mathbf v_i)(\\delta\\mathbf v_i\\cdot
\\nabla_i W_{ij}) = G_i^T\\delta\\mathbf v_i`, with :math:`G_i = \\sum_j V_j\\nabla_i W_{ij}
\\otimes(\\mathbf v_j - \\mathbf v_i)` the SPH velocity gradient, is the advection of the
velocity along the shift (an arbitrary-Lagrangian-Eulerian term, not a pair force), so
:math:`\\sum_i m_i A_i \\ne 0`. Since :math:`|\\delta\\mathbf v_i| \\le f U` (the cap
``max_fraction``), :math:`|\\sum_i m_i A_i| \\le f U \\sum_i m_i \\|G_i\\|`.
"""

from __future__ import annotations

import numpy as np

from sphframe import Simulation

EQUATIONS = [
    {"kind": "continuity"},
    {"kind": "delta_sph"},
    {"kind": "linear_eos"},
    {"kind": "momentum"},
    {"kind": "artificial_viscosity"},
]


def _rates(advection: bool):
    """Rates of an 8 x 8 Taylor-Green lattice with a coincident and a near-coincident pair
    (the stability suite's case), with particle shifting."""
    shift = {"kind": "particle_shifting", "advection_correction": advection}
    sim = Simulation.from_config(
        {"scene": {"kind": "taylor_green", "n": 8, "t_end": 0.01}, "equations": [*EQUATIONS, shift]}
    )
    st = sim.setup()
    x = st.particles["x"]
    x[1] = x[0]
    x[3] = x[2] + 1e-9 * st.dx
    st.nl = sim.neighbour_search.build(
        x, st.radius * (1.0 + sim.neighbour_search.skin), st.period, st.lo
    )
    sim.compute_rates()
    return sim, st


def _velocity_gradients(sim, st) -> np.ndarray:
    """G_i over the listed neighbours within the support (minimum image), in numpy."""
    p, n, d = st.particles, st.n_free, st.dim
    x, v, V = p["x"], p["v"], p["m"] / p["rho"]
    G = np.zeros((n, d, d))
    off, idx = st.nl.offsets, st.nl.indices
    for i in range(n):
        j = idx[off[i] : off[i + 1]]
        xij = x[i] - x[j]
        xij -= st.period * np.round(xij / np.where(st.period > 0, st.period, 1.0))
        r = np.sqrt((xij * xij).sum(axis=1))
        inside = r < st.radius
        F = sim.kernel.F(r[inside], st.h, d)
        G[i] = np.einsum("k,ka,kb->ab", V[j][inside] * F, xij[inside], v[j][inside] - v[i])
    return G


def test_the_advection_correction_keeps_within_its_momentum_bound():
    on_sim, on = _rates(True)
    _, off = _rates(False)
    m = on.particles["m"][on.free]
    A = on.particles["dv"][on.free] - off.particles["dv"][off.free]
    net = np.abs((m[:, None] * A).sum(axis=0)).max()
    # the rest of the composition conserves momentum pairwise, coincident pairs included
    dv_off = off.particles["dv"][off.free]
    assert (
        np.abs((m[:, None] * dv_off).sum(axis=0)).max() <= 1e-12 * np.abs(m[:, None] * dv_off).sum()
    )
    # the correction does not (measured: its net is 20 % of its sum of |m A|; 3.2e-2 of the
    # whole rate's sum |m a|, 4.4e-2 in the case) ...
    assert net > 1e-6 * np.abs(m[:, None] * A).sum()
    # ... but stays within f U sum m |G| (measured: 4.1 % of the bound)
    G = _velocity_gradients(on_sim, on)
    U = np.sqrt((on.particles["v"][on.free] ** 2).sum(axis=1)).max()
    f = next(e for e in on_sim.equations if e.kind == "particle_shifting").max_fraction
    bound = f * U * (m * np.linalg.norm(G, axis=(1, 2))).sum()
    assert net <= bound
    # and each particle's correction is G_i^T dv_i (so the bound is the right one)
    vs = on.particles["vs"][on.free]
    np.testing.assert_allclose(
        A, np.einsum("iab,ia->ib", G, vs), rtol=1e-9, atol=1e-12 * np.abs(A).max()
    )
