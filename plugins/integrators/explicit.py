r"""Explicit time integrators.

All of them obtain rates through ``state.compute_rates()`` and update only the free particles
(``state.free``). Positions move with the velocity, :math:`\dot{\mathbf x} = \mathbf v`; every
other integrated field ``f`` has its rate ``d f`` (``dv``, ``drho``, ``dT``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from sphframe.interfaces import Integrator


def _fields(state, with_x: bool):
    return [(f, r) for f, r in state.integrated if with_x or f != "x"]


def _save(state, pairs, tag: str) -> dict:
    """The free rows of each field of ``pairs``, copied into the state's work arrays (which
    follow the particles if a neighbour rebuild re-sorts them)."""
    from sphframe.solver._update_loops import rows

    p, s = state.particles, state.free
    out = {}
    for f, _ in pairs:
        cur = rows(p[f])[s]
        out[f] = buf = state.buffer(f"{tag}.{f}", cur)
        np.copyto(buf, cur)
    return out


def _advance(state, pairs, dt: float, base=None) -> None:
    """f <- (base or f) + dt * rate for each pair, on the free particles, one compiled pass
    per field (:mod:`sphframe.solver._update_loops`).

    Positions drift with the velocity plus, where an equation provides it (particle
    shifting), the transport-velocity correction ``vs``: :math:`\\dot{\\mathbf x} =
    \\mathbf v + \\delta\\mathbf v`.
    """
    from sphframe.solver._update_loops import axpy, drift, drift_shifted, rows

    p, s = state.particles, state.free
    i0, i1 = s.start, s.stop
    for f, r in pairs:
        out = rows(p[f])
        if f == "x" and "vs" in p.fields:
            if base is not None:
                np.copyto(out[s], base["x"])
            v = rows(p[r])[s]
            drift_shifted(out, v, rows(p["vs"]), dt, i0, i1)
        elif f == "x" and base is None:
            drift(out, rows(p[r])[s], dt, i0, i1)
        else:
            axpy(out, out[s] if base is None else base[f], rows(p[r]), dt, i0, i1)
    state.rates_valid = False


class Euler(Integrator):
    r"""Forward (explicit) Euler, the lecture's integrator: first order.

    .. math:: f^{n+1} = f^n + \Delta t\, \dot f(f^n), \qquad
              \mathbf x^{n+1} = \mathbf x^n + \Delta t\,\mathbf v^n .
    """

    kind: Literal["euler"] = "euler"

    def step(self, state, dt):
        if not state.rates_valid:
            state.compute_rates()
        pairs = _fields(state, with_x=True)
        # positions first, with the old velocity
        _advance(state, [fr for fr in pairs if fr[0] == "x"], dt)
        _advance(state, [fr for fr in pairs if fr[0] != "x"], dt)
        state.t += dt


class SymplecticEuler(Integrator):
    r"""Symplectic (semi-implicit) Euler: kick with the rates, then drift with the new velocity.

    .. math:: \mathbf v^{n+1} = \mathbf v^n + \Delta t\,\mathbf a^n,\qquad
              \mathbf x^{n+1} = \mathbf x^n + \Delta t\,\mathbf v^{n+1}.
    """

    kind: Literal["symplectic_euler"] = "symplectic_euler"

    def step(self, state, dt):
        if not state.rates_valid:
            state.compute_rates()
        _advance(state, _fields(state, with_x=False), dt)
        if state.moves:
            _advance(state, [("x", "v")], dt)
        state.t += dt


class KickDriftKick(Integrator):
    r"""Leapfrog in kick-drift-kick form (velocity Verlet), second order, one rate
    evaluation per step (the rates at the end of a step start the next one).

    .. math:: f^{n+1/2} = f^n + \tfrac{\Delta t}{2}\dot f^n,\quad
              \mathbf x^{n+1} = \mathbf x^n + \Delta t\,\mathbf v^{n+1/2},\quad
              f^{n+1} = f^{n+1/2} + \tfrac{\Delta t}{2}\dot f^{n+1}

    where :math:`\dot f^{n+1}` is evaluated at :math:`\mathbf x^{n+1}` with the other fields
    (velocity, density) *predicted* to the full step, :math:`\tilde f^{n+1} = f^n + \Delta t
    \dot f^n` (as Gadget-2 predicts velocities for its hydrodynamic forces: Springel 2005,
    MNRAS 364, 1105, sec. 5; Monaghan 2005, Rep. Prog. Phys. 68, 1703, sec. 8). Evaluating
    them with the half-step values instead makes the pressure lag the positions by half a step
    when the density is integrated (continuity): acoustic modes then grow at the usual
    :math:`C_a = 0.125` (a resting water column blew up within 0.3 s).
    """

    kind: Literal["kdk"] = "kdk"

    def step(self, state, dt):
        from sphframe.solver._update_loops import drift, drift_shifted, kick_save_predict, rows

        if not state.rates_valid:
            state.compute_rates()
        p, s = state.particles, state.free
        kick = _fields(state, with_x=False)
        half = {}
        for f, r in kick:  # half-step values saved, the fields predicted to t + dt
            cur = rows(p[f])
            half[f] = state.buffer(f"kdk.{f}", cur[s])
            kick_save_predict(cur, rows(p[r]), half[f], 0.5 * dt, s.start, s.stop)
        if state.moves:  # x^{n+1} = x^n + dt v^{n+1/2}
            x = rows(p["x"])
            if "vs" in p.fields:
                drift_shifted(x, half["v"], rows(p["vs"]), dt, s.start, s.stop)
            else:
                drift(x, half["v"], dt, s.start, s.stop)
        state.rates_valid = False
        state.t += dt
        state.compute_rates()  # may re-sort the particles: `half` follows (state.buffer)
        _advance(state, kick, 0.5 * dt, base=half)
        state.rates_valid = True  # first-same-as-last: reuse these rates next step


class PredictorCorrector(Integrator):
    r"""Predictor-corrector (explicit midpoint, Monaghan 1989 form), second order, two rate
    evaluations per step.

    .. math:: f^{*} = f^n + \tfrac{\Delta t}{2}\dot f(f^n),\qquad
              f^{n+1} = f^n + \Delta t\,\dot f(f^{*}).
    """

    kind: Literal["predictor_corrector"] = "predictor_corrector"

    def step(self, state, dt):
        if not state.rates_valid:
            state.compute_rates()
        pairs = _fields(state, with_x=True)
        base = _save(state, pairs, "pc")
        _advance(state, [fr for fr in pairs if fr[0] == "x"], 0.5 * dt)
        _advance(state, [fr for fr in pairs if fr[0] != "x"], 0.5 * dt)
        state.t += 0.5 * dt
        state.compute_rates()
        _advance(state, [fr for fr in pairs if fr[0] == "x"], dt, base)
        _advance(state, [fr for fr in pairs if fr[0] != "x"], dt, base)
        state.t += 0.5 * dt
