"""Plugin registry: discovers the implementations of each interface through entry points.

Verbs: :func:`discover`, :func:`available`, :func:`get`, :func:`info`, :func:`refresh`,
:func:`register`. Discovery is cached, never crashes because one plugin is broken (that plugin is
listed with its error, as xarray's backend registry does), reports a name claimed by two
distributions as a clash instead of resolving it silently, and imports no numba or matplotlib
(first-party plugin modules defer those imports; see :mod:`sphframe.interfaces`).

Clash policy: a name claimed by two third-party distributions is unusable until one is
uninstalled (neither has a better claim; :func:`get` names both). A third-party plugin that
claims the name of a **built-in** (a plugin of sphframe itself) never disables it: the built-in
keeps its name and the other entry point is not loaded; it is listed in the built-in's
``shadowed`` (and by ``sphframe plugins`` as a clash naming both distributions), so that the
default configs keep working and the author knows to rename theirs.

Set ``SPHFRAME_DISABLE_PLUGIN_AUTOLOAD=1`` to load only the plugins that sphframe itself ships
(third-party distributions are then skipped, as pytest's ``PYTEST_DISABLE_PLUGIN_AUTOLOAD``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Literal, overload

from sphframe.errors import PluginError
from sphframe.interfaces import (
    INTERFACES,
    Boundary,
    Equation,
    Integrator,
    Kernel,
    NeighbourSearch,
    Scene,
)
from sphframe.interfaces.plugin import PluginSpec

#: group -> its interface, built once from the interfaces (each ABC names its group)
INTERFACE_OF: dict[str, type[PluginSpec]] = {cls.group: cls for cls in INTERFACES}
#: group -> entry-point group
GROUPS: dict[str, str] = {group: f"sphframe.{group}" for group in INTERFACE_OF}
#: config section -> group, for the groups whose plugins are chosen in a config section
SECTION_GROUPS: dict[str, str] = {
    cls.section: cls.group for cls in INTERFACES if cls.group != "scenes"
}
AUTOLOAD_ENV = "SPHFRAME_DISABLE_PLUGIN_AUTOLOAD"
OWN_DISTRIBUTION = "sphframe"


@dataclass
class PluginInfo:
    """What the registry knows about one plugin (one name in one group)."""

    group: str
    name: str
    value: str
    distribution: str
    version: str
    cls: type[PluginSpec] | None = None
    error: str | None = None
    #: other distributions that claim the same name (a clash when non-empty)
    clash_with: list[str] = field(default_factory=list)
    #: third-party entry points that claim the name of this built-in and are ignored
    shadowed: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        if self.clash_with:
            return "clash"
        return "broken" if self.error else "ok"

    @property
    def summary(self) -> str:
        return self.cls.summary() if self.cls is not None else ""


_cache: dict[str, dict[str, PluginInfo]] = {}
_registered: dict[str, dict[str, type[PluginSpec]]] = {g: {} for g in GROUPS}


def _entry_points(group: str) -> Iterable[Any]:
    """The installed entry points of one group (monkeypatched by the registry tests)."""
    return metadata.entry_points(group=GROUPS[group])


def _dist_of(ep: Any) -> tuple[str, str]:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return "<unknown>", ""
    name = dist.metadata["Name"] if hasattr(dist, "metadata") else getattr(dist, "name", "?")
    return str(name), str(getattr(dist, "version", ""))


def _load(ep: Any, group: str, dist: str, version: str) -> PluginInfo:
    info = PluginInfo(group=group, name=ep.name, value=ep.value, distribution=dist, version=version)
    try:
        obj = ep.load()
    except Exception as exc:  # noqa: BLE001 - a broken plugin must not stop discovery
        info.error = f"{type(exc).__name__}: {exc}"
        return info
    problem = _check_class(obj, group, ep.name)
    if problem:
        info.error = problem
    else:
        info.cls = obj
    return info


def _check_class(obj: Any, group: str, name: str) -> str | None:
    base = INTERFACE_OF[group]
    if not (isinstance(obj, type) and issubclass(obj, base)):
        return f"entry point does not name a subclass of sphframe.interfaces.{base.__name__}"
    try:
        kind = obj.kind_name()
    except TypeError as exc:
        return str(exc)
    if kind != name:
        return f"kind tag {kind!r} differs from entry-point name {name!r}"
    return None


def discover(group: str) -> dict[str, PluginInfo]:
    """All plugins of ``group`` (cached): ok, broken and clashing ones."""
    if group not in GROUPS:
        raise PluginError(f"unknown plugin group {group!r}; groups are {', '.join(GROUPS)}")
    if group in _cache:
        return _cache[group]
    autoload = os.environ.get(AUTOLOAD_ENV, "") in ("", "0")
    found: dict[str, PluginInfo] = {}
    for ep in _entry_points(group):
        dist, version = _dist_of(ep)
        if not autoload and dist != OWN_DISTRIBUTION:
            continue
        if ep.name in found:
            prev = found[ep.name]
            if prev.distribution == dist and prev.value == ep.value:
                continue  # the same distribution seen twice on sys.path
            # a built-in keeps its name: the other claimant is listed as shadowed, not loaded
            if prev.distribution == OWN_DISTRIBUTION and dist != OWN_DISTRIBUTION:
                prev.shadowed.append(f"{dist} {version} ({ep.value})".replace("  ", " "))
                continue
            if dist == OWN_DISTRIBUTION and prev.distribution != OWN_DISTRIBUTION:
                own = _load(ep, group, dist, version)
                own.shadowed.append(
                    f"{prev.distribution} {prev.version} ({prev.value})".replace("  ", " ")
                )
                own.shadowed.extend(prev.clash_with)
                found[ep.name] = own
                continue
            prev.clash_with.append(f"{dist} ({ep.value})")
            continue
        found[ep.name] = _load(ep, group, dist, version)
    for name, cls in _registered[group].items():
        if name in found:
            found[name].clash_with.append(f"registered in-process ({cls.__module__})")
        else:
            found[name] = PluginInfo(
                group=group,
                name=name,
                value=f"{cls.__module__}:{cls.__qualname__}",
                distribution="<in-process>",
                version="",
                cls=cls,
            )
    _cache[group] = found
    return found


def available(group: str) -> list[str]:
    """Names of the usable (loaded, unambiguous) plugins of ``group``, sorted."""
    return sorted(n for n, i in discover(group).items() if i.status == "ok")


def info(group: str, name: str) -> PluginInfo:
    """The :class:`PluginInfo` of one plugin; raises :class:`PluginError` if unknown."""
    plugins = discover(group)
    if name not in plugins:
        raise PluginError(
            f"no {group} plugin named {name!r}; available: {', '.join(available(group)) or 'none'}"
        )
    return plugins[name]


# the class of a known group implements that group's interface (_check_class)
@overload
def get(group: Literal["kernels"], name_or_cls: str | type[PluginSpec]) -> type[Kernel]: ...
@overload
def get(
    group: Literal["neighbour_search"], name_or_cls: str | type[PluginSpec]
) -> type[NeighbourSearch]: ...
@overload
def get(group: Literal["equations"], name_or_cls: str | type[PluginSpec]) -> type[Equation]: ...
@overload
def get(group: Literal["boundaries"], name_or_cls: str | type[PluginSpec]) -> type[Boundary]: ...
@overload
def get(group: Literal["integrators"], name_or_cls: str | type[PluginSpec]) -> type[Integrator]: ...
@overload
def get(group: Literal["scenes"], name_or_cls: str | type[PluginSpec]) -> type[Scene]: ...
@overload
def get(group: str, name_or_cls: str | type[PluginSpec]) -> type[PluginSpec]: ...
def get(group: str, name_or_cls: str | type[PluginSpec]) -> type[PluginSpec]:
    """The plugin class registered as ``name`` (a class is returned as it is, after checking
    that it implements the group's interface)."""
    if isinstance(name_or_cls, type):
        problem = _check_class(name_or_cls, group, name_or_cls.kind_name())
        if problem:
            raise PluginError(problem)
        return name_or_cls
    pi = info(group, name_or_cls)
    if pi.status == "clash":
        raise PluginError(
            f"{group} plugin {pi.name!r} is claimed by {pi.distribution} and by "
            f"{', '.join(pi.clash_with)}; uninstall one of them"
        )
    if pi.status == "broken":
        raise PluginError(f"{group} plugin {pi.name!r} ({pi.distribution}) is broken: {pi.error}")
    assert pi.cls is not None
    return pi.cls


def register(group: str, cls: type[PluginSpec]) -> type[PluginSpec]:
    """Register a plugin class in-process (scripts, notebooks, tests); usable as a decorator."""
    problem = _check_class(cls, group, cls.kind_name())
    if problem:
        raise PluginError(problem)
    _registered[group][cls.kind_name()] = cls
    refresh()
    return cls


def unregister(group: str, name: str) -> None:
    """Remove an in-process registration."""
    _registered[group].pop(name, None)
    refresh()


#: what is built from discovery results, forgotten with them (the config models register theirs)
_on_refresh: list[Callable[[], None]] = []


def on_refresh(forget: Callable[[], None]) -> None:
    """Call ``forget`` at every :func:`refresh`: a higher layer that caches what it built from
    the registry (the config models) registers here, so the registry never imports it."""
    if forget not in _on_refresh:
        _on_refresh.append(forget)


def refresh() -> None:
    """Forget cached discovery results, and everything built from them."""
    _cache.clear()
    for forget in _on_refresh:
        forget()


def distributions() -> dict[str, tuple[str, list[str]]]:
    """Each distribution that declares plugins: its version and the groups it adds to, read
    from the entry points without loading any plugin (what ``sphframe --version`` shows)."""
    out: dict[str, tuple[str, list[str]]] = {}
    for group in GROUPS:
        for ep in _entry_points(group):
            dist, version = _dist_of(ep)
            groups = out.setdefault(dist, (version, []))[1]
            if group not in groups:
                groups.append(group)
    return dict(sorted(out.items()))


def all_plugins() -> list[PluginInfo]:
    """Every plugin of every group, for the ``sphframe plugins`` table."""
    return [pi for g in GROUPS for pi in discover(g).values()]
