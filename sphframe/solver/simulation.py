"""The Simulation: composes a scene with its kernel, neighbour search, equations, boundaries and
integrator, and runs the loop.

Data flow::

    config --validate--> scene config model --build--> Scene -> ParticleSet
        + Kernel, NeighbourSearch, [Equation...], [Boundary...], Integrator, time-step policy
    --run--> step() ... observers (progress, output, stability guard)
    --end--> RunResult: errors vs reference, wall time, steps, dt history

Only what was composed is computed: fields nobody reads or writes are not allocated, fixed
particles get one neighbour list, and a moving set rebuilds its list only when some particle
has moved more than half the Verlet skin.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

import numpy as np

from ..config import AdaptiveTimeStep, FixedTimeStep, load_config
from ..interfaces import Boundary, Equation, Integrator, Kernel, NeighbourSearch, Scene
from .observers import Observer, SimulationFinished, SimulationUnstable, StabilityGuard
from .state import RATE_OF, SolverState
from .timestep import TimeStepPolicy


@dataclass
class RunResult:
    """What a run reports: its errors against the reference together with its cost."""

    scene: str
    errors: dict[str, float]
    wall_time: float  # seconds spent stepping, first step (compilation) excluded
    startup_time: float  # setup + first step, including numba compilation / cache loading
    steps: int
    t: float
    n_particles: int
    n_free: int
    rate_evaluations: int
    neighbour_builds: int
    dt_min: float
    dt_max: float
    dt_limits: dict[str, int]  # how many steps each limit was active
    dt_history: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    output: str | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def particle_steps_per_second(self) -> float:
        steps = max(self.steps - 1, 0)
        return self.n_particles * steps / self.wall_time if self.wall_time > 0 else math.nan

    def summary(self) -> dict[str, Any]:
        return {
            "scene": self.scene, "errors": self.errors, "wall_time_s": self.wall_time,
            "startup_time_s": self.startup_time, "steps": self.steps, "t_end": self.t,
            "particles": self.n_particles, "free_particles": self.n_free,
            "rate_evaluations": self.rate_evaluations, "neighbour_builds": self.neighbour_builds,
            "dt_min": self.dt_min, "dt_max": self.dt_max, "dt_limits": self.dt_limits,
            "particle_steps_per_s": self.particle_steps_per_second, **self.extras,
        }


class Simulation:
    """A composed simulation. Build it from a config or from plugin objects::

        sim = Simulation.from_config({"scene": "diffusion"})
        result = sim.run()
    """

    def __init__(self, scene: Scene, kernel: Kernel | None = None,
                 neighbour_search: NeighbourSearch | None = None,
                 equations: Sequence[Equation] = (), boundaries: Sequence[Boundary] = (),
                 integrator: Integrator | None = None,
                 time_step: FixedTimeStep | AdaptiveTimeStep | None = None,
                 observers: Iterable[Observer] = (), config: Any = None):
        if kernel is None or neighbour_search is None or integrator is None:
            raise ValueError("a simulation needs a kernel, a neighbour search and an integrator")
        self.scene = scene
        self.kernel = kernel
        self.neighbour_search = neighbour_search
        self.equations = sorted(equations, key=lambda e: e.stage)  # stable: keeps config order
        self.boundaries = list(boundaries)
        self.integrator = integrator
        self.time_step = TimeStepPolicy(time_step or FixedTimeStep(), self.equations,
                                        integrator.implicit)
        self.observers: list[Observer] = [StabilityGuard(), *observers]
        self.config = config
        self.t_end = scene.t_end
        self.state: SolverState | None = None
        self.dt_limit = ""
        self._dt_history: list[float] = []
        self._limit_counts: Counter[str] = Counter()
        self._x_at_build: np.ndarray | None = None

    # ---- construction ---------------------------------------------------------------------
    @classmethod
    def from_config(cls, config: Any, observers: Iterable[Observer] = ()) -> "Simulation":
        """From a config dict, a TOML-loaded model or a validated scene config model."""
        cfg = load_config(config)
        kw = {name: getattr(cfg, name) for name in
              ("kernel", "neighbour_search", "equations", "boundaries", "integrator", "time_step")
              if name in type(cfg).model_fields}
        return cls(cfg.scene, observers=observers, config=cfg, **kw)

    @property
    def components(self) -> list[Any]:
        return [*self.equations, *self.boundaries]

    def _needed_fields(self) -> tuple[set[str], set[str]]:
        reads = {f for c in self.components for f in c.reads}
        writes = {f for c in self.components for f in c.writes}
        return reads, writes

    def setup(self) -> SolverState:
        """Build the particles, allocate what the composition needs, compile, first rates."""
        if self.state is not None:
            return self.state
        scene, kernel = self.scene, self.kernel
        kernel.check_dimension(scene.dim)
        dx = scene.spacing()
        particles = scene.build(kernel)
        reads, writes = self._needed_fields()
        provided = set(particles.fields) | writes
        for comp in self.components:
            missing = [f for f in comp.reads if f not in provided]
            if missing:
                raise ValueError(
                    f"{comp.group[:-1] if comp.group.endswith('s') else comp.group} "
                    f"{comp.kind!r} reads {', '.join(map(repr, missing))}, which neither the "
                    f"scene {scene.kind!r} nor any composed equation provides")
        for name in list(particles.fields):  # leave out what nobody uses
            if name not in reads | writes | {"x", "m"}:
                del particles.fields[name]
        for name in sorted(writes):
            particles.ensure(name)
        moves = "dv" in writes
        integrated = [(f, r) for f, r in RATE_OF.items()
                      if f != "x" and r in writes and f in particles.fields]
        if moves:
            integrated.append(("x", "v"))
        dim = scene.dim
        period = np.zeros(dim)
        lo = np.zeros(dim)
        box = scene.box()
        for b in self.boundaries:
            for ax in b.periodic_axes():
                if box is None:
                    raise ValueError(f"boundary {b.kind!r} makes axis {ax} periodic but scene "
                                     f"{scene.kind!r} has no box")
                if ax >= dim:
                    raise ValueError(f"boundaries: periodic axis {ax} does not exist in {dim}D")
                lo[ax], period[ax] = box[0][ax], box[1][ax] - box[0][ax]
        h = kernel.h_factor * dx
        free = particles.group(scene.free_group())
        self.state = st = SolverState(
            particles=particles, kernel=kernel, ck=kernel.compiled(h, dim), dx=dx,
            period=period, lo=lo, constants=dict(scene.constants()), integrated=integrated,
            free=free, dt_coefficients=self.time_step.coefficients(),
            equations=list(self.equations))
        st.compute_rates = self.compute_rates
        st.moves = moves
        for comp in self.components:
            if getattr(comp, "is_equation_of_state", False):
                st.eos = comp
        self._build_neighbours()
        for comp in self.components:
            comp.setup(st)
        return st

    # ---- the right-hand side --------------------------------------------------------------
    def _build_neighbours(self) -> None:
        st = self.state
        radius = st.radius * (1.0 + self.neighbour_search.skin)
        st.nl = self.neighbour_search.build(st.particles["x"], radius, st.period, st.lo)
        st.neighbour_builds += 1
        if st.moves:
            self._x_at_build = st.particles["x"].copy()

    def _neighbours_stale(self) -> bool:
        if self._x_at_build is None:
            return True
        half_skin = 0.5 * self.neighbour_search.skin * self.state.radius
        if half_skin <= 0.0:
            return True
        from ..ops.displacement import max_displacement2

        return max_displacement2(self.state.particles["x"], self._x_at_build,
                                 self.state.period) > half_skin * half_skin

    def compute_rates(self) -> None:
        """Boundaries, then the equations in stage order; rates are zeroed first."""
        st = self.state
        if st.moves:
            for b in self.boundaries:
                b.before_neighbours(st)
            if self._neighbours_stale():
                self._build_neighbours()
        for f, r in st.integrated:
            if r != "v":
                st.particles[r].fill(0.0)
        applied = False
        for eq in self.equations:
            if eq.stage >= 2 and not applied:
                for b in self.boundaries:
                    b.apply(st)
                applied = True
            eq.evaluate(st)
        if not applied:
            for b in self.boundaries:
                b.apply(st)
        st.rate_evaluations += 1
        st.rates_valid = True

    # ---- stepping -------------------------------------------------------------------------
    def step(self) -> float:
        """Advance one time step; returns the dt taken.

        Raises :class:`~.observers.SimulationFinished` once the run has reached ``t_end`` or
        the scene's end condition (a step would have zero length); raise ``t_end`` to go on.
        """
        st = self.setup()
        if self.done():
            raise SimulationFinished(self._finished_message())
        if not st.rates_valid and not self.integrator.implicit:
            self.compute_rates()  # rates of the current state (adaptive limits, FSAL)
        dt, self.dt_limit = self.time_step.choose(st, self.t_end)
        st.dt = dt
        try:
            self.integrator.step(st, dt)
        except ArithmeticError as exc:  # numba raises ZeroDivisionError for x / 0.0
            raise SimulationUnstable(
                f"step {st.step + 1} from t = {st.t:.6g} s failed with {type(exc).__name__} "
                f"({exc}): a non-finite or degenerate value (a zero density, coincident "
                f"particles) arose within the step; dt = {dt:.4g} s, set by the "
                f"{self.dt_limit} criterion", what=type(exc).__name__, step=st.step + 1,
                t=st.t, dt=dt, criterion=self.dt_limit,
                cause="the state blew up within one step") from exc
        st.step += 1
        self._dt_history.append(dt)
        self._limit_counts[self.dt_limit] += 1
        self.scene.observe(st)
        for ob in self.observers:
            ob.on_step(self)
        return dt

    def done(self) -> bool:
        st = self.state
        return st.t >= self.t_end * (1 - 1e-12) or self.scene.finished(st)

    def _finished_message(self) -> str:
        st = self.state
        why = "t_end" if st.t >= self.t_end * (1 - 1e-12) else "the scene's end condition"
        return (f"the simulation has already reached {why} (t = {st.t:.6g} s, step {st.step}); "
                f"raise sim.t_end to continue it, or build a new Simulation to rerun")

    def check(self) -> list:
        """The pre-run checks (:mod:`sphframe.checks`) of this composition: a list of
        findings; sets the simulation up (and computes the first rates) to evaluate them."""
        from ..checks import run_checks

        cfg = self.config
        if cfg is None:  # composed from objects: check what there is
            from types import SimpleNamespace

            cfg = SimpleNamespace(scene=self.scene, kernel=self.kernel,
                                  integrator=self.integrator, equations=self.equations,
                                  model_dump=lambda: {"scene": self.scene.model_dump(),
                                                      "kernel": self.kernel.model_dump()})
        return run_checks(cfg, self)

    def run(self, observers: Iterable[Observer] = (), max_steps: int | None = None,
            check: bool = True) -> RunResult:
        """Run to ``t_end`` (or the scene's end condition) and return the result.

        ``check``: first run the pre-run checks and raise
        :class:`~sphframe.checks.CheckFailed` if any refuses the run (nothing is started).
        A run stopped by ``max_steps`` continues where it stopped when ``run()`` is called
        again; a finished one raises :class:`~.observers.SimulationFinished`.
        """
        if self.state is not None and self.done():
            raise SimulationFinished(self._finished_message())
        if check:
            from ..checks import raise_on_errors

            raise_on_errors(self.check())
        extra = list(observers)
        self.observers.extend(extra)
        t0 = time.perf_counter()
        try:
            self.setup()
            for ob in self.observers:
                ob.on_start(self)
            self.step()
            t1 = time.perf_counter()
            while not self.done():
                if max_steps is not None and self.state.step >= max_steps:
                    break
                self.step()
            t2 = time.perf_counter()
            result = self.result(wall_time=t2 - t1, startup_time=t1 - t0)
            for ob in self.observers:
                ob.on_end(self, result)
        finally:
            for ob in extra:
                if hasattr(ob, "close"):
                    ob.close()
            for ob in extra:
                self.observers.remove(ob)
        return result

    def result(self, wall_time: float = math.nan, startup_time: float = math.nan) -> RunResult:
        st = self.state
        dts = np.asarray(self._dt_history)
        return RunResult(
            scene=self.scene.kind, errors=self.scene.errors(st), wall_time=wall_time,
            startup_time=startup_time, steps=st.step, t=st.t, n_particles=st.particles.n,
            n_free=st.n_free, rate_evaluations=st.rate_evaluations,
            neighbour_builds=st.neighbour_builds,
            dt_min=float(dts.min()) if dts.size else math.nan,
            dt_max=float(dts.max()) if dts.size else math.nan,
            dt_limits=dict(self._limit_counts), dt_history=dts)

    @property
    def particles(self):
        return self.setup().particles

    # ---- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run bit for bit (see :mod:`sphframe.checkpoint`):
        every particle array, t, step, the last dt and its criterion, the counters, the dt
        history, the reference positions of the neighbour list (``x_at_build``), whether the
        rates in the arrays are current (first-same-as-last integrators), and the picklable
        private state of the scene (what it records) and of the integrator (its history)."""
        st = self.setup()
        return {
            "fields": {k: np.array(v, copy=True) for k, v in st.particles.fields.items()},
            "groups": {g: (s.start, s.stop) for g, s in st.particles.groups.items()},
            "t": st.t, "step": st.step, "dt": st.dt, "rates_valid": st.rates_valid,
            "rate_evaluations": st.rate_evaluations, "neighbour_builds": st.neighbour_builds,
            "x_at_build": None if self._x_at_build is None else self._x_at_build.copy(),
            "dt_history": list(self._dt_history), "limit_counts": dict(self._limit_counts),
            "dt_limit": self.dt_limit,
            "private": {"scene": _private_state(self.scene),
                        "integrator": _private_state(self.integrator)},
        }

    def load_state_dict(self, data: dict[str, Any]) -> None:
        """Continue from :meth:`state_dict` (on a simulation set up from the same config)."""
        st = self.setup()
        p = st.particles
        groups = {g: (s.start, s.stop) for g, s in p.groups.items()}
        if groups != {g: tuple(v) for g, v in data["groups"].items()}:
            raise ValueError(f"checkpoint: particle groups {data['groups']} differ from this "
                             f"composition's {groups}")
        for name, arr in data["fields"].items():
            if name in p.fields and p.fields[name].shape == arr.shape:
                p.fields[name][...] = arr  # in place: plugins may hold the array
            else:
                p.fields[name] = np.array(arr, dtype=np.float64, copy=True)
        st.t, st.step, st.dt = float(data["t"]), int(data["step"]), float(data["dt"])
        st.rate_evaluations = int(data["rate_evaluations"])
        st.rates_valid = bool(data["rates_valid"])
        self._dt_history = list(data["dt_history"])
        self._limit_counts = Counter(data["limit_counts"])
        self.dt_limit = data["dt_limit"]
        ref = data.get("x_at_build")
        if st.moves and ref is not None:  # the same list as before the checkpoint
            radius = st.radius * (1.0 + self.neighbour_search.skin)
            st.nl = self.neighbour_search.build(ref, radius, st.period, st.lo)
            self._x_at_build = np.array(ref, copy=True)
        st.neighbour_builds = int(data["neighbour_builds"])
        for obj, saved in ((self.scene, data["private"].get("scene", {})),
                           (self.integrator, data["private"].get("integrator", {}))):
            priv = getattr(obj, "__pydantic_private__", None)
            if priv is not None:
                priv.update(saved)


def _private_state(obj: Any) -> dict[str, Any]:
    """The picklable private attributes of a plugin (recorded history; caches that cannot be
    pickled, such as a sparse factorisation, are rebuilt on first use)."""
    import pickle

    out = {}
    for k, v in (getattr(obj, "__pydantic_private__", None) or {}).items():
        try:
            pickle.dumps(v)
        except Exception:  # noqa: BLE001 - lambdas, factorisations: rebuilt, not saved
            continue
        out[k] = v
    return out
