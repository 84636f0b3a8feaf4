r"""Pre-run checks: refuse, before anything is computed or written, what cannot work.

:func:`config_findings` looks at a validated config alone (cheap: no particles, no numba
beyond evaluating the kernel on a small lattice); :func:`simulation_findings` also needs the
set-up :class:`~sphframe.solver.simulation.Simulation` (its particles, constants and first
rates). :func:`run_checks` does both. Each returns a list of :class:`Finding` (severity,
field, message, suggestion) that the CLI prints and the terminal UI can show at the field.
An ``error`` refuses the run (``sphframe run`` exits 2 with nothing written); a ``warning``
is printed and the run goes on.

The checks
----------
``non_finite``
    Every number anywhere in the config must be finite (``t_end = inf`` would never end,
    ``dt = inf`` silently becomes one step of length ``t_end``).
``neighbours``
    On the scene's lattice (spacing :math:`\Delta x`, dimension d) the kernel's support
    :math:`R = \kappa h` must hold at least :data:`MIN_NEIGHBOURS` [d] particles besides the
    particle itself (2 in 1D, 8 in 2D, 18 in 3D: the whole first ring of lattice neighbours,
    diagonals included), and the discrete kernel must be consistent to
    :data:`MAX_CONSISTENCY_ERROR` (10 %):

    .. math:: \Big|\sum_j V_j W_{ij} - 1\Big| \le 0.1, \qquad
              \Big|\sum_j V_j\, x_{ij}\,\partial_x W_{ij} + 1\Big| \le 0.1

    (zeroth- and first-order consistency, Liu & Liu 2003, *Smoothed Particle Hydrodynamics*,
    ch. 3). The cubic spline with ``h_factor = 0.5`` has its support equal to
    :math:`\Delta x`, so no particle has a neighbour at all; with 0.8 it has its 8 neighbours
    but its gradient is 15 % wrong.
``integrator``
    An implicit integrator (``implicit = True``) assembles the composed equations as a
    linear operator: every equation must provide
    :meth:`~sphframe.interfaces.Equation.linear_operator` (``Equation.is_linear()``).
``dt``
    A fixed dt with an explicit integrator must not exceed the explicit limit of the
    composition: the limits the equations report (``Equation.dt_limits``) evaluated on the
    set-up state (first rates computed) with the coefficients of the adaptive policy's
    defaults (:class:`~sphframe.config.models.AdaptiveTimeStep`). Where every equation is linear
    (provides ``linear_operator``), :math:`\dot T = A T + b`, the exact bound is known and used
    instead: an explicit integrator whose stability region contains the real interval
    :math:`[-\beta, 0]` (:math:`\beta` = 2 for forward Euler and every first-party explicit
    integrator; an integrator declares its own ``Integrator.real_stability_bound``) is stable iff
    :math:`\Delta t \le \beta/\rho(A_{ff})`, :math:`\rho` the spectral radius over the free
    particles (computed with ARPACK; Gershgorin's :math:`\max_i\sum_j|A_{ij}|` where that
    fails). Above :data:`EXACT_BELOW` free particles :math:`\rho` is bracketed instead (ARPACK
    takes tens of seconds there): a dt below :math:`\beta` / Gershgorin's bound passes, one
    above :math:`\beta` / a Rayleigh quotient (a lower bound of :math:`\rho` for a symmetric
    operator) is refused, one in between gets a warning. Above :math:`1/\max_i |A_{ii}|` the
    scheme stays stable but no longer keeps the maximum principle (a warning).
``memory``
    The run's estimated memory (:mod:`sphframe.solver.memory`: bytes a particle from the
    dimension and the neighbours on the lattice, times the scene's particle count, counted
    before anything is built) must fit in the free memory: an error naming the largest value
    of the scene's resolution field that fits, a warning above half of it.
``sound_speed``
    Weakly compressible SPH needs :math:`c_0 \ge 10 U` (Monaghan 1994, J. Comput. Phys. 110,
    399): a warning below. The expected speed U is the largest of the initial speeds and,
    for an acceleration :math:`a` (gravity plus body force) over a fluid of depth H along it,
    the long-wave speed :math:`\sqrt{a H}`, capped by the viscous channel speed
    :math:`a H^2 / 8\nu`. A scene may give its own (``Scene.velocity_scale()``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphframe.errors import ConfigError

#: fewest neighbours (self excluded) in the kernel support on the scene's lattice, by dimension
MIN_NEIGHBOURS = {1: 2, 2: 8, 3: 18}
#: largest allowed zeroth/first-order consistency error of the kernel on the lattice
MAX_CONSISTENCY_ERROR = 0.1
#: warn when c0 is below this many times the expected speed
SOUND_SPEED_FACTOR = 10.0


@dataclass(frozen=True)
class Finding:
    """One result of a pre-run check."""

    severity: str  # "error" (refuses the run) or "warning"
    field: str  # dotted config path, e.g. "time_step.dt"
    message: str  # names the value and the bound
    suggestion: str = ""
    check: str = ""  # which check produced it

    def line(self) -> str:
        tail = f"; {self.suggestion}" if self.suggestion else ""
        return f"{self.field}: {self.message}{tail}"


class CheckFailed(ConfigError):
    """The pre-run checks refused the run; ``findings`` holds every finding."""

    def __init__(self, findings: list[Finding]):
        self.findings = findings
        super().__init__([f.line() for f in findings if f.severity == "error"])


def errors(findings: Iterable[Finding]) -> list[Finding]:
    return [f for f in findings if f.severity == "error"]


def raise_on_errors(findings: list[Finding]) -> None:
    if errors(findings):
        raise CheckFailed(findings)


# ---- config alone ---------------------------------------------------------------------------
def _walk(obj: Any, path: str) -> Iterable[tuple[str, float]]:
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _walk(v, f"{path}[{i}]")
    elif isinstance(obj, np.ndarray):
        for i, v in enumerate(obj.ravel().tolist()):
            yield from _walk(v, f"{path}[{i}]")
    elif isinstance(obj, (float, np.floating)) and not isinstance(obj, bool):
        yield path, float(obj)


def check_finite(cfg: Any) -> list[Finding]:
    out = []
    data = cfg.model_dump() if hasattr(cfg, "model_dump") else cfg
    for path, value in _walk(data, ""):
        if not math.isfinite(value):
            out.append(
                Finding(
                    "error",
                    path,
                    f"{value!r} is not a finite number",
                    "every number in a config must be finite",
                    "non_finite",
                )
            )
    return out


def lattice_neighbours(kernel: Any, dim: int) -> tuple[int, float, float]:
    """(neighbours in the support, zeroth-order error, first-order error) of ``kernel`` on the
    unit lattice of dimension ``dim`` (spacing 1, h = h_factor, volume 1 per particle)."""
    h = float(kernel.h_factor)
    radius = kernel.radius(h)
    m = int(math.ceil(radius)) + 1
    g = np.arange(-m, m + 1, dtype=float)
    pts = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)
    r = np.sqrt((pts * pts).sum(axis=1))
    inside = r < radius * (1.0 - 1e-12)
    count = int(inside.sum()) - 1
    w = kernel.W(r, h, dim)
    f = kernel.F(r, h, dim)  # dW/dr / r: grad_i W = F x_ij
    zeroth = abs(float(w.sum()) - 1.0)
    first = abs(float((f * pts[:, 0] * pts[:, 0]).sum()) + 1.0)
    return count, zeroth, first


def check_neighbours(cfg: Any) -> list[Finding]:
    kernel = getattr(cfg, "kernel", None)
    if kernel is None:
        return []
    dim = int(cfg.scene.dim)
    try:
        count, zeroth, first = lattice_neighbours(kernel, dim)
    except ValueError:
        return []  # no form in this dimension: config validation reports it
    need = MIN_NEIGHBOURS.get(dim, 2 * dim)
    hf = kernel.h_factor
    where = (
        f"kernel {kernel.kind!r} with h_factor = {hf:g} (support R = {kernel.support * hf:g} dx)"
    )
    # the smallest h_factor that satisfies both rules, for the suggestion
    fix = _smallest_h_factor(kernel, dim)
    hint = f"use h_factor >= {fix:g}" if fix else "use a larger h_factor"
    if count < need:
        return [
            Finding(
                "error",
                "kernel.h_factor",
                f"{where} has {count} neighbours per particle on the {dim}D lattice; "
                f"at least {need} are needed in {dim}D",
                hint,
                "neighbours",
            )
        ]
    worst = max(zeroth, first)
    if worst > MAX_CONSISTENCY_ERROR:
        which = "sum V W = 1" if zeroth >= first else "sum V x dW/dx = -1"
        return [
            Finding(
                "error",
                "kernel.h_factor",
                f"{where}: with {count} neighbours the discrete kernel misses {which} "
                f"by {worst:.0%} (at most {MAX_CONSISTENCY_ERROR:.0%})",
                hint,
                "neighbours",
            )
        ]
    return []


def _smallest_h_factor(kernel: Any, dim: int) -> float | None:
    need = MIN_NEIGHBOURS.get(dim, 2 * dim)
    for k in range(1, 400):
        hf = round(0.05 * k, 2)
        if hf > 10:
            return None
        trial = kernel.model_copy(update={"h_factor": hf})
        count, z, f = lattice_neighbours(trial, dim)
        if count >= need and max(z, f) <= MAX_CONSISTENCY_ERROR:
            return hf
    return None


def check_integrator(cfg: Any) -> list[Finding]:
    integ = getattr(cfg, "integrator", None)
    eqs = list(getattr(cfg, "equations", []) or [])
    if integ is None or not integ.implicit:
        return []
    nonlinear = [e.kind for e in eqs if not e.is_linear()]
    if not nonlinear and eqs:
        return []
    what = ", ".join(map(repr, nonlinear)) or "no equation"
    return [
        Finding(
            "error",
            "integrator.kind",
            f"{integ.kind!r} is implicit and solves linear equations only; "
            f"{what} {'is' if len(nonlinear) == 1 else 'are'} not linear "
            f"(no linear_operator)",
            "use an explicit integrator (kdk, symplectic_euler, predictor_corrector, euler)",
            "integrator",
        )
    ]


def config_findings(cfg: Any) -> list[Finding]:
    """The checks that need only the validated config."""
    return [*check_finite(cfg), *check_neighbours(cfg), *check_integrator(cfg)]


# ---- on a set-up simulation -----------------------------------------------------------------
@dataclass
class ExplicitLimit:
    """The explicit time-step limit of a composition on its set-up state."""

    dt: float  # the largest stable dt
    criterion: str  # which limit sets it
    limits: dict[str, float]  # every criterion limit (adaptive defaults' coefficients)
    exact: float | None = None  # beta / rho(A) for linear compositions
    monotone: float | None = None  # 1 / max|A_ii| (maximum principle kept below it)
    #: above this the scheme is certainly unstable (= dt where rho was computed exactly)
    unstable_above: float | None = None

    def describe(self) -> str:
        crit = ", ".join(
            f"{k} {v:.4g} s" for k, v in sorted(self.limits.items(), key=lambda kv: kv[1])
        )
        if self.exact is not None:
            return (
                f"{self.dt:.4g} s (exact bound 2/rho(A) of the linear operator; "
                f"the adaptive criteria give {crit or 'none'})"
            )
        if self.criterion == "gershgorin":
            return (
                f"{self.dt:.4g} s (2 / Gershgorin's bound of rho(A), a sufficient "
                f"condition; certainly unstable above {self.unstable_above:.4g} s; the "
                f"adaptive criteria give {crit or 'none'})"
            )
        return f"{self.dt:.4g} s ({self.criterion}; adaptive criteria: {crit})"


def _criterion_limits(sim: Any) -> dict[str, float]:
    """Every named stability limit of the composition; for a fixed step the solver state
    carries the adaptive policy's default coefficients (:class:`TimeStepPolicy`)."""
    return sim.time_step.limits(sim.state)


#: above this many free particles the spectral radius is bracketed, not computed (ARPACK's
#: time grows fast: 0.1 s at 2,401 free particles, 1 s at 9,801, 20 s at 39,601)
EXACT_BELOW = 5000


def _linear_bounds(sim: Any) -> tuple[float, float, float] | None:
    """(lower bound, upper bound of the spectral radius, max |A_ii|) of the free-particle
    operator of a linear composition; the bounds are equal where rho was computed."""
    st = sim.state
    eqs = sim.equations
    if not eqs or not all(e.is_linear() for e in eqs):
        return None
    import scipy.sparse as sp

    parts = []
    for e in eqs:
        operator = e.linear_operator(st)
        assert operator is not None, "only linear equations are summed"
        parts.append(sp.csr_matrix(operator[0]))
    A = sum(parts[1:], parts[0])
    free = np.zeros(st.particles.n, dtype=bool)
    free[st.free] = True
    Aff = A[free][:, free].tocsr()
    n = Aff.shape[0]
    if n == 0:
        return None
    diag = float(np.abs(Aff.diagonal()).max())
    gersh = float(np.abs(Aff).sum(axis=1).max())  # Gershgorin: rho <= max row sum
    if 2 < n <= EXACT_BELOW:
        try:
            from scipy.sparse.linalg import eigs

            lam = eigs(Aff, k=1, which="LM", return_eigenvectors=False, tol=1e-8, maxiter=5000)
            rho = float(np.abs(lam).max())
            return rho, rho, diag
        except Exception:  # noqa: BLE001 - ARPACK did not converge: bracket it instead
            pass
    low = 0.0
    if abs(Aff - Aff.T).max() <= 1e-12 * max(gersh, 1e-300):
        # symmetric: a Rayleigh quotient never exceeds rho in magnitude (a lower bound)
        v = np.random.default_rng(0).standard_normal(n)
        for _ in range(200):
            w = Aff @ v
            low = max(low, abs(float(v @ w)) / float(v @ v))
            v = w / np.linalg.norm(w)
    return low, gersh, diag


def explicit_limit(sim: Any) -> ExplicitLimit | None:
    """The largest stable fixed dt of an explicit composition (None: no limit applies).

    Computes the first rates if they are not there yet (the force limit needs them); the
    first step then reuses them. For a large linear composition (more than
    :data:`EXACT_BELOW` free particles) ``dt`` is the safe Gershgorin bound and
    ``unstable_above`` the bound from a Rayleigh-quotient estimate of rho, above which the
    scheme is certainly unstable.
    """
    st = sim.setup()
    if sim.integrator.implicit:
        return None
    if not st.rates_valid:
        sim.compute_rates()
    limits = _criterion_limits(sim)
    lin = _linear_bounds(sim)
    if lin is not None:
        low, high, diag = lin
        beta = float(sim.integrator.real_stability_bound)
        if high > 0:
            lim = ExplicitLimit(
                dt=beta / high,
                criterion="exact" if low == high else "gershgorin",
                limits=limits,
                exact=beta / high if low == high else None,
                monotone=1.0 / diag if diag > 0 else None,
            )
            lim.unstable_above = beta / low if low > 0 else math.inf
            return lim
    if not limits:
        return None
    name = min(limits, key=limits.__getitem__)
    return ExplicitLimit(dt=limits[name], criterion=name, limits=limits)


#: most steps a fixed dt may ask for: 10^8 steps of the smallest scene take about a day
MAX_FIXED_STEPS = 1e8


def check_steps(sim: Any) -> list[Finding]:
    """A fixed dt that would take more than :data:`MAX_FIXED_STEPS` steps to ``t_end`` (a
    dt of 1e-300 s would never end: the run is refused, not left to spin)."""
    ts = sim.time_step.config
    if ts.kind != "fixed":
        return []
    steps = float(sim.t_end) / float(ts.dt)
    if steps <= MAX_FIXED_STEPS:
        return []
    return [
        Finding(
            "error",
            "time_step.dt",
            f"dt = {float(ts.dt):.3g} s takes {steps:.3g} steps to t_end = {float(sim.t_end):.6g}"
            f" s, more than {MAX_FIXED_STEPS:.0e}",
            "raise dt or use time_step.kind = 'adaptive'",
            check="dt",
        )
    ]


def check_dt(sim: Any) -> list[Finding]:
    ts = sim.time_step.config
    if ts.kind != "fixed" or sim.integrator.implicit:
        return []
    lim = sim.find_explicit_limit()  # kept on the simulation for the guard's diagnosis
    if lim is None:
        return []
    dt = float(ts.dt)
    alternatives = ["time_step.kind = 'adaptive'"]
    if sim.equations and all(e.is_linear() for e in sim.equations):
        alternatives.append(
            "an implicit integrator (integrator.kind = 'backward_euler' or "
            "'crank_nicolson'), stable at any dt"
        )
    alternatives.insert(0, f"time_step.dt <= {_round_down(lim.dt):.3g}")
    hard = lim.unstable_above if lim.criterion == "gershgorin" else lim.dt
    if lim.criterion == "gershgorin" and lim.dt * (1.0 + 1e-9) < dt <= hard:
        return [
            Finding(
                "warning",
                "time_step.dt",
                f"{dt:g} s is above the guaranteed explicit limit {lim.describe()}; it "
                f"may be unstable",
                "use " + ", or ".join(alternatives),
                "dt",
            )
        ]
    if dt > hard * (1.0 + 1e-9):
        return [
            Finding(
                "error",
                "time_step.dt",
                f"{dt:g} s is {dt / lim.dt:.3g} x the explicit stability limit of "
                f"this composition (integrator {sim.integrator.kind!r}): the largest "
                f"stable dt is {lim.describe()}",
                "use " + ", or ".join(alternatives),
                "dt",
            )
        ]
    if lim.monotone is not None and dt > lim.monotone * (1.0 + 1e-9):
        return [
            Finding(
                "warning",
                "time_step.dt",
                f"{dt:g} s is stable (limit {lim.dt:.4g} s) but above "
                f"1/max|A_ii| = {lim.monotone:.4g} s, where the maximum principle "
                f"can fail (overshoots)",
                f"time_step.dt <= {_round_down(lim.monotone):.3g} keeps it",
                "dt",
            )
        ]
    return []


def _round_down(x: float) -> float:
    """x rounded down to three significant digits (a dt the user can type and that is safe)."""
    if x <= 0 or not math.isfinite(x):
        return x
    e = math.floor(math.log10(x)) - 2
    return math.floor(x / 10**e) * 10**e


def velocity_scale(sim: Any) -> float:
    """The expected speed U of the flow (see the module docstring)."""
    scene, st = sim.scene, sim.state
    own = scene.velocity_scale()
    if own is not None:
        return float(own)
    p, f = st.particles, st.free
    u = 0.0
    if "v" in p.fields and st.n_free:
        v = p["v"][f]
        u = float(np.sqrt((v * v).sum(axis=1).max()))
    acc = np.zeros(st.dim)
    for key in ("g", "body_force"):
        if key in st.constants:
            acc = acc + np.asarray(st.constants[key], dtype=float).reshape(-1)[: st.dim]
    a = float(np.linalg.norm(acc))
    if a > 0 and st.n_free:
        x = p["x"][f] @ (acc / a)
        depth = float(x.max() - x.min()) + st.dx
        ug = math.sqrt(a * depth)
        nu = float(st.constants.get("nu", 0.0) or 0.0)
        if nu > 0:
            ug = min(ug, a * depth * depth / (8.0 * nu))
        u = max(u, ug)
    return u


def check_sound_speed(sim: Any) -> list[Finding]:
    st = sim.state
    if st.eos is None or "c0" not in st.constants:
        return []
    c0 = float(st.constants["c0"])
    u = velocity_scale(sim)
    if u <= 0 or c0 >= SOUND_SPEED_FACTOR * u * (1 - 1e-9):
        return []
    field = "scene.c0_factor" if "c0_factor" in type(sim.scene).model_fields else "scene"
    return [
        Finding(
            "warning",
            field,
            f"sound speed c0 = {c0:.4g} m/s is {c0 / u:.3g} x the expected speed "
            f"{u:.4g} m/s (at least {SOUND_SPEED_FACTOR:g} x keeps density variations "
            f"near 1 %)",
            "raise the sound speed (dt shrinks in proportion)",
            "sound_speed",
        )
    ]


def check_memory(sim: Any, particles: int | None = None) -> list[Finding]:
    """The run's estimated memory (:mod:`sphframe.solver.memory`) against the free memory:
    an error when it does not fit, naming the largest value of the scene's resolution field
    that does; a warning above half. ``particles``: the built count, where the scene cannot
    count its particles before building them (``Scene.particle_count`` is None)."""
    from sphframe.solver import memory

    scene = sim.scene
    ctx = sim.build_context()
    n = scene.particle_count(ctx) if particles is None else particles
    free = memory.available()
    if n is None or free is None:
        return []
    per = memory.bytes_per_particle(scene.dim, lattice_neighbours(sim.kernel, scene.dim)[0])
    need = n * per
    if need <= memory.WARN_FRACTION * free.bytes:
        return []
    name = scene.resolution
    where = f"scene.{name}" if name else "scene"
    value = f"{name} = {getattr(scene, name)}" if name else "the scene"
    message = (
        f"{value} makes {n:,} particles, which need an estimated "
        f"{memory.gib(need)} ({per:.0f} bytes a particle)"
    )
    if need <= free.bytes:
        return [
            Finding(
                "warning",
                where,
                f"{message}: more than half of the {memory.gib(free.bytes)} free {free.limit}",
                check="memory",
            )
        ]
    suggestion = "free memory or raise the limit"
    if name and particles is None:

        def count(r: int) -> int | None:
            other = scene.model_copy(update={name: r})
            return other.particle_count(type(ctx).for_scene(other, ctx.kernel, ctx.eos))

        lo, hi = memory.resolution_bounds(scene, name)
        best = memory.largest_fitting(count, lo, hi, per, memory.FIT_FRACTION * free.bytes)
        if best is not None:
            suggestion = (
                f"the largest scene.{name} that fits (with a "
                f"{1 - memory.FIT_FRACTION:.0%} margin) is {best}; or {suggestion}"
            )
    return [
        Finding(
            "error",
            where,
            f"{message}, more than the {memory.gib(free.bytes)} free {free.limit}",
            suggestion,
            check="memory",
        )
    ]


def simulation_findings(sim: Any) -> list[Finding]:
    """The checks that need the set-up simulation (calls ``sim.setup()``, unless the run
    would not fit in memory: that is found before anything is built)."""
    found = [*check_memory(sim), *check_steps(sim)]
    if errors(found):
        return found
    sim.setup()
    return [*found, *check_dt(sim), *check_sound_speed(sim)]


def run_checks(cfg: Any, sim: Any | None = None) -> list[Finding]:
    """Every pre-run check: the config's, then (if it passed and ``sim`` is given) the
    set-up simulation's."""
    found = config_findings(cfg) if cfg is not None else []
    if sim is not None and not errors(found):
        found += simulation_findings(sim)
    return found
