"""The on-disk cache of generated jit modules (:mod:`sphframe.compile.jit`): what is in it, and
removing what is no longer used.

Every generated module ``NAME.py`` has numba's cache files next to it
(``__pycache__/NAME.*.nbi``/``.nbc``). A module is never rewritten (numba keys its cache to the
file's modification time), so its last use is kept in a separate stamp, ``NAME.used``, touched
the first time a process imports it. A new sphframe, kernel or numba version writes new
modules and leaves the old ones: ``sphframe cache`` shows the total, ``sphframe cache clear
[--older-than DAYS]`` removes modules (with their numba files) not used for that long.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

STAMP = ".used"


@dataclass
class Entry:
    """One generated module and the files that belong to it."""

    name: str
    source: Path
    extras: list[Path] = field(default_factory=list)  # its stamp and numba's files
    last_used: float = 0.0  # seconds since the epoch

    @property
    def size(self) -> int:
        return sum(_size(f) for f in (self.source, *self.extras))


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def mark_used(source: Path) -> None:
    """Record that the generated module ``source`` was imported now (best effort: a read-only
    cache folder only loses the record)."""
    stamp = source.with_suffix(STAMP)
    try:
        stamp.touch()
    except OSError:
        pass


def entries(root: Path) -> list[Entry]:
    """The generated modules in ``root``, oldest use first."""
    numba_files: dict[str, list[Path]] = {}
    cache = root / "__pycache__"
    if cache.is_dir():
        for f in cache.iterdir():
            numba_files.setdefault(f.name.split(".", 1)[0], []).append(f)
    out = []
    for src in root.glob("*.py"):
        name = src.stem
        stamp = src.with_suffix(STAMP)
        extras = [*([stamp] if stamp.exists() else []), *numba_files.get(name, [])]
        used = max((_mtime(f) for f in (stamp, src) if f.exists()), default=0.0)
        out.append(Entry(name, src, extras, used))
    return sorted(out, key=lambda e: e.last_used)


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


@dataclass
class Cleared:
    """What :func:`clear` did: modules removed, bytes freed, files it could not remove."""

    removed: int = 0
    freed: int = 0
    failed: list[tuple[Path, str]] = field(default_factory=list)


def clear(root: Path, older_than_days: float | None = None, now: float | None = None) -> Cleared:
    """Remove the generated modules of ``root`` (all, or those not used for
    ``older_than_days``) with their numba files. A module in use by a running process keeps
    running (its code is loaded); the next process generates and compiles it again. A file
    that cannot be removed (permissions) is reported in ``failed``, the rest go on; its
    module's source is removed last, so a module is either gone or still importable."""
    if older_than_days is not None and not older_than_days >= 0:
        raise ValueError(f"older_than_days = {older_than_days!r}: must be a number >= 0")
    now = time.time() if now is None else now
    out = Cleared()
    for e in entries(root):
        if older_than_days is not None and now - e.last_used < older_than_days * 86400.0:
            continue
        size = e.size
        ok = True
        for f in [*e.extras, e.source]:  # the source last: it is what makes a module
            try:
                os.unlink(f)
            except FileNotFoundError:
                pass
            except OSError as exc:
                out.failed.append((f, exc.strerror or type(exc).__name__))
                ok = False
                break
        if ok:
            out.removed += 1
            out.freed += size
    return out
