"""The compiled-loop helpers: a cache of generated modules that numba can cache on disk, and
parallel loops with a serial twin for small sizes.

The pair loops are generated (:mod:`sphframe.compile.fusion`) with the kernel's shape functions
and the terms' pair functions compiled in. Why generate a module instead of passing the
functions straight into one ``@njit(cache=True)`` loop (or closing over them in a factory)?
Both compile and run fast, but numba's on-disk cache never hits for them: the type of a
function argument (or closure cell) is specific to one process, so every process compiles
again and appends another entry to the cache index (past 128 entries saving it fails, numba
issues #6251 and #9348). A generated module instead binds the functions as *module globals*
imported by name from their own modules, the one pattern numba's cache handles
(:func:`import_generated` writes it once and imports it). Later processes find the module and
its cache: no compilation. Functions that cannot be imported by name (defined in ``__main__``
or a notebook) still work, bound when the module is executed and compiled per process.

The generated modules live in ``$SPHFRAME_CACHE_DIR`` (default ``~/.cache/sphframe/jit``);
their names carry a hash of their source, of the modules they import from and of numba's
version, so a change to any of them makes a new module instead of reusing a stale cache. The
stale ones stay until ``sphframe cache clear`` removes them (:mod:`sphframe.compile.cache`).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import tempfile
import types
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

_PACKAGE = "_sphframe_jit"

#: The one size threshold of the parallel loops, in rows of a pair loop: below that much work
#: a ``parallel=True`` loop runs its serial twin (:func:`runs_serial`). A parallel region costs
#: a wake-up of every thread; on 2 cores that is ~10 us when they are idle but several
#: milliseconds when another process holds a core (every region waits for the slowest
#: thread), which dwarfs the work of a few thousand particles. Override with
#: ``SPHFRAME_SERIAL_BELOW``.
SERIAL_BELOW = int(os.environ.get("SPHFRAME_SERIAL_BELOW", "4096"))

#: A pair loop's work is its listed pairs as much as its rows: the Adami wall loop of a 12k dam
#: break has 2,400 rows but 45,000 pairs (0.2 ms serial), so it goes parallel. A row of a pair
#: loop (or of the neighbour search) costs about as much as this many listed pairs; a row of a
#: per-particle pass (an integrator's update, one of the guard's counts) about one.
PAIRS_PER_ROW = 8


def runs_serial(rows: int, pairs: int | None = None) -> bool:
    """Whether a parallel loop over ``rows`` rows runs its serial twin: with less work than
    :data:`SERIAL_BELOW` rows of a pair loop, ``SERIAL_BELOW * PAIRS_PER_ROW`` listed pairs.
    A pair loop (``pairs``: its listed pairs) is also serial below half :data:`SERIAL_BELOW`
    rows; a per-particle pass (``pairs=None``) counts a pair a row.

    The row floor keeps the small scenes (the README's dam break, 2,120 particles) serial: on
    a machine where another process holds a core, their parallel pair loops made that run 11x
    slower (32 s against 2.8 s). The passes' bar, measured on the 10,104-particle dam break (2
    cores): threaded from 4,096 rows, its dozen passes a step saved nothing on an idle machine
    (2.00 against 2.01 ms a step) and made the step 7x slower with one other busy process (182
    against 24 ms, median); at 100k particles, threaded, they save 4 % idle (20.8 against
    21.7 ms)."""
    if pairs is None:
        return rows < SERIAL_BELOW * PAIRS_PER_ROW
    return rows < SERIAL_BELOW // 2 or pairs < SERIAL_BELOW * PAIRS_PER_ROW


def _size(args) -> int:
    """Particle count of a call: the length of its first array argument."""
    for a in args:
        shape = getattr(a, "shape", None)
        if shape:
            return shape[0]
    return 0


def cache_dir() -> Path:
    env = os.environ.get("SPHFRAME_CACHE_DIR")
    base = Path(env) if env else Path.home() / ".cache" / "sphframe" / "jit"
    try:
        base.mkdir(parents=True, exist_ok=True)
        probe = base / ".write-test"
        probe.touch()
        probe.unlink()
    except OSError:  # read-only home: fall back to a per-user temporary folder
        base = Path(tempfile.gettempdir()) / f"sphframe-jit-{os.getuid()}"
        base.mkdir(parents=True, exist_ok=True)
    return base


def _import_path(f: Any) -> tuple[str, str] | None:
    """(module, name) under which the njit function ``f`` can be imported, or None."""
    py = getattr(f, "py_func", None)
    if py is None:
        return None
    mod, name = py.__module__, py.__qualname__
    if mod == "__main__" or "<" in name or "." in name:
        return None
    try:
        obj = getattr(importlib.import_module(mod), name, None)
    except Exception:  # noqa: BLE001 - unimportable: compile per process instead
        return None
    return (mod, name) if obj is f else None


def _module_source_hash(modname: str) -> str:
    mod = sys.modules.get(modname) or importlib.import_module(modname)
    source = inspect.getsourcefile(mod)
    try:
        return hashlib.sha1(Path(source).read_bytes()).hexdigest() if source else "nosource"
    except OSError:
        return "nosource"


def _ensure_package(root: Path) -> None:
    if _PACKAGE not in sys.modules:
        pkg = types.ModuleType(_PACKAGE)
        pkg.__path__ = [str(root)]
        sys.modules[_PACKAGE] = pkg


def import_generated(name: str, src: str) -> types.ModuleType:
    """Write the generated module ``name`` into :func:`cache_dir` (once: numba's cache is
    keyed to the file's mtime, so it is never rewritten) and import it."""
    root = cache_dir()
    path = root / f"{name}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    _ensure_package(root)
    full = f"{_PACKAGE}.{name}"
    mod = sys.modules.get(full)
    if mod is None:
        spec = importlib.util.spec_from_file_location(full, path)
        assert spec is not None and spec.loader is not None, "a .py file has a source loader"
        mod = importlib.util.module_from_spec(spec)
        sys.modules[full] = mod
        spec.loader.exec_module(mod)
        from sphframe.compile.cache import mark_used

        mark_used(path)
    return mod


def function_imports(functions: Mapping[str, Callable]) -> tuple[list[str], bool]:
    """The lines of a generated module that bind each njit function of ``functions`` (name in
    the module -> function): an import by name, or, for a function that cannot be imported
    (defined in ``__main__`` or a notebook), ``name = _bound[name]``, bound when
    :func:`generated_module` executes it; and whether every one was imported (only then can
    numba cache the module's functions)."""
    lines, cacheable = [], True
    for name, f in functions.items():
        path = _import_path(f)
        if path is None:
            cacheable = False
            lines.append(f"{name} = _bound[{name!r}]")
        else:
            lines.append(f"from {path[0]} import {path[1]} as {name}")
    return lines, cacheable


def generated_module(stem: str, src: str, functions: Mapping[str, Callable]) -> types.ModuleType:
    """The module of generated source ``src``, which binds ``functions`` with the lines of
    :func:`function_imports`. When all can be imported by name it is written to
    :func:`cache_dir` as ``<stem>_<digest>`` and imported (:func:`import_generated`), cached on
    disk by numba; the digest covers the source, numba's version and the source of this module
    (the generated code calls :func:`sized_loop`) and of the functions' modules, so a change to
    any of them makes a new module. Otherwise it is executed per process, not cached."""
    import numba

    paths = [_import_path(f) for f in functions.values()]
    if any(p is None for p in paths):
        mod = types.ModuleType(f"{_PACKAGE}.uncached_{stem}")
        mod.__dict__["_bound"] = dict(functions)
        exec(compile(src, f"<sphframe generated {stem}>", "exec"), mod.__dict__)
        return mod
    modules = sorted({p[0] for p in paths if p is not None})
    digest = hashlib.sha1(
        "\n".join(
            [
                src,
                numba.__version__,
                _module_source_hash(__name__),
                *[m + _module_source_hash(m) for m in modules],
            ]
        ).encode()
    ).hexdigest()[:16]
    return import_generated(f"{stem}_{digest}", src)


class SizedLoop:
    """A ``parallel=True`` njit loop and its serial twin, the same function compiled without
    threads (``prange`` runs as ``range``): calling it chooses as :func:`runs_serial` does for
    a per-particle pass over the rows of its first array argument; :meth:`pick` chooses by rows
    and pairs. The twin is a copy of the function named ``<name>__serial``: numba's on-disk cache
    keys a function by its module, name and line, not by its options, so two compilations of
    one function would share one cache entry and the second would load the first's code."""

    __name__: str  # the function's, set by functools.update_wrapper

    def __init__(self, py_func: Callable, options: dict[str, Any]):
        import numba

        self.parallel = numba.njit(**options)(py_func)
        self.serial = numba.njit(**{**options, "parallel": False})(_renamed(py_func, "__serial"))
        functools.update_wrapper(self, py_func)

    def __call__(self, *args):
        fn = self.serial if runs_serial(_size(args)) else self.parallel
        return fn(*args)

    def pick(self, rows: int, pairs: int | None = None) -> Any:
        """The compiled loop to run over ``rows`` rows (and ``pairs`` listed pairs), as
        :func:`runs_serial` decides."""
        return self.serial if runs_serial(rows, pairs) else self.parallel


def _renamed(py_func: Callable, suffix: str) -> Callable:
    """A copy of ``py_func`` (same code, globals and module) whose name ends in ``suffix``."""
    twin = types.FunctionType(
        py_func.__code__,
        py_func.__globals__,
        py_func.__name__ + suffix,
        py_func.__defaults__,
        py_func.__closure__,
    )
    twin.__qualname__ = py_func.__qualname__ + suffix
    twin.__module__ = py_func.__module__
    twin.__doc__ = py_func.__doc__
    return twin


def sized_loop(cache: bool = True, **options: Any) -> Callable[[Callable], SizedLoop]:
    """Decorator: an njit loop (``options`` are numba.njit's, ``parallel`` defaults to True)
    with its serial twin, parallel from the size :func:`runs_serial` gives (:class:`SizedLoop`).
    The fused pair loops and the cell list's stages get their twins from it too; ``cache=False``
    for a function that numba cannot cache (one executed from a string)."""
    options.setdefault("parallel", True)
    return lambda py_func: SizedLoop(py_func, {"cache": cache, **options})
