"""Checkpoints: the full state of a run, written atomically, and resuming from one.

With ``output.checkpoint_every`` set (simulated seconds, e.g. ``0.05``, or a number of steps,
``"200 steps"``) a run writes ``checkpoint/checkpoint.pkl`` into its output folder while it
runs. Until the run ends, that folder is the hidden temporary sibling of the output folder,
``.NAME.tmp-PID`` (see :mod:`sphframe.io.output`); a run that is killed (SIGKILL, a power cut)
leaves it there, with its snapshots so far and the last checkpoint, and
``sphframe run --resume NAME`` (the output folder it was going to write, or the temporary
folder itself) continues it into the same output folder. A run stopped by Ctrl-C, SIGTERM or
SIGHUP writes a final checkpoint and keeps its temporary folder for the same purpose. The next
run into the same parent sweeps away the temporary folders of dead runs that hold no checkpoint
and reports those that do. A finished run removes its checkpoint.

A checkpoint holds (:meth:`Simulation.state_dict`): every particle array, t, step, the last dt
and its criterion, the dt history, the reference positions of the neighbour list, whether the
rates in the arrays are current (the kick-drift-kick integrator reuses the last rates), the
recorded history of the scene and the integrator's picklable state; besides the output
writer's and the stability guard's state, the resolved config, the command, and the
distribution and version of every composed plugin. Resuming rebuilds the simulation from that
config and continues bit for bit: the result equals that of an uninterrupted run to round-off
(in practice exactly). A resume whose config differs from the checkpoint's, or whose plugins
come from other distributions or versions, is refused with the differences.

The file is a pickle: load only checkpoints your own runs wrote.
"""

from __future__ import annotations

import copy
import math
import os
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sphframe.config.models import parse_every
from sphframe.errors import ResumeRefused
from sphframe.interfaces.observer import Observer
from sphframe.io.folder import (
    CHECKPOINT_FILE,
    CHECKPOINT_FOLDER,
    TMP_PATTERN,
    check_name_lengths,
    has_checkpoint,
    pid_alive,
)

FORMAT_VERSION = 1
FOLDER = CHECKPOINT_FOLDER
FILE = CHECKPOINT_FILE


def _guard(sim: Any) -> Any:
    from sphframe.solver.guard import StabilityGuard

    return next((ob for ob in sim.observers if isinstance(ob, StabilityGuard)), None)


def _resolved(cfg: Any) -> dict[str, Any]:
    """The config as compared on resume (the output folder aside)."""
    from sphframe.config.pipeline import to_dict

    data = to_dict(cfg)
    data.get("output", {}).pop("folder", None)
    return data


class Checkpointer(Observer):
    """Writes a checkpoint into ``writer``'s (temporary) folder every ``every`` simulated
    seconds or ``steps`` steps. Put it after the output writer, so that its record of the
    snapshots includes this step's."""

    def __init__(self, writer: Any, every: Any, config: Any, command: str = ""):
        self.writer = writer
        self.every_t, self.every_steps = parse_every(every)
        self.config = config
        self.command = command
        self.written = 0
        self.last_step = -1
        self._next_t = math.inf
        self._guard_state: dict[str, Any] | None = None

    def restore(self, data: dict[str, Any]) -> None:
        """Continue the run that wrote checkpoint ``data`` (what :func:`load` returns): at
        ``on_start`` the stability guard gets back the reference scales it took at the run's
        real start. That happens here, not in the guard, because the guard looks first (it is
        the first observer) and would take new scales from the resumed state."""
        self._guard_state = data.get("guard")

    @property
    def enabled(self) -> bool:
        return self.every_t is not None or self.every_steps is not None

    def on_start(self, sim: Any) -> None:
        t = sim.state.t
        if self.every_t is not None:
            self._next_t = (math.floor(t / self.every_t * (1 + 1e-12)) + 1) * self.every_t
        if self._guard_state is not None:
            guard = _guard(sim)
            if guard is not None:
                guard.load_state_dict(self._guard_state)
            self._guard_state = None

    def on_step(self, sim: Any) -> None:
        st = sim.state
        due = False
        if self.every_steps is not None and st.step % self.every_steps == 0:
            due = True
        if self.every_t is not None and st.t >= self._next_t * (1 - 1e-9):
            due = True
            while self._next_t <= st.t * (1 + 1e-9):
                self._next_t += self.every_t
        if due:
            self.write(sim)

    def on_end(self, sim: Any, result: Any) -> None:
        folder = self.writer.folder if self.writer.committed else self.writer.tmp
        if folder is not None:
            ck = Path(folder) / FOLDER
            for f in (ck / FILE, ck / (FILE + ".part")):
                if f.exists():
                    f.unlink()
            if ck.is_dir():
                ck.rmdir()

    def write(self, sim: Any) -> Path | None:
        """Write the current state (atomically: a temporary file renamed over the last)."""
        from sphframe.io.manifest import plugin_info
        from sphframe.version import __version__

        if self.writer.tmp is None or sim.state is None:
            return None
        if sim.state.step == self.last_step:
            return Path(self.writer.tmp) / FOLDER / FILE
        guard = _guard(sim)
        data = {
            "format": FORMAT_VERSION,
            "sphframe": __version__,
            "config": _resolved(self.config),
            "plugins": plugin_info(self.config),
            "folder": str(Path(self.writer.folder).absolute()),
            "command": self.command,
            "checkpoint_every": [self.every_t, self.every_steps],
            "sim": sim.state_dict(),
            "writer": self.writer.state_dict(),
            "guard": guard.state_dict() if guard is not None else None,
        }
        folder = Path(self.writer.tmp) / FOLDER
        folder.mkdir(exist_ok=True)
        part = folder / (FILE + ".part")
        with open(part, "wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(part, folder / FILE)
        self.written += 1
        self.last_step = sim.state.step
        return folder / FILE


# ---- resuming -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Resume:
    """A killed or interrupted run to continue: ``folder`` is the temporary folder that holds
    its checkpoint (and its snapshots so far), ``data`` what :func:`load` read from it.
    :class:`sphframe.session.session.RunSession` takes one and restores the simulation, the
    output writer and the guard from it."""

    folder: Path
    data: dict[str, Any]

    @classmethod
    def find(cls, run_dir: str | Path) -> Resume:
        """The checkpoint of ``run_dir`` (see :func:`locate`), read; ``ResumeRefused`` (a
        ``ConfigError``) when there is none or it cannot be read."""
        folder = locate(run_dir)
        return cls(Path(folder), load(folder))

    def claim(self) -> Resume:
        """This resume with the dead run's ``.NAME.tmp-PID`` renamed to this process's id, once
        it is accepted and before anything is built (a rename is atomic): a second resume of
        the same run then finds a live run's folder, or none, and is refused with exit 2
        instead of failing when it tries to adopt the folder. ``ResumeRefused`` when another
        process took it first."""
        return Resume(_claim(self.folder), self.data)

    @property
    def output_folder(self) -> Path:
        """The folder the run was writing (and a resumed run writes): the sibling that the
        temporary folder ``.NAME.tmp-PID`` is named for, wherever the resume is started from
        (a relative ``--out`` was recorded relative to the first run's working folder)."""
        m = TMP_PATTERN.match(self.folder.name)
        if m:
            return self.folder.absolute().parent / m["name"]
        return Path(self.data["folder"]).absolute()

    @property
    def command(self) -> str:
        """The command that started the run (the manifest records it, not the resume)."""
        return self.data["command"]

    def config(self) -> dict[str, Any]:
        """The run's resolved config (a copy: validating it must not change the checkpoint)."""
        return copy.deepcopy(self.data["config"])

    def verify(self, cfg: Any) -> None:
        """Refuse (``ConfigError``) continuing it with a config or plugins other than its own."""
        verify(self.data, cfg)


def _claim(folder: Path) -> Path:
    """``folder`` (a dead run's ``.NAME.tmp-PID``) renamed to this process's temporary name."""
    folder = folder.absolute()
    m = TMP_PATTERN.match(folder.name)
    if m is None or int(m["pid"]) == os.getpid():
        return folder
    mine = folder.with_name(f".{m['name']}.tmp-{os.getpid()}")
    try:
        os.rename(folder, mine)
    except FileNotFoundError:
        raise ResumeRefused(
            [f"--resume: another process took up {folder} first (look for .{m['name']}.tmp-*)"]
        ) from None
    except OSError as exc:
        raise ResumeRefused([f"--resume: cannot take up {folder}: {exc.strerror}"]) from None
    return mine


def locate(run_dir: str | Path) -> Path:
    """The temporary folder holding the checkpoint of ``run_dir``: the folder itself if it
    has one, else the ``.NAME.tmp-PID`` sibling of a dead run that has one (the newest)."""
    p = Path(run_dir)
    check_name_lengths(p, "--resume", temporary=False)
    if has_checkpoint(p):
        m = TMP_PATTERN.match(p.name)
        if m and pid_alive(int(m["pid"])):
            raise ResumeRefused(
                [f"--resume: {p} belongs to a run that is still going (process {m['pid']})"]
            )
        return p
    parent = p.parent if str(p.parent) else Path(".")
    found: list[Path] = []
    alive: list[Path] = []
    if parent.is_dir():
        for q in parent.iterdir():
            m = TMP_PATTERN.match(q.name)
            if m and m["name"] == p.name and has_checkpoint(q):
                (alive if pid_alive(int(m["pid"])) else found).append(q)
    if found:
        return max(found, key=lambda q: (q / FOLDER / FILE).stat().st_mtime)
    if alive:
        pid = TMP_PATTERN.match(alive[0].name)["pid"]  # type: ignore[index]  # matched above
        raise ResumeRefused(
            [f"--resume: the run writing {p} is still going (process {pid}, {alive[0]})"]
        )
    if (p / "manifest.json").is_file():
        raise ResumeRefused([f"--resume: {p} is a finished run; there is nothing to resume"])
    raise ResumeRefused(
        [
            f"--resume: no checkpoint for {p} (looked in {p}/{FOLDER} and in "
            f"{parent}/.{p.name}.tmp-*/{FOLDER}); a run writes checkpoints only "
            f"with output.checkpoint_every set"
        ]
    )


def load(folder: str | Path) -> dict[str, Any]:
    path = Path(folder) / FOLDER / FILE
    try:
        with open(path, "rb") as fh:
            data = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
        raise ResumeRefused(
            [f"--resume: cannot read {path} ({type(exc).__name__}: {exc})"]
        ) from None
    if not isinstance(data, dict) or data.get("format") != FORMAT_VERSION:
        raise ResumeRefused([f"--resume: {path} is not a checkpoint of format {FORMAT_VERSION}"])
    return data


def _diff(a: Any, b: Any, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            sub = f"{path}.{k}" if path else str(k)
            if k not in a:
                out.append(f"{sub}: not in the checkpoint, {b[k]!r} now")
            elif k not in b:
                out.append(f"{sub}: {a[k]!r} in the checkpoint, not set now")
            else:
                out += _diff(a[k], b[k], sub)
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in _diff(x, y, f"{path}[{i}]")
        ]
    return [] if a == b else [f"{path}: {a!r} in the checkpoint, {b!r} now"]


def verify(data: dict[str, Any], cfg: Any) -> None:
    """Refuse (``ConfigError``) a resume whose config or plugins differ from the checkpoint's."""
    from sphframe.config.pipeline import load_config
    from sphframe.errors import ConfigError
    from sphframe.io.manifest import plugin_info

    then = data["config"]
    try:
        # the checkpoint's config as this version resolves it: a field added since it was
        # written (output.frames) takes its default, which is what the run did without it;
        # every field it had keeps its value, so a changed one is still found
        then = _resolved(load_config(copy.deepcopy(then)))
    except (ConfigError, ValueError):
        pass  # it no longer validates: compared as stored, the differences say why
    problems = [f"--resume: config changed: {d}" for d in _diff(then, _resolved(cfg))]
    now = plugin_info(cfg)
    for d in _diff(data["plugins"], now):
        problems.append(f"--resume: plugin changed: {d}")
    if problems:
        raise ResumeRefused(
            problems
            + [
                "--resume: a checkpoint continues only the run that "
                "wrote it; start a new run instead"
            ]
        )
