"""The output writer: snapshots (npz, VTU), figures and a manifest, written atomically.

A run's folder is assembled in a hidden temporary sibling (``.NAME.tmp-PID``) and renamed into
place only when the run has finished and everything is written, so a run that blows up, is
interrupted (Ctrl-C) or crashes never leaves a half-written folder: the temporary folder is
removed instead (and any parent folders the writer created, when left empty).

Folder layout (see docs/user_guide.md)::

    manifest.json        config, plugins and versions, machine, command, result, file lists
    config.toml          the resolved config: ``sphframe run config.toml`` reruns it
    snapshots/snapshot_0000.npz ...   one file per snapshot: every particle field, t, step
    vtk/snapshot_0000.vtu ...         the same as VTK unstructured grids (vertex cells)
    snapshots.pvd        ParaView collection: the .vtu files with their times
    plots/*.png          the scene's figures (drawn from its figure data) and a final-state
                         scatter; plots/gauge_NAME.png per gauge (its series, and its
                         reference series when it has one)
    gauges/NAME.csv      each gauge's series (``[[gauges]]``): columns t and the reading

Snapshots: ``output.snapshots = N`` files at evenly spaced simulated times including the
initial and the final state (``t_end * k / (N - 1)``, k = 0..N-1; N = 1: the final state only).
A scene that stops early (steady state) writes its final state as the last snapshot.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
import xml.etree.ElementTree as ET
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sphframe.interfaces.observer import Observer
from sphframe.io.folder import nonempty_dir
from sphframe.io.manifest import environment, jsonable, plugin_info
from sphframe.solver.guard import ensure_checked

if TYPE_CHECKING:  # pragma: no cover
    from sphframe.solver.simulation import RunResult, Simulation

MANIFEST_VERSION = 1


def snapshot_times(n: int, t_end: float) -> list[float]:
    """The simulated times of ``n`` evenly spaced snapshots (both ends included)."""
    if n <= 0:
        return []
    if n == 1:
        return [t_end]
    return [t_end * k / (n - 1) for k in range(n)]


def write_npz(path: Path, particles: Any, t: float, step: int) -> Path:
    """One snapshot: every particle field plus ``t``, ``step``, ``group``, ``group_names`` and
    ``id`` (each particle's index as built: the solver re-sorts moving particles, so row k
    of two snapshots need not be the same particle; ``id`` is)."""
    names = list(particles.groups)
    group = np.full(particles.n, -1, dtype=np.int16)
    for i, g in enumerate(names):
        group[particles.groups[g]] = i
    arrays: dict[str, Any] = {k: np.asarray(v) for k, v in particles.fields.items()}
    arrays.update(
        t=np.float64(t),
        step=np.int64(step),
        group=group,
        group_names=np.array(names, dtype=str),
        id=np.asarray(particles.ids),
    )
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    tmp.replace(path)
    return path


def write_vtu(path: Path, particles: Any, t: float, step: int) -> Path:
    """One snapshot as a VTK unstructured grid of vertex cells; point data = every field
    (vectors padded to 3 components), plus ``group`` and ``id``."""
    import meshio

    x = np.asarray(particles["x"], float)
    n, dim = x.shape
    points = np.zeros((n, 3))
    points[:, :dim] = x
    point_data: dict[str, np.ndarray] = {}
    for name, arr in particles.fields.items():
        if name == "x":
            continue
        arr = np.asarray(arr, float)
        if arr.ndim == 2:
            pad = np.zeros((n, 3))
            pad[:, : arr.shape[1]] = arr
            arr = pad
        point_data[name] = arr
    group = np.full(n, -1, dtype=np.int32)
    for i, g in enumerate(particles.groups):
        group[particles.groups[g]] = i
    point_data["group"] = group
    point_data["id"] = np.asarray(particles.ids, dtype=np.int64)
    mesh = meshio.Mesh(
        points, [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))], point_data=point_data
    )
    meshio.write(path, mesh, file_format="vtu")
    return path


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> Path:
    """A ParaView collection file listing (time, relative .vtu path)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, file in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0", file=file)
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def write_gauge_csv(path: Path, gauge: Any, t: np.ndarray, v: np.ndarray, dim: int) -> Path:
    """One gauge's series: ``#`` lines saying what it is, then the header ``t,<reading>``
    and one row per sample (``nan`` where a probe had no fluid in reach); floats in full
    precision (``repr``), so the file reads back to the bit."""
    lines = [
        f"# gauge {gauge.name}: {gauge.kind}, {gauge.label()} [{gauge.unit(dim)}], "
        f"every {gauge.every:g} s",
        f"# t [s], {gauge.label()} [{gauge.unit(dim)}]",
        f"t,{gauge.label()}",
    ]
    lines += [f"{float(a)!r},{float(b)!r}" for a, b in zip(t, v, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def gauge_figure(gauge: Any, t: np.ndarray, v: np.ndarray, ref: Any, dim: int) -> Any:
    """The figure data of one gauge (``gauge_NAME``): its readings against time, the
    reference series (markers) over them when there is one."""
    from sphframe.io.plotting import Curve, Figure, LinePanel

    curves = []
    if ref is not None:
        curves.append(
            Curve(
                ref[0], ref[1], label="reference", style="o", color="k", hollow=True, reference=True
            )
        )
    curves.append(Curve(t, v, label="SPH", style="-"))
    return Figure(
        f"gauge_{gauge.name}",
        [
            LinePanel(
                curves,
                title=f"gauge {gauge.name} ({gauge.kind})",
                xlabel="t [s]",
                ylabel=f"{gauge.label()} [{gauge.unit(dim)}]",
                grid=True,
                legend=ref is not None,
            )
        ],
        size=(5.5, 3.8),
    )


class OutputWriter(Observer):
    """Writes a run's folder (see the module docstring), atomically.

    ``folder`` is the final path; nothing appears there until the run has ended and every file
    is written. ``command`` is recorded in the manifest. ``warnings`` collects problems that did
    not stop the run (a figure that failed to draw).
    """

    def __init__(
        self,
        folder: str | Path,
        config: Any = None,
        command: str = "",
        snapshots: int | None = None,
        vtk: bool | None = None,
        plots: bool | None = None,
    ):
        self.folder = Path(folder)
        out = getattr(config, "output", None)
        self.config = config
        self.command = command
        self.n_snapshots = snapshots if snapshots is not None else getattr(out, "snapshots", 10)
        self.vtk = vtk if vtk is not None else getattr(out, "vtk", True)
        self.plots = plots if plots is not None else getattr(out, "plots", True)
        self.frames = int(getattr(out, "frames", 0) or 0)
        self.animation = bool(getattr(out, "animation", False))
        if self.vtk:
            import meshio  # noqa: F401 - imported here, not inside the timed loop

        self.tmp: Path | None = None
        #: a temporary folder to continue (resume); ``restore()`` sets it
        self.resume_from: Path | None = None
        #: keep the temporary folder when the run does not finish (a checkpoint is in it)
        self.keep_on_failure = False
        self.committed = False
        self.warnings: list[str] = []
        self.snapshots: list[dict[str, Any]] = []
        self.figures: list[str] = []
        self.gauge_files: list[str] = []
        self.output_time = 0.0  # seconds spent writing files
        self.loop_time = 0.0  # of which inside the timed stepping loop (in RunResult.wall_time)
        self._created_parents: list[Path] = []
        self._times: list[float] = []
        self._next = 0
        self._last_step = -1

    # ---- folder handling ------------------------------------------------------------------
    def _make_parents(self) -> None:
        missing = []
        p = self.folder.parent.absolute()
        while not p.exists():
            missing.append(p)
            p = p.parent
        for p in reversed(missing):
            p.mkdir()
            self._created_parents.append(p)

    def _open(self) -> None:
        self._make_parents()
        self.tmp = self.folder.with_name(f".{self.folder.name}.tmp-{os.getpid()}")
        if self.resume_from is not None:  # adopt a killed run's folder (see checkpoint.py)
            if Path(self.resume_from).absolute() != self.tmp.absolute():
                if self.tmp.exists():
                    shutil.rmtree(self.tmp)
                os.replace(self.resume_from, self.tmp)
            self.resume_from = None
            return
        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir()

    @property
    def _open_tmp(self) -> Path:
        """The temporary folder being written, from ``on_start`` to the commit."""
        assert self.tmp is not None, "the folder is open (on_start opens it)"
        return self.tmp

    def discard(self) -> None:
        """Remove the temporary folder (and the parents this writer created, if empty)."""
        if self.tmp is not None and self.tmp.exists():
            shutil.rmtree(self.tmp, ignore_errors=True)
        self.tmp = None
        for p in reversed(self._created_parents):
            try:
                p.rmdir()
            except OSError:
                break
        self._created_parents = []

    def close(self) -> None:
        """Called by ``Simulation.run`` whatever happened: discards an unfinished folder
        (unless ``keep_on_failure``: an interrupted run with a checkpoint to resume)."""
        if not self.committed and not self.keep_on_failure:
            self.discard()

    # ---- checkpoint support ---------------------------------------------------------------
    _STATE = (
        "snapshots",
        "figures",
        "gauge_files",
        "output_time",
        "loop_time",
        "_times",
        "_next",
        "_last_step",
        "warnings",
    )

    def state_dict(self) -> dict[str, Any]:
        """What a checkpoint needs to continue this writer's folder."""
        import copy

        return {k: copy.deepcopy(getattr(self, k)) for k in self._STATE}

    def restore(self, state: dict[str, Any], tmp: Path) -> None:
        """Continue the folder ``tmp`` of a killed run from its checkpointed ``state``."""
        for k, v in state.items():
            if k in self._STATE:
                setattr(self, k, v)
        self.resume_from = Path(tmp)
        self._restored = True

    def _commit(self) -> None:
        target = self.folder
        if nonempty_dir(target):  # appeared during the run: do not overwrite it
            base, k = target, 2
            while target.exists():
                target = base.with_name(f"{base.name}-{k}")
                k += 1
            self.warnings.append(f"{self.folder} appeared during the run; wrote {target}")
        if target.is_dir():
            target.rmdir()  # empty: replace it
        os.replace(self._open_tmp, target)
        self.folder = target
        self.tmp = None
        self.committed = True

    # ---- snapshots ------------------------------------------------------------------------
    def _snapshot(self, sim: Simulation) -> None:
        st = sim.state
        assert st is not None, "observers see a set-up simulation"
        if st.step == self._last_step:
            return
        ensure_checked(sim)  # never write a state the stability guard has not passed
        self._last_step = st.step
        t0 = time.perf_counter()
        k = len(self.snapshots)
        name = f"snapshot_{k:04d}"
        entry: dict[str, Any] = {"t": float(st.t), "step": int(st.step)}
        (self._open_tmp / "snapshots").mkdir(exist_ok=True)
        write_npz(self._open_tmp / "snapshots" / f"{name}.npz", st.particles, st.t, st.step)
        entry["npz"] = f"snapshots/{name}.npz"
        if self.vtk:
            (self._open_tmp / "vtk").mkdir(exist_ok=True)
            write_vtu(self._open_tmp / "vtk" / f"{name}.vtu", st.particles, st.t, st.step)
            entry["vtu"] = f"vtk/{name}.vtu"
        self.snapshots.append(entry)
        self.output_time += time.perf_counter() - t0

    def on_start(self, sim: Simulation) -> None:
        self._open()
        if getattr(self, "_restored", False):
            return  # resumed: the snapshots so far are in the folder already
        self._times = snapshot_times(self.n_snapshots, sim.t_end)
        self._next = 0
        if len(self._times) > 1:  # the first is t = 0
            self._snapshot(sim)
            self._next = 1

    def on_step(self, sim: Simulation) -> None:
        # the last slot is the final state, written in on_end (the run may stop early)
        st = sim.state
        assert st is not None, "observers see a set-up simulation"
        times, t = self._times, st.t
        if self._next >= len(times) - 1:
            return
        if t >= times[self._next] * (1 - 1e-9):
            while self._next < len(times) - 1 and t >= times[self._next] * (1 - 1e-9):
                self._next += 1
            t0 = time.perf_counter()
            self._snapshot(sim)
            if st.step > 1:  # the first step is timed as startup, not wall time
                self.loop_time += time.perf_counter() - t0

    # ---- the end --------------------------------------------------------------------------
    def _figures(self, sim: Simulation) -> None:
        """Draw the scene's figure data (``scene.figures(state, record)``) and the generic
        final-state scatter; a figure that fails is a warning, not a lost run."""
        from sphframe.io.plotting import draw, main_field, scatter_field

        st, record = sim.state, sim.recorder
        assert st is not None and record is not None, "observers see a set-up simulation"
        folder = self._open_tmp / "plots"
        folder.mkdir(exist_ok=True)
        try:
            figures = list(sim.scene.figures(st, record) or [])
        except Exception as exc:  # noqa: BLE001 - a figure must not cost the run's data
            figures = []
            self.warnings.append(
                f"scene {sim.scene.kind!r} figures failed: {type(exc).__name__}: {exc}"
            )
        for fig in figures:
            try:
                self.figures.append(self._relative(draw(fig, folder)))
            except Exception as exc:  # noqa: BLE001
                self.warnings.append(
                    f"scene {sim.scene.kind!r} figure "
                    f"{getattr(fig, 'name', fig)!r} failed: "
                    f"{type(exc).__name__}: {exc}"
                )
        try:
            name, values, label = main_field(st.particles)
            x = st.particles["x"]
            title = f"{sim.scene.kind}: {name} at t = {st.t:.4g} s (step {st.step})"
            walls = None
            if x.ndim == 2 and x.shape[1] == 3:
                # projected on x-y, fixed particles in front (a tank's side walls) would hide
                # the moving ones: draw those only (the title gains "projected on x-y")
                x, values = x[st.free], np.asarray(values)[st.free]
                title = f"{sim.scene.kind}: {name} at t = {st.t:.4g} s"
            elif x.ndim == 2 and x.shape[1] == 2:
                # the fixed particles (walls, boundary rows) in grey, the moving ones coloured
                walls = np.delete(x, st.free, axis=0)
                x, values = x[st.free], np.asarray(values)[st.free]
            p = scatter_field(
                x,
                values,
                folder / f"final_{name}.png",
                title=title,
                label=label,
                spacing=float(st.dx) if x.ndim == 2 and x.shape[1] >= 2 else None,
                walls=walls,
            )
            self.figures.append(self._relative(p))
        except Exception as exc:  # noqa: BLE001
            self.warnings.append(f"final-state figure failed: {type(exc).__name__}: {exc}")
        if (self.frames or self.animation) and self.snapshots:
            try:
                self._time_series(sim, folder)
            except Exception as exc:  # noqa: BLE001
                self.warnings.append(
                    f"small multiples / animation failed: {type(exc).__name__}: {exc}"
                )

    def _time_series(self, sim: Simulation, folder: Path) -> None:
        """``output.frames``: small multiples of that many snapshots; ``output.animation``:
        every snapshot as a GIF (and MP4 with ffmpeg). Drawn from the snapshot files."""
        from sphframe.io.plotting import Frame, animate, main_field, small_multiples

        st = sim.state
        assert st is not None
        name, _, label = main_field(st.particles)
        free = sim.scene.free_group()
        frames = []
        for entry in self.snapshots:
            with np.load(self._open_tmp / entry["npz"]) as snap:
                names = list(snap["group_names"])
                moving = snap["group"] == names.index(free) if free in names else None
                x = np.asarray(snap["x"], float)
                if name == "speed":
                    values = np.linalg.norm(np.asarray(snap["v"], float), axis=1)
                else:
                    values = np.asarray(snap[name], float)
            if moving is None:
                frames.append(Frame(float(entry["t"]), x, values))
            elif x.shape[1] == 3:  # projected on x-y: the walls in front would hide the fluid
                frames.append(Frame(float(entry["t"]), x[moving], values[moving]))
            else:
                frames.append(Frame(float(entry["t"]), x[moving], values[moving], x[~moving]))
        if x.shape[1] < 2:
            self.warnings.append("small multiples and animations are drawn in 2D and 3D only")
            return
        title = f"{sim.scene.kind}: {name}"
        dx = float(st.dx)
        if self.frames:
            pick = np.unique(np.round(np.linspace(0, len(frames) - 1, self.frames)).astype(int))
            chosen = [frames[i] for i in pick]
            path = small_multiples(chosen, folder / f"frames_{name}.png", label, dx, title)
            self.figures.append(self._relative(path))
        if self.animation:
            for path in animate(frames, folder / f"animation_{name}", label, dx, title):
                self.figures.append(self._relative(path))

    def _gauges(self, sim: Simulation) -> None:
        """Each gauge's series as ``gauges/NAME.csv`` and (with plots) its figure,
        ``plots/gauge_NAME.png``, with the reference series when it has one."""
        record = sim.gauges
        if record is None:
            return
        folder = self._open_tmp / "gauges"
        folder.mkdir(exist_ok=True)
        dim = sim.current_state.dim
        for g in record.gauges:
            t, v = record.arrays(g.name)
            path = folder / f"{g.name}.csv"
            write_gauge_csv(path, g, t, v, dim)
            self.gauge_files.append(self._relative(path))
            if not self.plots:
                continue
            try:
                fig = gauge_figure(g, t, v, record.references.get(g.name), dim)
                from sphframe.io.plotting import draw

                (self._open_tmp / "plots").mkdir(exist_ok=True)
                self.figures.append(self._relative(draw(fig, self._open_tmp / "plots")))
            except Exception as exc:  # noqa: BLE001 - a figure must not cost the run's data
                self.warnings.append(f"gauge {g.name!r} figure failed: {type(exc).__name__}: {exc}")

    def _relative(self, p: str | Path) -> str:
        try:
            return Path(p).resolve().relative_to(self._open_tmp.resolve()).as_posix()
        except ValueError:
            return str(p)

    def manifest(self, sim: Simulation, result: RunResult) -> dict[str, Any]:
        from sphframe.config.pipeline import to_dict

        cfg = self.config if self.config is not None else sim.config
        env = environment()
        return jsonable(
            {
                "manifest_version": MANIFEST_VERSION,
                "created": datetime.now(UTC).isoformat(timespec="seconds"),
                "command": self.command or " ".join(sys.argv),
                "scene": sim.scene.kind,
                "config": to_dict(cfg) if cfg is not None else None,
                "plugins": plugin_info(cfg) if cfg is not None else None,
                **env,
                "result": result.summary(),
                "output_time_s": self.output_time,
                "output_time_in_wall_time_s": self.loop_time,
                "snapshots": self.snapshots,
                "pvd": "snapshots.pvd" if self.vtk and self.snapshots else None,
                "plots": self.figures,
                "gauges": self.gauge_files,
                "warnings": self.warnings,
            }
        )

    def on_end(self, sim: Simulation, result: RunResult) -> None:
        if self.n_snapshots > 0:
            self._snapshot(sim)  # the final state (no-op if this step was just written)
        t0 = time.perf_counter()
        if self.vtk and self.snapshots:
            write_pvd(
                self._open_tmp / "snapshots.pvd",
                [(s["t"], s["vtu"]) for s in self.snapshots if "vtu" in s],
            )
        if self.plots:
            self._figures(sim)
        self._gauges(sim)
        cfg = self.config if self.config is not None else sim.config
        if cfg is not None:
            from sphframe.config.pipeline import to_toml

            (self._open_tmp / "config.toml").write_text(to_toml(cfg))
        self.output_time += time.perf_counter() - t0
        final = self.folder
        result.output = str(final)
        data = self.manifest(sim, result)
        (self._open_tmp / "manifest.json").write_text(json.dumps(data, indent=2) + "\n")
        self._commit()
        if self.folder != final:  # renamed to avoid a clash: record where it went
            result.output = str(self.folder)
            data["warnings"] = self.warnings
            (self.folder / "manifest.json").write_text(json.dumps(data, indent=2) + "\n")
