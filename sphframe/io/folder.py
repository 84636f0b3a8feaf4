"""The run-folder protocol that the output writer, the checkpoint and the CLI share.

A run's folder is named from ``output.folder`` (``{scene}``, ``{time}``), refused before the run
when it cannot be written or already holds something, and assembled in a hidden temporary sibling
``.NAME.tmp-PID`` that is renamed into place at the end. A temporary folder whose process is gone
is stale: swept, unless it holds a checkpoint (``sphframe run --resume`` continues it).
"""

from __future__ import annotations

import os
import re
import shutil
from datetime import datetime
from pathlib import Path

from sphframe.errors import ConfigError

#: where a checkpoint lives inside a run folder
CHECKPOINT_FOLDER = "checkpoint"
CHECKPOINT_FILE = "checkpoint.pkl"


def has_checkpoint(folder: str | Path) -> bool:
    """Whether ``folder`` (a run folder or its temporary sibling) holds a checkpoint."""
    return (Path(folder) / CHECKPOINT_FOLDER / CHECKPOINT_FILE).is_file()


TIME_FORMAT = "%Y%m%d-%H%M%S"


def expand_folder(template: str, scene: str, now: datetime | None = None) -> Path:
    """``output.folder`` with ``{scene}`` and ``{time}`` (local time, YYYYmmdd-HHMMSS) filled."""
    now = now or datetime.now()
    try:
        return Path(template.format(scene=scene, time=now.strftime(TIME_FORMAT)))
    except (KeyError, IndexError, ValueError) as exc:
        raise ConfigError(
            [
                f"output.folder: cannot expand {template!r} ({exc}); "
                "only {scene} and {time} are known"
            ]
        ) from None


def nonempty_dir(p: Path) -> bool:
    return p.is_dir() and any(p.iterdir())


def resolve_folder(
    template: str, scene: str, explicit: bool = False, now: datetime | None = None
) -> Path:
    """The folder a run will write: ``template`` with ``{scene}`` and ``{time}`` expanded.

    A folder that exists and is not empty is refused (``ConfigError``) before the run, unless
    the template has ``{time}`` and was not given explicitly (``--out``): then it gets a
    ``-2``, ``-3`` ... suffix (two runs started in the same second).
    """
    folder = expand_folder(template, scene, now)
    unique = "{time}" in template and not explicit
    out = template if explicit else None
    where = "--out" if out is not None else "output.folder"
    check_writable(folder, where)
    if nonempty_dir(folder):
        if not unique:
            where = "--out" if out is not None else "output.folder"
            raise ConfigError(
                [f"{where}: {folder} exists and is not empty; remove it or choose another folder"]
            )
        base, k = folder, 2
        while folder.exists():
            folder = base.with_name(f"{base.name}-{k}")
            k += 1
    return folder


#: what the temporary name ``.NAME.tmp-PID`` adds to a run folder's name: the dot, ``.tmp-``
#: and a process id of up to 7 digits (Linux's largest pid_max is 4,194,304)
TMP_NAME_EXTRA = 1 + len(".tmp-") + 7


def name_max(folder: Path) -> int:
    """The longest file name, in bytes, the file system holding ``folder`` takes (255 where it
    cannot be asked)."""
    for anc in folder.absolute().parents:  # the nearest that exists (asking a name too long
        try:  # for the file system raises)
            return int(os.pathconf(anc, "PC_NAME_MAX"))
        except (OSError, ValueError):
            continue
    return 255


def check_name_lengths(folder: Path, where: str, temporary: bool = True) -> None:
    """Refuse a folder whose name (or a parent's) is longer than the file system takes;
    ``temporary``: the run is assembled in the hidden ``.NAME.tmp-PID`` beside it, which must
    fit too."""
    limit = name_max(folder)
    for part in folder.parts[:-1]:
        if len(os.fsencode(part)) > limit:
            raise ConfigError(
                [
                    f"{where}: the folder name {part[:40]}... is "
                    f"{len(os.fsencode(part))} bytes; this file system takes at "
                    f"most {limit}"
                ]
            )
    size = len(os.fsencode(folder.name))
    room = limit - (TMP_NAME_EXTRA if temporary else 0)
    if size > room:
        why = (
            f"a file system name holds {limit} bytes, and the run is assembled in the hidden "
            ".NAME.tmp-PID beside it"
            if temporary
            else "the file system's limit"
        )
        raise ConfigError(
            [
                f"{where}: the folder name {folder.name[:40]}... is {size} bytes; "
                f"at most {room} fit ({why})"
            ]
        )


def check_writable(folder: Path, where: str) -> None:
    """Refuse, before the run, a folder that cannot be created: under a regular file, or
    in a place this user may not write (a read-only file system included); ``where`` names
    the setting in the message."""
    check_name_lengths(folder, where)
    if folder.exists() and not folder.is_dir():
        raise ConfigError([f"{where}: {folder} exists and is not a folder"])
    anc = folder.absolute().parent
    while not anc.exists() and anc != anc.parent:
        if anc.is_symlink():
            raise ConfigError([f"{where}: {anc} is a broken symbolic link"])
        anc = anc.parent
    if not anc.is_dir():
        raise ConfigError([f"{where}: cannot create {folder}: {anc} is a file, not a folder"])
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError([f"{where}: cannot create {folder}: {anc} is not writable"])


#: the hidden temporary sibling a run is assembled in: ``.NAME.tmp-PID``
TMP_PATTERN = re.compile(r"^\.(?P<name>.+)\.tmp-(?P<pid>\d+)$")


def pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    except OverflowError:
        return False
    return True


def stale_temporaries(parent: Path) -> list[Path]:
    """The temporary run folders (``.NAME.tmp-PID``) in ``parent`` whose process is gone."""
    out = []
    try:
        entries = list(Path(parent).iterdir())
    except OSError:
        return []
    for p in entries:
        m = TMP_PATTERN.match(p.name)
        if m and p.is_dir() and not p.is_symlink() and not pid_alive(int(m["pid"])):
            out.append(p)
    return sorted(out)


def sweep_stale(parent: Path) -> tuple[list[Path], list[Path]]:
    """Remove the stale temporary folders of dead runs in ``parent``; those that hold a
    checkpoint are kept (``sphframe run --resume`` continues them). Returns (removed, kept)."""
    removed: list[Path] = []
    kept: list[Path] = []
    for p in stale_temporaries(parent):
        if has_checkpoint(p):
            kept.append(p)
            continue
        shutil.rmtree(p, ignore_errors=True)
        (kept if p.exists() else removed).append(p)
    return removed, kept
