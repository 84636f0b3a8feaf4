"""The Simulation: composes a scene with its kernel, neighbour search, equations, boundaries and
integrator, and runs the loop.

Data flow::

    config --validate--> scene config model --build--> Scene -> ParticleSet
        + Kernel, NeighbourSearch, [Equation...], [Boundary...], Integrator, time-step policy
    --run--> step() ... observers (progress, output, stability guard)
    --end--> RunResult: errors vs reference, wall time, steps, dt history

Only what was composed is computed: fields nobody reads or writes are not allocated, fixed
particles get one neighbour list, and a moving set rebuilds its list only when some pair
may have closed in by more than the Verlet skin (:mod:`sphframe.ops.displacement`); before a
rebuild the moving particles are re-sorted
into spatial order (:mod:`sphframe.solver.ordering`), for the cache.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sphframe.compile.fusion import FusedLoop, PairTerm, owner_name, plan_groups
from sphframe.config.models import AdaptiveTimeStep, FixedTimeStep
from sphframe.config.pipeline import load_config
from sphframe.data.fields import merge_fields
from sphframe.errors import CompositionError, SimulationFinished, SimulationUnstable
from sphframe.interfaces import (
    Boundary,
    Equation,
    EquationOfState,
    Integrator,
    Kernel,
    NeighbourSearch,
    Scene,
)
from sphframe.interfaces.context import BuildContext
from sphframe.interfaces.observer import Observer
from sphframe.interfaces.recorder import Recorder
from sphframe.solver.checks import ExplicitLimit
from sphframe.solver.gauges import GaugeRecord
from sphframe.solver.guard import StabilityGuard
from sphframe.solver.ordering import SpatialSorter
from sphframe.solver.state import SolverState
from sphframe.solver.timestep import TimeStepPolicy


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
    #: CPU seconds of this process over the same steps as ``wall_time`` (every thread's:
    #: with one numba thread, the work done, whatever else runs on the machine)
    cpu_time: float = math.nan
    #: pair interactions evaluated (listed pairs of each pair loop, summed over its calls)
    pair_interactions: int = 0
    #: particle updates (free particles advanced, summed over the steps)
    particle_updates: int = 0

    @property
    def particle_steps_per_second(self) -> float:
        steps = max(self.steps - 1, 0)
        return self.n_particles * steps / self.wall_time if self.wall_time > 0 else math.nan

    def summary(self) -> dict[str, Any]:
        return {
            "scene": self.scene,
            "errors": self.errors,
            "wall_time_s": self.wall_time,
            "startup_time_s": self.startup_time,
            "steps": self.steps,
            "t_end": self.t,
            "particles": self.n_particles,
            "free_particles": self.n_free,
            "rate_evaluations": self.rate_evaluations,
            "neighbour_builds": self.neighbour_builds,
            "pair_interactions": self.pair_interactions,
            "particle_updates": self.particle_updates,
            "cpu_time_s": self.cpu_time,
            "dt_min": self.dt_min,
            "dt_max": self.dt_max,
            "dt_limits": self.dt_limits,
            "particle_steps_per_s": self.particle_steps_per_second,
            **self.extras,
        }


class Simulation:
    """A composed simulation.

    Build it from a config or from plugin objects::

        sim = Simulation.from_config({"scene": "diffusion"})
        result = sim.run()
    """

    def __init__(
        self,
        scene: Scene,
        kernel: Kernel | None = None,
        neighbour_search: NeighbourSearch | None = None,
        equations: Sequence[Equation] = (),
        boundaries: Sequence[Boundary] = (),
        integrator: Integrator | None = None,
        time_step: FixedTimeStep | AdaptiveTimeStep | None = None,
        observers: Iterable[Observer] = (),
        config: Any = None,
    ):
        if kernel is None or neighbour_search is None or integrator is None:
            raise ValueError("a simulation needs a kernel, a neighbour search and an integrator")
        self.scene = scene
        self.kernel = kernel
        self.neighbour_search = neighbour_search
        self.equations = sorted(equations, key=lambda e: e.stage)  # stable: keeps config order
        self._plan: list[Callable[[SolverState], None]] = []
        self.boundaries = list(boundaries)
        self.integrator = integrator
        self.time_step = TimeStepPolicy(
            time_step or FixedTimeStep(), [*self.equations, *self.boundaries], integrator.implicit
        )
        self.observers: list[Observer] = [StabilityGuard(), *observers]
        self.config = config
        self.t_end = scene.t_end
        self.state: SolverState | None = None
        #: this run's record of the scene (made by ``scene.recorder()`` in ``setup``)
        self.recorder: Recorder | None = None
        #: this run's gauges (``[[gauges]]`` of the config) and their series, made in ``setup``;
        #: None without gauges
        self.gauges: GaugeRecord | None = None
        self.dt_limit = ""
        #: the explicit stability limit of a fixed time step on the set-up state
        #: (:class:`~sphframe.solver.checks.ExplicitLimit`), as :meth:`find_explicit_limit` last
        #: found it; None before, and for an adaptive step or an implicit integrator. The
        #: guard explains a blow-up with it.
        self.explicit_limit: ExplicitLimit | None = None
        self._dt_history: list[float] = []
        self._limit_counts: Counter[str] = Counter()
        self._x_at_build: np.ndarray | None = None
        self._sorter: SpatialSorter | None = None
        self._stepping = False  # within step(): a neighbour rebuild may re-sort the particles
        self._fused: list[FusedLoop] = []  # the pair loops of the plan (their pair counts)

    # ---- construction ---------------------------------------------------------------------
    @classmethod
    def from_config(cls, config: Any, observers: Iterable[Observer] = ()) -> Simulation:
        """From a config dict, a TOML-loaded model or a validated scene config model."""
        cfg = load_config(config)
        scene = cfg.scene  # type: ignore[attr-defined]  # the scene's model is made at run time
        # the config has a section for each component the scene uses, and no other
        kw = {name: getattr(cfg, name) for name in scene.sections}
        return cls(scene, observers=observers, config=cfg, **kw)

    @property
    def components(self) -> list[Any]:
        return [*self.equations, *self.boundaries]

    def _allocate_fields(self, particles) -> list[tuple[str, str]]:
        """Allocate the declared fields, drop the scene's fields nobody uses, and return the
        integrated ``(field, rate)`` pairs (positions last). Refuses, naming the plugin and the
        field, a field read that nothing provides, a field written that nothing declares and
        two incompatible declarations of one field."""
        specs, _ = merge_fields(self.components)
        reads = {f for c in self.components for f in c.reads}
        writes = {f for c in self.components for f in c.writes}
        optional = {f for c in self.components for f in getattr(c, "optional_reads", {})}
        declared = {s.name for c in self.components for s in getattr(c, "fields", ())}
        scene_fields = set(particles.fields)
        provided = scene_fields | declared | {"x", "m"}
        for comp in self.components:
            who = owner_name(comp)
            missing = [f for f in comp.reads if f not in provided]
            if missing:
                raise CompositionError(
                    f"{who} reads {', '.join(map(repr, missing))}, which neither the scene "
                    f"{self.scene.kind!r} nor any composed component provides"
                )
            undeclared = [
                f
                for f in comp.writes
                if f not in provided and not any(s.rate == f for s in specs.values())
            ]
            if undeclared:
                raise CompositionError(
                    f"{who} writes {', '.join(map(repr, undeclared))}, which no component "
                    "declares in its `fields` (and the scene does not provide)"
                )
        used = reads | writes | declared | optional | {"x", "m"}
        for name in list(particles.fields):  # leave out what nobody uses
            if name not in used:
                del particles.fields[name]
        needed = declared | writes | {s.rate for s in specs.values() if s.rate and s.rate in writes}
        for name in sorted(needed):
            spec = specs.get(name)
            if spec is None:  # a scene field written by a component (its shape is the scene's)
                continue
            try:
                particles.allocate(spec)
            except ValueError as exc:
                raise CompositionError(f"field {name!r}: {exc}") from None
        integrated = [
            (s.name, s.rate)
            for s in specs.values()
            if s.rate and s.rate in writes and s.name in particles.fields and s.name != "x"
        ]
        if any(f == "v" for f, _ in integrated):
            integrated.append(("x", "v"))
        return integrated

    def _check_groups(self, particles) -> None:
        free = self.scene.free_group()
        for b in self.boundaries:
            for g in b.fixed_groups():
                if g == free:
                    raise CompositionError(
                        f"{owner_name(b)} holds group {g!r} fixed, but it is the group the "
                        f"scene {self.scene.kind!r} integrates"
                    )

    def build_context(self) -> BuildContext:
        """What the scene builds from: spacing, h, dimension, kernel, the composed EOS."""
        eos = [e for e in self.equations if isinstance(e, EquationOfState)]
        if len(eos) > 1:
            raise CompositionError(
                "equations: "
                + " and ".join(repr(e.kind) for e in eos)
                + " are both equations of state; compose one"
            )
        return BuildContext.for_scene(self.scene, self.kernel, eos[0] if eos else None)

    @property
    def current_state(self) -> SolverState:
        """The state of the set-up simulation: what observers, checks and the guard look at
        (``state`` is None until :meth:`setup`)."""
        if self.state is None:
            raise RuntimeError("the simulation is not set up: call setup() or run() first")
        return self.state

    def setup(self) -> SolverState:
        """Build the particles, allocate what the composition needs, compile, first rates."""
        if self.state is not None:
            return self.state
        scene, kernel = self.scene, self.kernel
        kernel.check_dimension(scene.dim)
        dx = scene.spacing()
        ctx = self.build_context()
        particles = scene.build(ctx)
        if scene.particle_count(ctx) is None:  # not counted before building: count them now
            from sphframe.solver.checks import check_memory, raise_on_errors

            raise_on_errors(check_memory(self, particles.n))
        integrated = self._allocate_fields(particles)
        moves = any(f == "x" for f, _ in integrated)
        self._check_groups(particles)
        dim = scene.dim
        period = np.zeros(dim)
        lo = np.zeros(dim)
        box = scene.box()
        for b in self.boundaries:
            for ax in b.periodic_axes():
                if box is None:
                    raise ValueError(
                        f"boundary {b.kind!r} makes axis {ax} periodic but scene "
                        f"{scene.kind!r} has no box"
                    )
                if ax >= dim:
                    raise ValueError(f"boundaries: periodic axis {ax} does not exist in {dim}D")
                lo[ax], period[ax] = box[0][ax], box[1][ax] - box[0][ax]
        h = kernel.h_factor * dx
        free = particles.group(scene.free_group())
        self.state = st = SolverState(
            particles=particles,
            kernel=kernel,
            ck=kernel.compiled(h, dim),
            dx=dx,
            period=period,
            lo=lo,
            constants=dict(scene.constants()),
            integrated=integrated,
            free=free,
            dt_coefficients=self.time_step.coefficients(),
            equations=list(self.equations),
        )
        st.compute_rates = self.compute_rates
        st.moves = moves
        st.eos = self.build_context().eos
        try:
            self._build_neighbours()
            for comp in self.components:
                comp.setup(st)
            self._plan = self._make_plan(st)
            self._fused = [s for s in self._plan if isinstance(s, FusedLoop)]
            self.compute_rates()  # compiles every loop now: a pair term that fails is refused
            gauges = list(getattr(self.config, "gauges", None) or [])
            self.gauges = GaugeRecord(gauges, scene, st, self.equations) if gauges else None
        except Exception:
            self.state = None  # not set up: a later setup() starts again
            raise
        self.recorder = scene.recorder()  # a fresh record for this run
        self.recorder.on_start(self)
        if self.gauges is not None:
            self.gauges.sample(st)
        return st

    @property
    def plan(self) -> tuple[Callable[[SolverState], None], ...]:
        """One rate evaluation, step by step, once set up: the generated pair loops
        (:class:`~sphframe.compile.fusion.FusedLoop`, with their ``terms``) and the components' own
        ``evaluate``/``apply``, in order."""
        return tuple(self._plan)

    @property
    def fused_loops(self) -> tuple[FusedLoop, ...]:
        """The generated pair loops of one rate evaluation (one pass over the pairs each)."""
        return tuple(s for s in self._plan if isinstance(s, FusedLoop))

    def _make_plan(self, st: SolverState) -> list[Callable[[SolverState], None]]:
        """The rate evaluation as a list of steps: fused pair loops and the components' own
        ``evaluate``/``apply``, in stage order (a stable sort: configured order within one)."""
        plan: list[Callable[[SolverState], None]] = []
        pending: list[tuple[int, PairTerm]] = []

        def flush() -> None:
            for group in plan_groups(pending):
                plan.append(FusedLoop(group, st))
            pending.clear()

        for comp in sorted(self.components, key=lambda c: c.stage):
            for term in comp.pair_terms(st):
                pending.append((comp.stage, replace(term, owner=comp)))
            own = comp.own_evaluation()
            if own is not None:
                flush()
                plan.append(own)
        flush()
        return plan

    # ---- the right-hand side --------------------------------------------------------------
    def _build_neighbours(self, sort: bool = False) -> None:
        """Build the neighbour list; ``sort``: re-sort the moving particles into spatial order
        first. That happens only at a rebuild within a step (``step``/``run``): the state a
        run starts from keeps the order its scene built, and a script that changes the
        particles and calls ``compute_rates`` finds them where it left them."""
        st = self.state
        assert st is not None, "the simulation is set up (setup() sets the state)"
        every = self.neighbour_search.reorder
        if sort and st.moves and every:
            if self._sorter is None:
                self._sorter = SpatialSorter(st.dx, every)
            order = self._sorter.at_rebuild(st.particles["x"][st.free])
            if order is not None:  # the list is built in the new order
                st.reorder(order)
        radius = st.radius * (1.0 + self.neighbour_search.skin)
        st.nl = self.neighbour_search.build(st.particles["x"], radius, st.period, st.lo)
        for loop in self._fused:  # what each loop visits of the new list, timed as the build's
            loop.prepare(st)
        st.neighbour_builds += 1
        if st.moves:
            self._x_at_build = st.particles["x"].copy()

    def _neighbours_stale(self) -> bool:
        if self._x_at_build is None:
            return True
        st = self.state
        assert st is not None, "the simulation is set up (setup() sets the state)"
        half_skin = 0.5 * self.neighbour_search.skin * st.radius
        if half_skin <= 0.0:
            return True
        from sphframe.ops.displacement import skin_used_up

        # a common drift of every particle does not use up the skin (ops.displacement)
        return skin_used_up(st.particles["x"], self._x_at_build, st.period, half_skin * half_skin)

    def compute_rates(self) -> None:
        """The plan of :meth:`_make_plan` (density, state, boundaries, rates); the rates are
        zeroed first."""
        st = self.state
        assert st is not None, "the simulation is set up (setup() sets the state)"
        clock, timings = time.perf_counter, st.timings
        t0 = clock()
        if st.moves:
            for b in self.boundaries:
                b.before_neighbours(st)
            if self._neighbours_stale():
                self._build_neighbours(sort=self._stepping)
        t1 = clock()
        for _, r in st.integrated:
            if r != "v":
                st.particles[r].fill(0.0)
        for step in self._plan:
            step(st)
        for loop in self._fused:
            st.pair_interactions += loop.last_pairs
        t2 = clock()
        timings["neighbours"] += t1 - t0
        timings["rates"] += t2 - t1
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
        clock, timings = time.perf_counter, st.timings
        t0 = clock()
        dt, self.dt_limit = self.time_step.choose(st, self.t_end)
        st.dt = dt
        t1 = clock()
        inside = timings["neighbours"] + timings["rates"]
        try:
            self._stepping = True
            self.integrator.step(st, dt)
        except ArithmeticError as exc:  # numba raises ZeroDivisionError for x / 0.0
            raise SimulationUnstable(
                f"step {st.step + 1} from t = {st.t:.6g} s failed with {type(exc).__name__} "
                f"({exc}): a non-finite or degenerate value (a zero density, coincident "
                f"particles) arose within the step; dt = {dt:.4g} s, set by the "
                f"{self.dt_limit} criterion",
                what=type(exc).__name__,
                step=st.step + 1,
                t=st.t,
                dt=dt,
                criterion=self.dt_limit,
                cause="the state blew up within one step",
            ) from exc
        finally:
            self._stepping = False
        t2 = clock()
        st.step += 1
        st.particle_updates += st.n_free
        self._dt_history.append(dt)
        self._limit_counts[self.dt_limit] += 1
        assert self.recorder is not None, "setup() makes the run's record"
        self.recorder.on_step(self)
        if self.gauges is not None:
            self.gauges.sample(st)
        t3 = clock()
        for ob in self.observers:
            ob.on_step(self)
            t4 = clock()
            timings[type(ob).__name__] += t4 - t3
            t3 = t4
        # the integrator's own work: its time less the rate evaluations it made
        timings["time step"] += t1 - t0
        timings["integrator"] += (t2 - t1) - (timings["neighbours"] + timings["rates"] - inside)
        timings["recorder"] += t3 - t2 if not self.observers else 0.0
        return dt

    def done(self) -> bool:
        st, record = self.state, self.recorder
        assert st is not None and record is not None, "setup() sets the state and the record"
        return st.t >= self.t_end * (1 - 1e-12) or self.scene.finished(st, record)

    def _finished_message(self) -> str:
        st = self.state
        assert st is not None, "the simulation is set up (setup() sets the state)"
        why = "t_end" if st.t >= self.t_end * (1 - 1e-12) else "the scene's end condition"
        return (
            f"the simulation has already reached {why} (t = {st.t:.6g} s, step {st.step}); "
            f"raise sim.t_end to continue it, or build a new Simulation to rerun"
        )

    def find_explicit_limit(self) -> ExplicitLimit | None:
        """Compute the explicit stability limit of the fixed time step on the current state,
        keep it in :attr:`explicit_limit` (the one place that sets it) and return it.

        None where no such limit applies: an adaptive step (it keeps to the limits by itself)
        or an implicit integrator. Sets the simulation up and computes the first rates if they
        are not there yet (:func:`~sphframe.solver.checks.explicit_limit`). The pre-run dt
        check calls it; the guard calls it at the start of a run that was not checked.
        """
        from sphframe.solver.checks import explicit_limit

        fixed = self.time_step.config.kind == "fixed"
        self.explicit_limit = (
            explicit_limit(self) if fixed and not self.integrator.implicit else None
        )
        return self.explicit_limit

    def check(self) -> list:
        """The pre-run checks (:mod:`sphframe.solver.checks`) of this composition: a list of
        findings; sets the simulation up (and computes the first rates) to evaluate them."""
        from sphframe.solver.checks import run_checks

        cfg = self.config
        if cfg is None:  # composed from objects: check what there is
            from types import SimpleNamespace

            cfg = SimpleNamespace(
                scene=self.scene,
                kernel=self.kernel,
                integrator=self.integrator,
                equations=self.equations,
                model_dump=lambda: {
                    "scene": self.scene.model_dump(),
                    "kernel": self.kernel.model_dump(),
                },
            )
        return run_checks(cfg, self)

    def run(
        self, observers: Iterable[Observer] = (), max_steps: int | None = None, check: bool = True
    ) -> RunResult:
        """Run to ``t_end`` (or the scene's end condition) and return the result.

        ``check``: first run the pre-run checks and raise
        :class:`~sphframe.solver.checks.CheckFailed` if any refuses the run (nothing is started).
        A run stopped by ``max_steps`` continues where it stopped when ``run()`` is called
        again; a finished one raises :class:`~.observers.SimulationFinished`.
        """
        if self.state is not None and self.done():
            raise SimulationFinished(self._finished_message())
        if check:
            from sphframe.solver.checks import raise_on_errors

            raise_on_errors(self.check())
        extra = list(observers)
        self.observers.extend(extra)
        t0 = time.perf_counter()
        try:
            st = self.setup()
            for ob in self.observers:
                ob.on_start(self)
            self.step()
            t1, c1 = time.perf_counter(), time.process_time()
            while not self.done():
                if max_steps is not None and st.step >= max_steps:
                    break
                self.step()
            t2, c2 = time.perf_counter(), time.process_time()
            if self.gauges is not None:
                self.gauges.sample(st, final=True)
            result = self.result(wall_time=t2 - t1, startup_time=t1 - t0)
            result.cpu_time = c2 - c1
            assert self.recorder is not None, "setup() makes the run's record"
            for ob in [self.recorder, *self.observers]:
                ob.on_end(self, result)
        finally:
            for ob in extra:
                if hasattr(ob, "close"):
                    ob.close()
            for ob in extra:
                self.observers.remove(ob)
        return result

    def result(self, wall_time: float = math.nan, startup_time: float = math.nan) -> RunResult:
        st, record = self.state, self.recorder
        assert st is not None and record is not None, "setup() sets the state and the record"
        dts = np.asarray(self._dt_history)
        errors = dict(self.scene.errors(st, record))
        if self.gauges is not None:  # against the gauges' reference series
            errors.update(self.gauges.errors())
        return RunResult(
            scene=self.scene.kind,
            errors=errors,
            wall_time=wall_time,
            startup_time=startup_time,
            steps=st.step,
            t=st.t,
            n_particles=st.particles.n,
            n_free=st.n_free,
            rate_evaluations=st.rate_evaluations,
            neighbour_builds=st.neighbour_builds,
            pair_interactions=st.pair_interactions,
            particle_updates=st.particle_updates,
            dt_min=float(dts.min()) if dts.size else math.nan,
            dt_max=float(dts.max()) if dts.size else math.nan,
            dt_limits=dict(self._limit_counts),
            dt_history=dts,
        )

    @property
    def particles(self):
        return self.setup().particles

    # ---- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run bit for bit (see :mod:`sphframe.io.checkpoint`):
        every particle array (and the particles' ids once re-sorted), t, step, the last dt and its
        criterion, the counters, the dt
        history, the reference positions of the neighbour list (``x_at_build``), whether the
        rates in the arrays are current (first-same-as-last integrators), and the picklable
        private state of the scene (what it records) and of the integrator (its history), and the
        gauges' series."""
        st = self.setup()
        return {
            "fields": {k: np.array(v, copy=True) for k, v in st.particles.fields.items()},
            "ids": st.particles.ids.copy() if st.particles.reordered else None,
            "sorter": None if self._sorter is None else (self._sorter.axes, self._sorter.rebuilds),
            "groups": {g: (s.start, s.stop) for g, s in st.particles.groups.items()},
            "t": st.t,
            "step": st.step,
            "dt": st.dt,
            "rates_valid": st.rates_valid,
            "rate_evaluations": st.rate_evaluations,
            "neighbour_builds": st.neighbour_builds,
            "pair_interactions": st.pair_interactions,
            "particle_updates": st.particle_updates,
            "x_at_build": None if self._x_at_build is None else self._x_at_build.copy(),
            "dt_history": list(self._dt_history),
            "limit_counts": dict(self._limit_counts),
            "dt_limit": self.dt_limit,
            "private": {
                "scene": _private_state(self.scene),
                "integrator": _private_state(self.integrator),
            },
            "recorder": _picklable(vars(self.recorder)),
            "gauges": None if self.gauges is None else self.gauges.state_dict(),
        }

    def load_state_dict(self, data: dict[str, Any]) -> None:
        """Continue from :meth:`state_dict` (on a simulation set up from the same config)."""
        st = self.setup()
        p = st.particles
        groups = {g: (s.start, s.stop) for g, s in p.groups.items()}
        if groups != {g: tuple(v) for g, v in data["groups"].items()}:
            raise ValueError(
                f"checkpoint: particle groups {data['groups']} differ from this "
                f"composition's {groups}"
            )
        for name, arr in data["fields"].items():
            if name in p.fields and p.fields[name].shape == arr.shape:
                p.fields[name][...] = arr  # in place: plugins may hold the array
            else:
                p.fields[name] = np.array(arr, dtype=np.float64, copy=True)
        ids = data.get("ids")
        p._ids = None if ids is None else np.array(ids, dtype=np.int64, copy=True)
        if data.get("sorter") is not None:
            self._sorter = SpatialSorter(st.dx, self.neighbour_search.reorder)
            axes, self._sorter.rebuilds = data["sorter"]
            self._sorter.axes = None if axes is None else tuple(axes)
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
        st.pair_interactions = int(data.get("pair_interactions", 0))
        st.particle_updates = int(data.get("particle_updates", 0))
        for obj, saved in (
            (self.scene, data["private"].get("scene", {})),
            (self.integrator, data["private"].get("integrator", {})),
        ):
            priv = getattr(obj, "__pydantic_private__", None)
            if priv is not None:
                priv.update(saved)
        vars(self.recorder).update(data.get("recorder", {}))  # what the run had recorded
        if self.gauges is not None and data.get("gauges") is not None:
            self.gauges.load_state_dict(data["gauges"])


def _private_state(obj: Any) -> dict[str, Any]:
    """The picklable private attributes of a plugin (caches that cannot be pickled, such as a
    sparse factorisation, are rebuilt on first use)."""
    return _picklable(getattr(obj, "__pydantic_private__", None) or {})


def _picklable(attrs: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``attrs`` that pickle (a run's records: lists, arrays, numbers)."""
    import pickle

    out = {}
    for k, v in attrs.items():
        try:
            pickle.dumps(v)
        except Exception:  # noqa: BLE001 - lambdas, factorisations: rebuilt, not saved
            continue
        out[k] = v
    return out
