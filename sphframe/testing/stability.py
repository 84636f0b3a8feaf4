r"""The stiff-and-extreme suite: ``sphframe check stability`` and the tests run the same cases.

Each :class:`Case` says what is expected and runs a small problem (tiny n, short t_end: the
suite takes well under a minute); :func:`run_case` turns whatever happens into an
:class:`Outcome`, so no case can end in an uncaught exception, and every case checks that its
final state is finite (no silent NaN). The cases:

* ``diffusion[KERNEL-F]``: forward Euler on the diffusion scene at F = 0.5, 0.9, 1.1, 2 times
  the exact explicit limit :math:`2/\rho(A)` (:mod:`sphframe.solver.checks`), for every kernel:
  stable below (the solution stays in [0, T_b]); refused by the pre-run check above, and, run
  anyway, stopped by the guard (maximum principle) before t_end.
* ``implicit[INTEGRATOR]``: backward Euler and Crank-Nicolson at 100 times the explicit limit:
  stable, and the steady state within 1 % (of :math:`T_b`) of the steady state of the same
  discrete operator, :math:`A_{ff} T_f = -A_{fc} T_c`.
* ``lucy_default_dt``: Lucy's kernel (support h) on the dam break with the default adaptive
  dt, whose limits are written for the support radius: stable, no wall crossing.
* ``poiseuille_Re0.01``: the Poiseuille channel at :math:`Re = u_{max}L/\nu \approx 0.01`
  (viscosity-dominated; the viscous limit sets dt): stable, profile within 5 % of the series.
* ``stiff_eos``: the dam break with :math:`c_0` = 10, 30 and 100 times the free-fall speed,
  the artificial viscosity and delta-SPH scaled by :math:`1/c_0` (both are proportional to
  :math:`c_0 h`, so that their physical size stays the same): only dt shrinks (about tenfold,
  acoustic limit), and the fluid's centre of mass converges (it moves less from 30 to 100
  than from 10 to 30, and less than 1 % of a in all).
* ``coincident``: two particles at the same point and two :math:`10^{-9}\Delta x` apart in a
  periodic box: every rate finite, and the pair forces equal and opposite
  (:math:`\sum_i m_i \dot{\mathbf v}_i = 0` to round-off).
* ``ballistic``: one isolated particle under gravity with the kick-drift-kick integrator:
  :math:`\mathbf x = \mathbf x_0 + \mathbf v_0 t + \mathbf g t^2/2` to round-off.
* ``fast_particle``: a particle fast enough to cross the tank in one step: stopped by the
  guard at the initial state (speed above :math:`c_0`), nothing stepped.
* ``disordered``: the dam break with every fluid particle displaced randomly by up to 0.3
  :math:`\Delta x`: runs stably (delta-SPH and artificial viscosity absorb the noise).
* ``h_small`` / ``h_large``: ``h_factor`` 0.5 (refused: no neighbours) and 4 (about 150
  neighbours per particle: stable) with the cubic spline on diffusion.
* ``dam_break[KERNEL]``: every kernel on a short dam break: stable, no wall crossing, volume
  conserved within 1 %.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from sphframe.errors import ConfigError

FACTORS = (0.5, 0.9, 1.1, 2.0)


@dataclass
class Outcome:
    passed: bool
    text: str


@dataclass
class Case:
    name: str
    expected: str
    run: Callable[[], Outcome]


# ---- helpers --------------------------------------------------------------------------------
def _sim(cfg: dict[str, Any]):
    from sphframe.solver.simulation import Simulation

    return Simulation.from_config(cfg)


def _finite(sim) -> bool:
    return all(np.isfinite(a).all() for a in sim.state.particles.fields.values())


def _kernels() -> list[str]:
    from sphframe import registry

    return [
        k
        for k in registry.available("kernels")
        if 2 in getattr(registry.get("kernels", k), "dimensions", (2,))
    ]


def _diffusion_cfg(kernel: str, n: int = 10, **scene) -> dict[str, Any]:
    return {
        "scene": {"kind": "diffusion", "n": n, "steady_tol": 0, "report_times": [], **scene},
        "kernel": {"kind": kernel},
    }


def _exact_limit(kernel: str) -> float:
    from sphframe.solver.checks import explicit_limit

    limit = explicit_limit(_sim(_diffusion_cfg(kernel)))
    assert limit is not None and limit.exact is not None, "explicit and small: an exact limit"
    return limit.exact


# ---- the cases ------------------------------------------------------------------------------
def _explicit_diffusion(kernel: str, factor: float) -> Outcome:
    from sphframe.errors import SimulationUnstable
    from sphframe.solver.checks import CheckFailed

    limit = _exact_limit(kernel)
    dt = factor * limit
    steps = 300
    cfg = _diffusion_cfg(kernel, t_end=steps * dt)
    cfg["time_step"] = {"kind": "fixed", "dt": dt}
    sim = _sim(cfg)
    if factor < 1:
        sim.run()
        T = sim.state.particles["T"]
        ok = _finite(sim) and T.min() >= -1.0 and T.max() <= 101.0
        return Outcome(ok, f"stable: {sim.state.step} steps, T in [{T.min():.3g}, {T.max():.4g}] K")
    try:
        sim.run()
        return Outcome(False, "not refused by the pre-run check")
    except CheckFailed as exc:
        refused = "explicit stability limit" in str(exc)
    sim = _sim(cfg)
    try:
        sim.run(check=False)
        return Outcome(False, f"refused, but run anyway it was not caught in {steps} steps")
    except SimulationUnstable as exc:
        return Outcome(
            refused,
            f"refused; run anyway, caught at step {exc.step} ({exc.what.split(' left')[0]})",
        )


def _implicit(integrator: str) -> Outcome:
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    limit = _exact_limit("cubic_spline")
    dt = 100 * limit
    cfg = _diffusion_cfg("cubic_spline", t_end=400 * dt)
    cfg["integrator"] = {"kind": integrator}
    cfg["time_step"] = {"kind": "fixed", "dt": dt}
    sim = _sim(cfg)
    sim.run()
    st = sim.state
    A = sp.csr_matrix(sim.equations[0].linear_operator(st)[0])
    free = np.zeros(st.particles.n, bool)
    free[st.free] = True
    T = st.particles["T"]
    steady = spsolve(A[free][:, free].tocsc(), -(A[free][:, ~free] @ T[~free]))
    err = float(np.abs(T[free] - steady).max()) / sim.scene.T_bottom
    ok = _finite(sim) and err < 0.01
    return Outcome(
        ok,
        f"stable at dt = {dt:.3g} s (100 x {limit:.3g} s); steady state off "
        f"by {err:.1e} T_b after {st.step} steps",
    )


def _dam(kernel: str = "cubic_spline", T_end: float = 1.0, **scene) -> dict[str, Any]:
    return {
        "scene": {"kind": "dam_break", "n": 10, "T_end": T_end, **scene},
        "kernel": {"kind": kernel},
    }


def _dam_ok(sim, result) -> tuple[bool, str]:
    e = result.errors
    ok = (
        _finite(sim)
        and e["wall_crossings"] == 0
        and abs(e["volume_change"]) < 0.01
        and result.t >= sim.t_end * (1 - 1e-9)
    )
    return ok, (
        f"stable: {result.steps} steps to T = {result.t / sim.scene.time_unit:.2g}, "
        f"{int(e['wall_crossings'])} wall crossings, volume {e['volume_change']:+.2%}"
    )


def _dam_kernel(kernel: str) -> Outcome:
    sim = _sim(_dam(kernel))
    return Outcome(*_dam_ok(sim, sim.run()))


def _lucy_default() -> Outcome:
    sim = _sim(_dam("lucy_quartic"))
    ok, text = _dam_ok(sim, sim.run())
    lim = sim.result().dt_limits
    return Outcome(ok, f"{text}; dt set by {', '.join(sorted(lim))}")


def _poiseuille() -> Outcome:
    cfg = {"scene": {"kind": "poiseuille", "n": 10, "t_end": 0.1, "report_times": [0.1]}}
    sim = _sim(cfg)
    sc = sim.scene
    re = sc.u_max * sc.L / sc.nu
    r = sim.run()
    errs = {k: v for k, v in r.errors.items() if "0.1" in k and "Linf" in k}
    worst = max(errs.values()) if errs else math.nan
    limits = sorted(r.dt_limits)
    ok = _finite(sim) and worst < 0.05 and "viscous" in limits
    return Outcome(
        ok,
        f"Re = {re:.3g}; stable, dt set by {', '.join(limits)}; profile error "
        f"{worst:.2%} at t = 0.1 s",
    )


def _stiff_eos() -> Outcome:
    """c0_factor 10, 30, 100 with the artificial dissipation held at the same physical size
    (Monaghan's viscosity and delta-SPH scale with c0 h: alpha and delta scale with 1/c0).

    The acoustic coefficient is held at 0.125, not the dam break's default 0.25: with the
    dissipation scaled down by 1/c0 the c0 = 100 run blows up at 0.25 (the guard stops it at
    step 910, density 0.48 rho0) and does not converge at 0.2 (its centre of mass moves 1.2 a):
    an almost undamped, very stiff fluid needs the smaller acoustic coefficient."""
    runs = {}
    for c in (10.0, 30.0, 100.0):
        s = 10.0 / c
        cfg = _dam(T_end=1.0, c0_factor=c)
        cfg["time_step"] = {"kind": "adaptive", "cfl": 0.125, "force": 0.125}
        cfg["equations"] = [
            {"kind": "continuity", "form": 3},
            {"kind": "delta_sph", "delta": 0.1 * s, "hydrostatic_correction": True},
            {"kind": "tait", "gamma": 7.0},
            {"kind": "momentum", "viscosity": True, "gravity": True, "wall_suction": False},
            {"kind": "artificial_viscosity", "alpha": 0.05 * s},
        ]
        sim = _sim(cfg)
        r = sim.run()
        st = sim.state
        runs[c] = (sim, r, st.particles["x"][st.free].mean(axis=0) / sim.scene.a)
    (s10, r10, c10), (s30, r30, c30), (s100, r100, c100) = runs.values()
    ratio = r10.dt_min / r100.dt_min
    d_coarse = float(np.abs(c30 - c10).max())
    d_fine = float(np.abs(c100 - c30).max())
    ok = (
        _finite(s100)
        and 8 < ratio < 12.5
        and set(r100.dt_limits) <= {"acoustic", "t_end"}
        and d_fine < d_coarse
        and float(np.abs(c100 - c10).max()) < 0.01
    )
    return Outcome(
        ok,
        f"dt {ratio:.3g} x smaller ({'/'.join(sorted(r100.dt_limits))}); centre "
        f"of mass moves {d_coarse:.2g} a from c0 10 to 30, {d_fine:.2g} a from "
        f"30 to 100 (converging)",
    )


def _coincident() -> Outcome:
    # the pair terms of weakly compressible SPH (particle shifting's advection correction is
    # not pairwise antisymmetric, so it is left out of this momentum check)
    sim = _sim(
        {
            "scene": {"kind": "taylor_green", "n": 8, "t_end": 0.01},
            "equations": [
                {"kind": "continuity"},
                {"kind": "delta_sph"},
                {"kind": "linear_eos"},
                {"kind": "momentum"},
                {"kind": "artificial_viscosity"},
            ],
        }
    )
    st = sim.setup()
    x = st.particles["x"]
    x[1] = x[0]  # coincident
    x[3] = x[2] + 1e-9 * st.dx  # near-coincident
    # the list was built from the original positions: rebuild it
    radius = st.radius * (1.0 + sim.neighbour_search.skin)
    st.nl = sim.neighbour_search.build(x, radius, st.period, st.lo)
    sim.compute_rates()
    p = st.particles
    dv = p["dv"][st.free]
    m = p["m"][st.free]
    finite = all(np.isfinite(p[k]).all() for k in ("dv", "drho") if k in p.fields)
    total = np.abs((m[:, None] * dv).sum(axis=0)).max()
    scale = np.abs(m[:, None] * dv).sum()
    ok = finite and total <= 1e-12 * scale
    return Outcome(ok, f"rates finite; |sum m a| / sum |m a| = {total / scale:.1e}")


def _ballistic() -> Outcome:
    from pydantic import Field

    from sphframe.config.models import AdaptiveTimeStep
    from sphframe.data.particles import ParticleSet
    from sphframe.interfaces import Scene
    from sphframe.solver.simulation import Simulation
    from sphframe_plugins.equations.continuity import Continuity
    from sphframe_plugins.equations.eos import Tait
    from sphframe_plugins.equations.momentum import Momentum
    from sphframe_plugins.integrators.explicit import KickDriftKick
    from sphframe_plugins.kernels.cubic_spline import CubicSpline
    from sphframe_plugins.neighbour_search.all_pairs import AllPairs

    class Ballistic(Scene):
        """One isolated particle under gravity (stability suite)."""

        kind: Literal["ballistic_probe"] = "ballistic_probe"
        sections: ClassVar[tuple[str, ...]] = ()
        t_end: float = Field(0.5, gt=0)

        def defaults(self):
            return {}

        def spacing(self):
            return 0.01

        def box(self):
            return np.array([-10.0, -10.0]), np.array([10.0, 10.0])

        def constants(self):
            return {"rho0": 1000.0, "c0": 50.0, "g": [0.0, -9.81], "nu": 0.0}

        def build(self, ctx):
            return ParticleSet.from_groups(
                2,
                {
                    "fluid": {
                        "x": np.array([[0.1, 0.2]]),
                        "v": np.array([[1.0, 2.0]]),
                        "m": np.array([0.1]),
                        "rho": np.array([1000.0]),
                        "p": np.zeros(1),
                    }
                },
            )

        def errors(self, state, record=None):
            return {}

    sim = Simulation(
        Ballistic(),
        kernel=CubicSpline(),
        neighbour_search=AllPairs(),
        equations=[Continuity(), Tait(), Momentum(viscosity=False)],
        integrator=KickDriftKick(),
        time_step=AdaptiveTimeStep(dt_max=1e-3),
    )
    r = sim.run()
    assert sim.state is not None, "run() sets it up"
    t = sim.state.t
    exact = np.array([0.1 + 1.0 * t, 0.2 + 2.0 * t - 0.5 * 9.81 * t * t])
    vexact = np.array([1.0, 2.0 - 9.81 * t])
    x, v = sim.state.particles["x"][0], sim.state.particles["v"][0]
    err = max(
        np.abs(x - exact).max() / np.abs(exact).max(),
        np.abs(v - vexact).max() / np.abs(vexact).max(),
    )
    ok = _finite(sim) and err < 1e-12 and r.steps > 100
    return Outcome(ok, f"{r.steps} steps: relative error of x and v {err:.1e}")


def _fast_particle() -> Outcome:
    from sphframe.errors import SimulationUnstable

    sim = _sim(_dam(T_end=0.2, n=6))
    st = sim.setup()
    L = float(sim.scene.box()[1][0])
    st.particles["v"][st.free.start] = [L / 1e-4, 0.0]  # crosses the tank in 1e-4 s
    try:
        sim.run()
        return Outcome(False, "ran: the fast particle was not stopped")
    except SimulationUnstable as exc:
        ok = exc.step == 0 and "sound speed" in exc.what
        return Outcome(ok, f"caught at step {exc.step}: {exc.what}")


def _disordered() -> Outcome:
    cfg = _dam(T_end=1.0)
    cfg["neighbour_search"] = {"kind": "cell_list", "skin": 0.0}  # rebuilt every evaluation
    sim = _sim(cfg)
    st = sim.setup()
    rng = np.random.default_rng(8)
    f = st.free
    st.particles["x"][f] += rng.uniform(-0.3, 0.3, size=st.particles["x"][f].shape) * st.dx
    ok, text = _dam_ok(sim, sim.run())
    return Outcome(ok, text)


def _h_small() -> Outcome:
    from sphframe.solver.checks import CheckFailed

    cfg = _diffusion_cfg("cubic_spline", t_end=1e-3)
    cfg["kernel"]["h_factor"] = 0.5
    try:
        _sim(cfg).run()
        return Outcome(False, "ran with no neighbours")
    except CheckFailed as exc:
        return Outcome("0 neighbours" in str(exc), "refused: " + str(exc.findings[0].message))


def _h_large() -> Outcome:
    from sphframe.solver.checks import explicit_limit

    cfg = _diffusion_cfg("cubic_spline")
    cfg["kernel"]["h_factor"] = 4.0
    found = explicit_limit(_sim(cfg))
    assert found is not None and found.exact is not None, "explicit and small: an exact limit"
    limit = found.exact
    cfg["scene"]["t_end"] = 100 * 0.5 * limit
    cfg["time_step"] = {"kind": "fixed", "dt": 0.5 * limit}
    sim = _sim(cfg)
    r = sim.run()
    T = sim.state.particles["T"]
    ok = _finite(sim) and T.min() >= -1.0 and T.max() <= 101.0 and r.steps == 100
    nb = int(np.diff(sim.state.nl.offsets).mean())
    return Outcome(
        ok,
        f"stable: {r.steps} steps at 0.5 x its limit {limit:.3g} s, {nb} "
        f"neighbours per particle, T in [{T.min():.3g}, {T.max():.4g}] K",
    )


def cases() -> list[Case]:
    """Every case of the suite, in table order."""
    out: list[Case] = []
    for k in _kernels():
        for f in FACTORS:
            exp = (
                "stable, T in [0, T_b]"
                if f < 1
                else "refused by the check; caught by the guard if run"
            )
            out.append(
                Case(
                    f"diffusion[{k}-{f:g}x]",
                    f"explicit Euler at {f:g} x 2/rho(A): {exp}",
                    functools.partial(_explicit_diffusion, k, f),
                )
            )
    for integ in ("backward_euler", "crank_nicolson"):
        out.append(
            Case(
                f"implicit[{integ}]",
                "100 x the explicit limit: stable, steady state within 1 %",
                functools.partial(_implicit, integ),
            )
        )
    out += [
        Case(
            "lucy_default_dt", "Lucy kernel (support h), default adaptive dt: stable", _lucy_default
        ),
        Case(
            "poiseuille_Re0.01", "Re ~ 0.01: stable, viscous limit, profile within 5 %", _poiseuille
        ),
        Case(
            "stiff_eos",
            "c0 = 100 x v_max: only dt shrinks (~10 x), the result converges",
            _stiff_eos,
        ),
        Case(
            "coincident",
            "coincident / near-coincident particles: finite, equal and opposite forces",
            _coincident,
        ),
        Case("ballistic", "one particle under gravity, kdk: ballistic to round-off", _ballistic),
        Case(
            "fast_particle", "crosses the tank in one step: caught before any step", _fast_particle
        ),
        Case("disordered", "fluid displaced by up to 0.3 dx: stable", _disordered),
        Case("h_small", "h_factor 0.5 (support = dx): refused", _h_small),
        Case("h_large", "h_factor 4: stable", _h_large),
    ]
    for k in _kernels():
        out.append(
            Case(
                f"dam_break[{k}]",
                "stable, no wall crossing, volume within 1 %",
                functools.partial(_dam_kernel, k),
            )
        )
    return out


def run_case(case: Case) -> Outcome:
    """Run one case; an exception is a failed outcome naming it (never raised)."""
    try:
        return case.run()
    except Exception as exc:  # noqa: BLE001 - the suite reports, it does not crash
        return Outcome(False, f"uncaught {type(exc).__name__}: {exc}")


def run_suite(console: Any = None, select: str | None = None) -> bool:
    """Print the suite as a table (case, expected, outcome, pass/fail, time); True if all
    passed."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = console or Console()
    table = Table(title="sphframe check stability", title_justify="left")
    for col in ("case", "expected", "outcome", "result", "time"):
        table.add_column(col, overflow="fold")
    ok = True
    every = cases()
    chosen = [c for c in every if select is None or select in c.name]
    if not chosen:  # a gate that runs nothing must not pass
        raise ConfigError(
            [
                f"--only {select!r}: no stability case's name contains it; the cases are "
                + ", ".join(c.name for c in every)
            ]
        )
    with console.status("running the stability suite ...") as status:
        for c in chosen:
            status.update(f"running {c.name} ...")
            t0 = time.perf_counter()
            out = run_case(c)
            ok &= out.passed
            table.add_row(
                escape(c.name),
                escape(c.expected),
                escape(out.text),
                "[green]pass[/]" if out.passed else "[bold red]FAIL[/]",
                f"{time.perf_counter() - t0:.2f} s",
            )
    console.print(table)
    console.print(
        f"{sum(1 for _ in chosen)} cases, "
        + ("all as expected" if ok else "[bold red]some not as expected[/]")
    )
    return ok
