"""The stability guard: an observer that stops a run, with a diagnosis, when the state leaves
what the physics allows."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from sphframe.errors import SimulationUnstable
from sphframe.interfaces.equation import Equation
from sphframe.interfaces.observer import Observer

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.simulation import RunResult, Simulation


class StabilityGuard(Observer):
    r"""Stops the run, with a diagnosis, as soon as the state leaves what the physics allows.

    It looks at the initial state (``on_start``), after **every** step and at the final state
    (``on_end``), always before the output writer (it is the first observer), so no snapshot
    of a state it has not passed is ever written. Each look is a few compiled passes over the
    particle arrays (:mod:`._guard_loops`), a small part of a step. The criteria are relative
    to the scene's own scales:

    * every particle field finite (NaN or Inf anywhere: stop);
    * density, where the scene has a reference density :math:`\rho_0`, within
      [``rho_low`` :math:`\min(\rho_0, \rho^0_\mathrm{min}[, \rho_\mathrm{iso}])`,
      ``rho_high`` :math:`\max(\rho_0, \rho^0_\mathrm{max})`] (0.5 and 1.5 by default;
      :math:`\rho_\mathrm{iso} = m W(0)`, the summation density of an isolated particle,
      only where the density is summed rather than integrated).
      Weakly compressible SPH keeps :math:`|\rho/\rho_0 - 1| \approx (U/c_0)^2 \approx 1\,\%`;
      50 % means its assumption has failed;
    * speeds at most :math:`c_0` (the artificial sound speed);
    * free particles inside the domain: the scene's ``box()`` (or the box around the initial
      particles), on a side bounded by wall particles no further than ``wall_tolerance``
      (half a spacing) beyond the wall's face, i.e. not through the wall's first layer; on an
      open side (no wall particles beyond it: the top of a tank) no further than the box's
      own extent along that axis; periodic axes are not checked;
    * the maximum principle for a diffused field: an integrated scalar field (other than the
      density) whose rate is written only by linear equations (``Equation.is_linear()``) with
      no source stays within [min, max] of its initial and boundary values, widened by
      ``field_tolerance`` (1 %) of that range (by the whole range with an implicit
      integrator: it is unconditionally stable, but Crank-Nicolson's stiff modes oscillate
      past the bounds at large dt without growing);
    * (adaptive dt) the time step not collapsed below ``dt_floor`` times the first one.
    """

    def __init__(
        self,
        dt_floor: float = 1e-6,
        rho_low: float = 0.5,
        rho_high: float = 1.5,
        wall_tolerance: float = 0.5,
        field_tolerance: float = 0.01,
        every: int | None = None,
    ):
        self.dt_floor, self.rho_low, self.rho_high = dt_floor, rho_low, rho_high
        self.wall_tolerance, self.field_tolerance = wall_tolerance, field_tolerance
        self._dt0: float | None = None
        self.checked_step = -1
        self.checks = 0
        self._rho: tuple[float, float] | None = None
        self._box: tuple[np.ndarray, np.ndarray] | None = None
        self._bounded: dict[str, tuple[float, float]] = {}

    # ---- reference scales -----------------------------------------------------------------
    def on_start(self, sim: Simulation) -> None:
        from sphframe.solver import _guard_loops  # noqa: F401 - compile/load before the timed loop

        st = sim.current_state
        p, f = st.particles, st.free
        self._dt0 = None
        self.checked_step = -1
        self._rho = None
        rho0 = st.constants.get("rho0")
        if rho0 and "rho" in p.fields and st.n_free:
            rho = p["rho"][f]
            low = min(float(rho0), float(rho.min()))
            if "rho" not in [name for name, _ in st.integrated]:
                # summation density: an isolated (splashed) particle has only itself, m W(0)
                low = min(low, float(p["m"][f].min()) * st.ck.norm * float(st.ck.w(0.0)))
            lo = self.rho_low * low
            hi = self.rho_high * max(float(rho0), float(rho.max()))
            self._rho = (lo, hi)
        self._box = self._domain(sim) if st.moves else None
        self._bounded = {}
        writers: dict[str, list[Any]] = {}
        for comp in sim.components:
            for w in comp.writes:
                writers.setdefault(w, []).append(comp)
        for name, rate in st.integrated:
            if name in ("x", "v", "rho") or p[name].ndim != 1:
                continue
            ws = writers.get(rate, [])
            if ws and all(isinstance(c, Equation) and c.is_linear() for c in ws):
                vals = p[name]
                lo, hi = float(vals.min()), float(vals.max())
                # an implicit theta-method on a linear operator cannot blow up, but
                # Crank-Nicolson (A- not L-stable) lets stiff modes oscillate past the
                # bounds at large dt: there, only an excursion of a whole range is a fault
                frac = 1.0 if sim.integrator.implicit else self.field_tolerance
                tol = frac * max(hi - lo, abs(hi), abs(lo), 1e-300)
                self._bounded[name] = (lo - tol, hi + tol)
        if sim.explicit_limit is None:
            # no pre-run dt check found it (--no-checks, a resumed run); a blow-up's
            # diagnosis needs it
            try:
                sim.find_explicit_limit()
            except Exception:  # noqa: BLE001 - only used to explain a failure
                pass
        self.check(sim, "the initial state")

    def _domain(self, sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
        st = sim.current_state
        x = st.particles["x"]
        box = sim.scene.box()
        if box is None:
            lo, hi = x.min(axis=0).astype(float), x.max(axis=0).astype(float)
        else:
            lo, hi = np.array(box[0], dtype=float), np.array(box[1], dtype=float)
        ext = np.maximum(hi - lo, st.dx)
        tol = self.wall_tolerance * st.dx
        xf = _fixed_positions(st)
        out_lo, out_hi = lo.copy(), hi.copy()
        for a in range(st.dim):
            if st.period[a] > 0:
                out_lo[a], out_hi[a] = -np.inf, np.inf
                continue
            walled_lo = xf.size and bool((xf[:, a] < lo[a]).any())
            walled_hi = xf.size and bool((xf[:, a] > hi[a]).any())
            out_lo[a] = lo[a] - (tol if walled_lo else ext[a])
            out_hi[a] = hi[a] + (tol if walled_hi else ext[a])
        return out_lo, out_hi

    # ---- the checks -----------------------------------------------------------------------
    def on_step(self, sim: Simulation) -> None:
        self.check(sim)

    def on_end(self, sim: Simulation, result: RunResult) -> None:
        self.check(sim, "the final state", force=True)

    def check(self, sim: Simulation, label: str = "", force: bool = False) -> None:
        """Raise :class:`SimulationUnstable` if the current state breaks a criterion."""
        from sphframe.solver._guard_loops import (
            count_nonfinite,
            count_outside_box,
            count_outside_range,
            first_nonfinite,
            max_row_norm2,
            max_speed2,
            outside_box,
            outside_range,
        )

        st = sim.current_state
        if st.step == self.checked_step and not force:
            return
        self.checks += 1
        p, f = st.particles, st.free
        for name, arr in p.fields.items():
            flat = arr.reshape(-1)
            if flat.dtype != np.float64 or count_nonfinite(flat.view(np.uint64)):
                k = first_nonfinite(flat)
                if k >= 0:
                    i = k // (flat.shape[0] // max(arr.shape[0], 1))
                    self._fail(sim, f"field {name!r} became non-finite ({flat[k]})", i, label)
        bounded = dict(self._bounded)
        if self._rho is not None:
            bounded = {"rho": self._rho, **bounded}
        for name, (lo, hi) in bounded.items():
            i = _first(count_outside_range, outside_range, p[name], f.start, f.stop, lo, hi)
            if i < 0:
                continue
            if name == "rho":
                self._fail(
                    sim,
                    f"density {p['rho'][i]:.4g} kg/m^3 left [{lo:.4g}, {hi:.4g}] "
                    f"(rho0 = {st.constants['rho0']:g})",
                    i,
                    label,
                )
            self._fail(
                sim,
                f"field {name!r} = {p[name][i]:.6g} left [{lo:.6g}, {hi:.6g}], "
                f"the range of its initial and boundary values (maximum "
                f"principle of diffusion)",
                i,
                label,
            )
        if st.moves:
            c0 = st.constants.get("c0")
            if c0 and "v" in p.fields and max_row_norm2(p["v"], f.start, f.stop) > float(c0) ** 2:
                s2, i = max_speed2(p["v"], f.start, f.stop)
                if s2 > float(c0) ** 2:
                    self._fail(
                        sim,
                        f"speed {np.sqrt(s2):.4g} m/s exceeded the artificial sound "
                        f"speed c0 = {float(c0):.4g} m/s",
                        i,
                        label,
                    )
            if self._box is not None:
                box_lo, box_hi = self._box
                i = _first(count_outside_box, outside_box, p["x"], f.start, f.stop, box_lo, box_hi)
                if i >= 0:
                    self._fail(
                        sim,
                        f"particle left the domain [{_vec(box_lo)}, {_vec(box_hi)}] "
                        f"(or went through a wall)",
                        i,
                        label,
                    )
        if sim.time_step.adaptive and st.step > 0:
            if self._dt0 is None:
                self._dt0 = st.dt
            elif st.dt < self.dt_floor * self._dt0 and st.t < sim.t_end * (1 - 1e-9):
                self._fail(
                    sim,
                    f"time step collapsed to {st.dt:.3g} s (first step {self._dt0:.3g} s)",
                    None,
                    label,
                )
        self.checked_step = st.step

    def state_dict(self) -> dict[str, Any]:
        """The reference scales taken at the start (a resumed run keeps them)."""
        return {
            "dt0": self._dt0,
            "rho": self._rho,
            "box": self._box,
            "bounded": dict(self._bounded),
        }

    def load_state_dict(self, data: dict[str, Any]) -> None:
        self._dt0, self._rho, self._box = data["dt0"], data["rho"], data["box"]
        self._bounded = dict(data["bounded"])

    # ---- the diagnosis --------------------------------------------------------------------
    def _fail(self, sim: Simulation, what: str, i: int | None, label: str) -> NoReturn:
        st = sim.current_state
        p = st.particles
        pos = None
        where = ""
        if i is not None and 0 <= i < p.n:
            group = next((g for g, s in p.groups.items() if s.start <= i < s.stop), "?")
            pos = np.asarray(p["x"][i], dtype=float).copy()
            where = f" at particle {i} ({group}, x = ({_vec(pos)}))"
        when = f" in {label}" if label else ""
        criterion = sim.dt_limit or ("fixed" if sim.time_step.config.kind == "fixed" else "")
        cause = self._cause(sim, what, i)
        msg = (
            f"{what}{where}{when} at step {st.step}, t = {st.t:.6g} s; "
            f"dt = {st.dt:.4g} s, set by the {criterion or 'n/a'} criterion. "
            f"Likely cause: {cause}"
        )
        raise SimulationUnstable(
            msg,
            what=what,
            particle=i,
            position=pos,
            step=st.step,
            t=st.t,
            dt=st.dt,
            criterion=criterion,
            cause=cause,
        )

    def _cause(self, sim: Simulation, what: str, i: int | None = None) -> str:
        st = sim.current_state
        lim = sim.explicit_limit
        if sim.time_step.config.kind == "fixed" and lim is not None and st.dt > lim.dt * 1.0001:
            return (
                f"the fixed dt = {st.dt:.4g} s is {st.dt / lim.dt:.3g} x the explicit "
                f"stability limit {lim.describe()}; use time_step.kind = 'adaptive' or a "
                f"smaller dt"
            )
        if (
            sim.time_step.config.kind == "fixed"
            and lim is not None
            and lim.monotone is not None
            and st.dt > lim.monotone
            and "maximum" in what
        ):
            return (
                f"dt = {st.dt:.4g} s is above 1/max|A_ii| = {lim.monotone:.4g} s, where "
                f"explicit diffusion stops keeping the maximum principle"
            )
        if "sound speed" in what:
            return (
                "the flow is faster than the weakly compressible model allows: raise the "
                "sound speed (c0 >= 10 x the largest speed)"
            )
        if "domain" in what:
            over = self._over_wall(sim, i)
            if over:
                return over
        if "density" in what or "domain" in what:
            return (
                "the particles lost their order (pressure waves or wall penetration): "
                "a smaller dt, artificial viscosity / delta-SPH, a larger sound speed, or "
                "more wall layers"
            )
        return (
            "an explicit integrator past its stability limit, or a composition that is "
            "not well posed: reduce the time step or use the adaptive policy"
        )

    def _over_wall(self, sim: Simulation, i: int | None) -> str:
        """For a particle beyond a walled face of the domain: whether it passed *over* that
        wall (beyond the wall particles' extent along another axis, e.g. above a tank wall's
        top) rather than through it. Then it is a splash that left the domain, not a wall
        penetration, and the remedy is a taller wall, not a smaller dt. '' otherwise."""
        st = sim.current_state
        box = sim.scene.box()
        if box is None or i is None:
            return ""
        x = st.particles["x"]
        pos = np.asarray(x[i], dtype=float)
        lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        xf = _fixed_positions(st)
        tol = self.wall_tolerance * st.dx
        names = "xyz"
        for a in range(st.dim):
            for side, sign in ((lo[a], -1.0), (hi[a], 1.0)):
                beyond = sign * (xf[:, a] - side) > 0
                if sign * (pos[a] - side) <= tol or not beyond.any():
                    continue
                wall = xf[beyond]
                for b in range(st.dim):
                    if b == a:
                        continue
                    top, bottom = float(wall[:, b].max()), float(wall[:, b].min())
                    if pos[b] > top + tol or pos[b] < bottom - tol:
                        edge = top if pos[b] > top else bottom
                        return (
                            f"it went over the wall at {names[a]} = {side:.4g}, not through "
                            f"it: that wall's particles end at {names[b]} = {edge:.4g} and the "
                            f"particle is at {names[b]} = {pos[b]:.4g} (a splash that left the "
                            f"domain). sphframe keeps every particle: make that wall taller "
                            f"(with the domain), or lower the flow"
                        )
        return ""


def _fixed_positions(st: Any) -> np.ndarray:
    """The positions of the particles the integrator does not move (walls, obstacles)."""
    x = st.particles["x"]
    fixed = np.ones(x.shape[0], dtype=bool)
    fixed[st.free] = False
    return x[fixed]


def _first(count: Callable[..., int], locate: Callable[..., int], *args: Any) -> int:
    """The first offending row (``locate``, a serial scan), looked for only when the
    branch-free parallel ``count`` over the same ``args`` finds any; else -1."""
    return locate(*args) if count(*args) else -1


def _vec(v: Any) -> str:
    return ", ".join(f"{float(c):.4g}" for c in np.atleast_1d(v))


def ensure_checked(sim: Simulation) -> None:
    """Run the simulation's stability guard on the current state (the output writer calls this
    before writing a snapshot: an observer between the guard and the writer may have changed
    the state since the guard's look, so it looks again; snapshots are few)."""
    for ob in getattr(sim, "observers", ()):
        if isinstance(ob, StabilityGuard):
            ob.check(sim, force=True)
            return
