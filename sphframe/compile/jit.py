"""Kernel-specialised compiled loops that numba can cache on disk.

A pair loop is written once, generically, with the kernel's shape functions as parameters
named ``w``, ``dwdq`` and/or ``d2wdq2``::

    @kernel_loop(parallel=True)
    def summation_density(w, h, norm, x, m, offsets, indices, rho): ...

and called with the kernel's njit functions: ``summation_density(ck.w, ck.h, ...)``.

Why not pass the functions straight into one ``@njit(cache=True)`` loop (or close over them in
a factory)? Both compile and run fast, but numba's on-disk cache never hits for them: the type
of a function argument (or closure cell) is specific to one process, so every process compiles
again and appends another entry to the cache index (past 128 entries saving it fails, numba
issues #6251 and #9348). Here the first call for a kernel instead writes a tiny module in
which the loop's source is repeated with ``w``/``dwdq`` bound as *module globals* imported from
the kernel's own module — the one pattern numba's cache handles — and imports it. Later
processes find the module and its cache: no compilation. A kernel whose functions cannot be
imported by name (defined in ``__main__`` or a notebook) still works, compiled per process.

The generated modules live in ``$SPHFRAME_CACHE_DIR`` (default ``~/.cache/sphframe/jit``);
their names carry a hash of the loop's module, the kernel's module and numba's version, so a
change to any of them makes a new module instead of reusing a stale cache. The stale ones stay
until ``sphframe cache clear`` removes them (:mod:`sphframe.compile.cache`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import tempfile
import textwrap
import types
from pathlib import Path
from typing import Any, Callable, Mapping

KERNEL_PARAMS = ("w", "dwdq", "d2wdq2")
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
    try:
        return hashlib.sha1(Path(inspect.getsourcefile(mod)).read_bytes()).hexdigest()
    except (TypeError, OSError):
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
    digest = hashlib.sha1("\n".join(
        [src, numba.__version__, _module_source_hash(__name__),
         *[m + _module_source_hash(m) for m in modules]]).encode()).hexdigest()[:16]
    return import_generated(f"{stem}_{digest}", src)


class KernelLoop:
    """A generic loop; calling it runs the version specialised for the kernel passed in."""

    def __init__(self, py_func: Callable, options: dict[str, Any]):
        self.py_func = py_func
        self.options = options
        self.params = list(inspect.signature(py_func).parameters)
        self.kernel_pos = tuple(i for i, p in enumerate(self.params) if p in KERNEL_PARAMS)
        if not self.kernel_pos:
            raise TypeError(f"{py_func.__qualname__} has no kernel parameter "
                            f"({', '.join(KERNEL_PARAMS)})")
        self._rest_pos = tuple(i for i in range(len(self.params)) if i not in self.kernel_pos)
        self._specialised: dict[tuple[int, ...], tuple[Any, tuple]] = {}
        functools.update_wrapper(self, py_func)

    def __call__(self, *args):
        kf = tuple(args[i] for i in self.kernel_pos)
        key = tuple(map(id, kf))
        hit = self._specialised.get(key)
        if hit is None:
            hit = (*self.specialise(kf), kf)  # keep kf alive so its ids stay unique
            self._specialised[key] = hit
        rest = [args[i] for i in self._rest_pos]
        fn = hit[1] if hit[1] is not None and _size(rest) < SERIAL_BELOW else hit[0]
        return fn(*rest)

    # ---- code generation --------------------------------------------------------------
    def _body(self, name: str | None = None) -> str:
        src = textwrap.dedent(inspect.getsource(self.py_func))
        fdef = ast.parse(src).body[0]
        assert isinstance(fdef, ast.FunctionDef)
        fdef.decorator_list = []
        fdef.args.args = [a for a in fdef.args.args if a.arg not in KERNEL_PARAMS]
        if name:
            fdef.name = name
        return ast.unparse(fdef)

    @property
    def has_serial_twin(self) -> bool:
        return bool(self.options.get("parallel"))

    def source(self, kernel_funcs: tuple, cache: bool) -> str:
        template = self.py_func.__module__
        opts = ", ".join(f"{k}={v!r}" for k, v in sorted(self.options.items()))
        lines = [
            f"# generated by sphframe.jit from {template}.{self.py_func.__name__}",
            "import importlib",
            "import numba",
            # import_module, not `import a.b as t`: a package may shadow a submodule's name
            f"_template = importlib.import_module({template!r})",
            "globals().update({k: v for k, v in vars(_template).items() if not k.startswith('__')})",
        ]
        for pos, f in zip(self.kernel_pos, kernel_funcs):
            name = self.params[pos]
            path = _import_path(f) if cache else None
            lines.append(f"from {path[0]} import {path[1]} as {name}" if path else f"{name} = None")
        lines.append(f"@numba.njit(cache={cache}, {opts})" if opts else f"@numba.njit(cache={cache})")
        lines.append(self._body())
        if self.has_serial_twin:
            serial = {**self.options, "parallel": False}
            sopts = ", ".join(f"{k}={v!r}" for k, v in sorted(serial.items()))
            lines.append(f"@numba.njit(cache={cache}, {sopts})")
            lines.append(self._body(self.py_func.__name__ + "__serial"))
        return "\n".join(lines) + "\n"

    def specialise(self, kernel_funcs: tuple) -> Any:
        import numba

        paths = [_import_path(f) for f in kernel_funcs]
        cache = all(p is not None for p in paths)
        src = self.source(kernel_funcs, cache)
        tag = "_".join(p[1] if p else "anon" for p in paths)
        if not cache:
            mod = types.ModuleType(f"{_PACKAGE}.uncached")
            exec(compile(src, f"<sphframe.jit {self.py_func.__qualname__}>", "exec"), mod.__dict__)
            for pos, f in zip(self.kernel_pos, kernel_funcs):
                mod.__dict__[self.params[pos]] = f
            return self._pair(mod)
        digest = hashlib.sha1("\n".join([
            src, _module_source_hash(self.py_func.__module__),
            *[_module_source_hash(p[0]) for p in paths], numba.__version__,
            _module_source_hash("sphframe.ops.pairs")]).encode()).hexdigest()[:12]
        name = f"{self.py_func.__module__.replace('.', '_')}__{self.py_func.__name__}__{tag}_{digest}"
        return self._pair(import_generated(name, src))

    def _pair(self, mod) -> tuple[Any, Any]:
        """(parallel function, serial twin or None) of a generated module."""
        name = self.py_func.__name__
        return getattr(mod, name), getattr(mod, name + "__serial", None)


class SizedLoop:
    """A ``parallel=True`` njit loop and its serial twin, the same function compiled without
    threads (``prange`` runs as ``range``): calling it chooses as :func:`runs_serial` does for
    a per-particle pass over the rows of its first array argument; :meth:`pick` chooses by rows
    and pairs. The twin is a copy of the function named ``<name>__serial``: numba's on-disk cache
    keys a function by its module, name and line, not by its options, so two compilations of
    one function would share one cache entry and the second would load the first's code."""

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
    twin = types.FunctionType(py_func.__code__, py_func.__globals__, py_func.__name__ + suffix,
                              py_func.__defaults__, py_func.__closure__)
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


def kernel_loop(**options: Any) -> Callable[[Callable], KernelLoop]:
    """Decorator for a loop that takes kernel shape functions (``w``, ``dwdq``, ``d2wdq2``)
    as parameters; ``options`` are numba.njit's (``parallel``, ``fastmath``, ...), and the
    specialised versions are always cached."""
    options.pop("cache", None)

    def deco(py_func: Callable) -> KernelLoop:
        return KernelLoop(py_func, options)

    return deco
