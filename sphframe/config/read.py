"""Reading a config file without a traceback or a hang, whatever the path points at.

:func:`read_toml` refuses, with a ``ConfigError`` naming the path and the reason: a missing
file, a folder, a symlink loop, a FIFO, socket or device (opening a FIFO would block until a
writer appears), an unreadable file, a file over :data:`MAX_BYTES`, text that is not UTF-8 or
not TOML, and tables or arrays nested more than :data:`MAX_DEPTH` levels deep (Python's TOML
parser recurses per level and would otherwise end in a ``RecursionError``).
"""

from __future__ import annotations

import errno
import os
import stat
import sys
import tomllib
from pathlib import Path
from typing import Any

from sphframe.errors import ConfigError

#: largest config file read [bytes]
MAX_BYTES = 16 * 1024 * 1024
#: deepest nesting of tables and arrays accepted
MAX_DEPTH = 32


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a folder, not a TOML file"
    if stat.S_ISFIFO(mode):
        return "is a FIFO (named pipe), not a regular file"
    if stat.S_ISSOCK(mode):
        return "is a socket, not a regular file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "is a device, not a regular file"
    return "is not a regular file"


def read_text(path: str | Path) -> str:
    """The text of a regular config file (see the module docstring for what is refused)."""
    path = Path(path)
    try:
        st = os.stat(path)  # follows symlinks; ELOOP for a loop
    except FileNotFoundError:
        try:
            os.lstat(path)
            raise ConfigError([f"{path}: is a symbolic link to a missing file"]) from None
        except FileNotFoundError:
            raise ConfigError([f"{path}: no such file"]) from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ConfigError([f"{path}: symbolic link loop"]) from None
        raise ConfigError([f"{path}: cannot read ({exc.strerror or exc})"]) from None
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError([f"{path}: {_kind(st.st_mode)}"])
    if st.st_size > MAX_BYTES:
        raise ConfigError(
            [f"{path}: {st.st_size:,} bytes; a config may have at most {MAX_BYTES:,}"]
        )
    try:
        # O_NONBLOCK: should the path have been swapped for a FIFO since the stat, opening it
        # does not wait for a writer; the fstat below then refuses it
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ConfigError([f"{path}: symbolic link loop"]) from None
        raise ConfigError([f"{path}: cannot read ({exc.strerror or exc})"]) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ConfigError([f"{path}: {_kind(st.st_mode)}"])
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError([f"{path}: cannot read ({exc.strerror or exc})"]) from None
    finally:
        os.close(fd)
    if len(data) > MAX_BYTES:
        raise ConfigError([f"{path}: larger than {MAX_BYTES:,} bytes"])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})"]) from None


def _depth(obj: Any, limit: int) -> int:
    """Nesting depth of dicts/lists, counting at most to ``limit + 1`` (no deep recursion)."""
    stack = [(obj, 1)]
    deepest = 0
    while stack:
        node, d = stack.pop()
        if isinstance(node, (dict, list)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            items = node.values() if isinstance(node, dict) else node
            stack.extend((v, d + 1) for v in items)
    return deepest


def _bracket_depth(text: str) -> int:
    """An upper bound of the nesting depth, counted from brackets and braces outside strings
    and comments (so the parser is never asked to recurse deeper than it can)."""
    depth = deepest = 0
    quote = None
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if text.startswith(quote, i):
                i += len(quote)
                quote = None
                continue
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            quote = c * 3 if text.startswith(c * 3, i) else c
            i += len(quote)
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return deepest


def loads(text: str, where: str) -> dict[str, Any]:
    """Parse TOML text with the limits above; ``where`` names the source in messages."""
    if _bracket_depth(text) > MAX_DEPTH + 1:  # +1: a table header's brackets
        raise ConfigError([f"{where}: nested more than {MAX_DEPTH} levels deep"])
    limit = sys.getrecursionlimit()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{where}: not valid TOML ({exc})"]) from None
    except RecursionError:
        raise ConfigError([f"{where}: nested too deeply (recursion limit {limit})"]) from None
    if _depth(data, MAX_DEPTH) > MAX_DEPTH:
        raise ConfigError([f"{where}: nested more than {MAX_DEPTH} levels deep"])
    return data


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read and parse a TOML config file safely (see the module docstring); a gauge's relative
    ``reference.file`` is taken relative to the file's folder
    (:func:`sphframe.config.gauges.resolve_reference_files`)."""
    from sphframe.config.gauges import resolve_reference_files

    data = loads(read_text(path), str(path))
    resolve_reference_files(data, Path(path).parent)
    return data
