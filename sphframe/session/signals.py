"""SIGINT, SIGTERM and SIGHUP end a run the same way: at the next step boundary, cleanly.

``timeout``, ``kill``, CI runners and batch schedulers stop a process with SIGTERM, a closed
terminal sends SIGHUP, Ctrl-C sends SIGINT. While a run steps, :class:`StopOnSignal` only
notes the signal; after the step in progress (and every observer of it) it raises
:class:`Interrupted`, so the state is whole: the output writer then removes its temporary
folder, or, when checkpoints are on, a final checkpoint is written first. Before the first
step has finished (compiling can take seconds), or at a second signal, it raises at once.
The exit status is 128 + the signal number: 130 (SIGINT), 143 (SIGTERM), 129 (SIGHUP).
"""

from __future__ import annotations

import signal
import threading
from typing import Any

from sphframe.interfaces.observer import Observer

SIGNALS = tuple(
    s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None
)


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal; ``exit_code`` = 128 + its number."""

    def __init__(self, signum: int):
        self.signum = int(signum)
        self.name = signal.Signals(signum).name
        self.exit_code = 128 + self.signum
        super().__init__(self.name)


class StopOnSignal(Observer):
    """Turns SIGINT/SIGTERM/SIGHUP into :class:`Interrupted` at a step boundary (put it last
    among the observers). ``install()`` / ``uninstall()`` (or use it as a context manager);
    it does nothing outside the main thread, where Python cannot install handlers."""

    def __init__(self) -> None:
        self.pending: int | None = None
        self.in_loop = False
        self._old: dict[int, Any] = {}

    def install(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def uninstall(self) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}

    def __enter__(self) -> StopOnSignal:
        return self.install()

    def __exit__(self, *exc: Any) -> None:
        self.uninstall()

    def _handler(self, signum: int, frame: Any) -> None:
        if self.pending is not None or not self.in_loop:
            raise Interrupted(signum)
        self.pending = signum

    def on_start(self, sim: Any) -> None:
        self.in_loop = False

    def on_step(self, sim: Any) -> None:
        self.in_loop = True
        if self.pending is not None:
            signum, self.pending = self.pending, None
            self.in_loop = False  # a second signal while we clean up: at once
            raise Interrupted(signum)
