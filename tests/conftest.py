"""Shared test fixtures: hypothesis profile, fake entry points, registry isolation.

Hypothesis runs without a deadline (the first call of a numba function compiles it); set
``HYPOTHESIS_PROFILE=thorough`` for many more examples.
"""

from __future__ import annotations

import os
import sys
import types
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import pytest
from hypothesis import settings

from sphframe import registry

settings.register_profile("sphframe", deadline=None)
settings.register_profile("thorough", deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "sphframe"))


@dataclass(frozen=True)
class FakeDist:
    """Stands in for an installed distribution (what ``EntryPoint.dist`` is)."""

    name: str
    version: str = "1.0"

    @property
    def metadata(self) -> dict[str, str]:
        return {"Name": self.name}


@dataclass(frozen=True)
class FakeEntryPoint:
    """An entry point of a fake distribution; ``load`` is the real ``EntryPoint.load``."""

    name: str
    value: str
    group: str
    dist: FakeDist = field(default_factory=lambda: FakeDist("acme-sph"))

    def load(self) -> Any:
        return metadata.EntryPoint(self.name, self.value, self.group).load()


class FakePlugins:
    """Adds fake entry points to the installed ones (or replaces them) for one test."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch):
        self._mp = monkeypatch
        self._installed = registry._entry_points
        self.keep_installed = True
        self.extra: dict[str, list[FakeEntryPoint]] = {g: [] for g in registry.GROUPS}
        monkeypatch.setattr(registry, "_entry_points", self._entry_points)
        registry.refresh()

    def _entry_points(self, group: str) -> list[Any]:
        base = list(self._installed(group)) if self.keep_installed else []
        return base + self.extra[group]

    def module(self, name: str, **attrs: Any) -> types.ModuleType:
        """An importable in-memory module holding ``attrs`` (removed after the test)."""
        mod = types.ModuleType(name)
        mod.__dict__.update(attrs)
        self._mp.setitem(sys.modules, name, mod)
        return mod

    def add(
        self,
        group: str,
        name: str,
        obj: Any = None,
        *,
        value: str | None = None,
        dist: str = "acme-sph",
        version: str = "1.0",
    ) -> FakeEntryPoint:
        """Declare entry point ``name`` in ``group`` by distribution ``dist``: pointing at
        ``obj`` (placed in an in-memory module) or at the import path ``value``."""
        if value is None:
            modname = "_fake_" + dist.replace("-", "_")
            mod = sys.modules.get(modname) or self.module(modname)
            attr = f"obj_{name}"
            setattr(mod, attr, obj)
            value = f"{modname}:{attr}"
        ep = FakeEntryPoint(name, value, registry.GROUPS[group], FakeDist(dist, version))
        self.extra[group].append(ep)
        registry.refresh()
        return ep


@pytest.fixture
def fake_plugins(monkeypatch: pytest.MonkeyPatch, isolated_registry: None):
    """A :class:`FakePlugins`; discovery is restored to the installed entry points afterwards."""
    yield FakePlugins(monkeypatch)
    monkeypatch.undo()
    registry.refresh()


@pytest.fixture
def isolated_registry():
    """In-process registrations made by the test are dropped afterwards."""
    saved = {g: dict(r) for g, r in registry._registered.items()}
    yield
    for g, r in saved.items():
        registry._registered[g].clear()
        registry._registered[g].update(r)
    registry.refresh()
