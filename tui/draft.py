"""The config being edited: a sparse dict of what the user changed, over the scene's defaults.

Every edit goes through :mod:`sphframe.config.pipeline`, the functions ``sphframe run`` uses: a
field
edit is the override ``PATH=VALUE`` (:func:`~sphframe.config.pipeline.apply_overrides`), so changing
a ``kind`` starts that plugin from its own defaults exactly as ``--set section.kind=...`` does,
and validation is :func:`~sphframe.config.pipeline.validate_data`, whose ``path: message`` lines are
what the CLI prints. The edits made are kept as the equivalent ``--set`` items.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from sphframe import registry
from sphframe.config import pipeline
from sphframe.errors import ConfigError


def toml_value(value: Any) -> str:
    """``value`` written as one-line TOML (the VALUE of ``--set PATH=VALUE``): tables inline."""
    import re

    import tomli_w

    if isinstance(value, dict):

        def key(k: str) -> str:
            return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else toml_value(k)

        return "{" + ", ".join(f"{key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return tomli_w.dumps({"v": value}).split("=", 1)[1].strip()


def raw_name(name: str) -> str:
    """A plugin name as ``--set`` takes it: bare when it cannot be read as another type."""
    import re

    if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) and name not in (
        "true",
        "false",
        "inf",
        "nan",
    ):
        return name
    return toml_value(name)


def error_path(dotted: str) -> str:
    """``equations.2.gamma`` -> ``equations[2].gamma``: how validation errors name a path."""
    out = []
    for k in dotted.split("."):
        out.append(f"[{k}]" if k.isdigit() else k)
    return ".".join(out).replace(".[", "[")


class Draft:
    """A sparse config dict plus validation state.

    ``data`` is what ``sphframe run`` would see after reading the target and applying the
    overrides; ``problems`` the current validation errors (empty when valid); ``cfg`` the
    validated model (``None`` while invalid).
    """

    def __init__(self, data: dict[str, Any], path: Path | None = None):
        self.data = data
        self.path = path
        #: what ``sphframe run`` is given: a scene name or the file the config came from
        self.source = str(path) if path is not None else self.scene
        self.overrides: list[str] = []
        self.cfg: Any = None
        self.problems: list[str] = []
        self.validate()
        self.saved_text = self.snapshot()

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def for_scene(cls, scene: str) -> Draft:
        return cls(pipeline.read_target(scene))

    @classmethod
    def open(cls, target: str | Path) -> Draft:
        """A scene name or a TOML file (read as ``sphframe run FILE`` reads it)."""
        t = str(target)
        data = pipeline.read_target(t)
        path = Path(t) if pipeline._looks_like_file(t) else None
        return cls(data, path)

    # ---- what it is ---------------------------------------------------------------------
    @property
    def scene(self) -> str:
        sc = self.data.get("scene")
        return sc.get("kind", "") if isinstance(sc, dict) else str(sc)

    @property
    def valid(self) -> bool:
        return self.cfg is not None

    def sections(self) -> list[str]:
        """The sections of the scene's config, in form order: scene, its sections, output."""
        cls = registry.get("scenes", self.scene)
        # the gauges (a list of their own) where the scene has a fluid to measure
        return ["scene", *cls.sections, *(["gauges"] if cls.has_fluid else []), "output"]

    def effective(self) -> dict[str, Any]:
        """Defaults with the edits over them (validated or not): what the form shows."""
        if self.cfg is not None:
            return pipeline.to_dict(self.cfg)
        return pipeline.merged(self.data)

    def value(self, dotted: str, effective: dict[str, Any] | None = None) -> Any:
        """The value at ``dotted`` (of ``effective``, else of :meth:`effective`)."""
        node: Any = self.effective() if effective is None else effective
        for k in dotted.split("."):
            if isinstance(node, list):
                node = node[int(k)] if k.isdigit() and int(k) < len(node) else None
            elif isinstance(node, dict):
                node = node.get(k)
            else:
                return None
        return node

    def defaults_at(self, path: str, kind: str | None = None) -> dict[str, Any] | None:
        """The values of a section or list item (``equations.2``) when the user sets nothing:
        the scene's defaults there, or ``None`` (the plugin's own) when ``kind`` is not the
        default's kind (another plugin, an added item)."""
        if path == "scene":  # the scene's default parameters
            return pipeline.defaults_for(self.scene)["scene"]
        scene = self.data.get("scene")
        params = dict(scene) if isinstance(scene, dict) else {"kind": self.scene}
        try:
            node: Any = pipeline.defaults_for(self.scene, params)
        except (ConfigError, ValueError, TypeError):
            node = pipeline.defaults_for(self.scene)
        for k in path.split("."):
            if isinstance(node, list):
                node = node[int(k)] if k.isdigit() and int(k) < len(node) else None
            elif isinstance(node, dict):
                node = node.get(k)
            else:
                node = None
        if not isinstance(node, dict) or (kind is not None and node.get("kind", kind) != kind):
            return None
        return node

    def derived_at(self, path: str) -> dict[str, Any]:
        """The values the validated config derived for the fields of ``path`` left unset (the
        dam break's ``t_end`` from ``T_end``); empty while the config is invalid."""
        node: Any = self.cfg
        if node is None:
            return {}
        for k in path.split("."):
            node = node[int(k)] if isinstance(node, list) else getattr(node, k, None)
            if node is None:
                return {}
        fields = getattr(type(node), "model_fields", {})
        return {
            fi.alias or name: getattr(node, name, None)
            for name, fi in fields.items()
            if getattr(node, name, None) is not None
        }

    # ---- edits --------------------------------------------------------------------------
    def set(self, dotted: str, raw: str) -> None:
        """The override ``dotted=raw`` (raw is a TOML value, or taken as a string)."""
        item = f"{dotted}={raw}"
        try:
            pipeline.apply_overrides(self.data, [item])
        except ConfigError as exc:
            self.cfg, self.problems = None, list(exc.problems)
            return
        self._record(dotted, item)
        self.validate()

    def unset(self, dotted: str) -> None:
        """Remove a value the user set (back to the default, or to a derived value)."""
        keys = dotted.split(".")
        node: Any = self.data
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node.get(k)
            if node is None:
                return
        if isinstance(node, dict):
            node.pop(keys[-1], None)
        self.overrides = [o for o in self.overrides if o.split("=", 1)[0] != dotted]
        self.validate()

    def set_list(self, section: str, items: list[dict[str, Any]]) -> None:
        """Replace a list section (equations, boundaries, gauges, or a scene's own list such
        as ``scene.geometry``) as a whole."""
        *parents, last = section.split(".")
        node = self.data
        for k in parents:
            if not isinstance(node.get(k), dict):
                node[k] = {"kind": self.scene} if k == "scene" else {}
            node = node[k]
        node[last] = copy.deepcopy(items)
        self.overrides = [
            o
            for o in self.overrides
            if not o.startswith(f"{section}.") and not o.startswith(f"{section}=")
        ]
        self._record(section, f"{section}={toml_value(items)}")
        self.validate()

    def list_items(self, section: str) -> list[dict[str, Any]]:
        items = self.value(section) or []
        return copy.deepcopy(items)

    def add_item(self, section: str, kind: str) -> None:
        self.set_list(section, [*self.list_items(section), {"kind": kind}])

    def remove_item(self, section: str, index: int) -> None:
        items = self.list_items(section)
        if 0 <= index < len(items):
            del items[index]
            self.set_list(section, items)

    def move_item(self, section: str, index: int, by: int) -> int:
        items = self.list_items(section)
        j = index + by
        if 0 <= index < len(items) and 0 <= j < len(items):
            items[index], items[j] = items[j], items[index]
            self.set_list(section, items)
            return j
        return index

    def _record(self, dotted: str, item: str) -> None:
        # a later edit of the same path replaces the earlier one; a kind change drops the
        # edits of the plugin it replaced (as --set does)
        if dotted.endswith(".kind") or dotted == "kind":
            prefix = dotted[: -len("kind")]
            self.overrides = [
                o for o in self.overrides if not o.split("=", 1)[0].startswith(prefix)
            ]
        self.overrides = [o for o in self.overrides if o.split("=", 1)[0] != dotted]
        self.overrides.append(item)

    # ---- validation ---------------------------------------------------------------------
    def validate(self) -> bool:
        try:
            self.cfg = pipeline.validate_data(copy.deepcopy(self.data))
            self.problems = []
        except ConfigError as exc:
            self.cfg, self.problems = None, list(exc.problems)
        except registry.PluginError as exc:
            self.cfg, self.problems = None, [f"(config): {exc}"]
        return self.cfg is not None

    def problems_at(self, dotted: str) -> list[str]:
        """The messages of the problems whose path is ``dotted`` (``equations.2.gamma``)."""
        want = error_path(dotted)
        out = []
        for line in self.problems:
            where, _, msg = line.partition(": ")
            if where == want:
                out.append(line)
        return out

    def problems_in(self, section: str) -> list[str]:
        """Problems under one section, including composition errors that name it."""
        out = []
        for line in self.problems:
            where, _, msg = line.partition(": ")
            if where == section or where.startswith((f"{section}.", f"{section}[")):
                out.append(line)
            elif where == "(config)" and msg.startswith(f"{section}:"):
                out.append(line)
        return out

    # ---- files --------------------------------------------------------------------------
    def toml(self) -> str:
        if self.cfg is None:
            raise ConfigError(self.problems)
        return pipeline.to_toml(self.cfg)

    def defaults_toml(self) -> str:
        """The scene's defaults (its default parameters), as ``sphframe run SCENE`` has them."""
        return pipeline.to_toml(pipeline.validate_data({"scene": {"kind": self.scene}}))

    def diff(self) -> str:
        return pipeline.diff_toml(self.defaults_toml(), self.toml())

    def snapshot(self) -> str:
        """What 'unsaved changes' compares: the resolved TOML, or the raw edits if invalid."""
        if self.cfg is not None:
            return pipeline.to_toml(self.cfg)
        return repr(self.data)

    @property
    def dirty(self) -> bool:
        return self.snapshot() != self.saved_text

    def save(self, path: str | Path) -> Path:
        """Write the resolved config atomically (what ``--dump-config FILE`` writes)."""
        if self.cfg is None:
            raise ConfigError(self.problems)
        path = Path(path)
        if path.is_dir():
            raise ConfigError([f"{path}: is a folder"])
        if not path.parent.exists():
            raise ConfigError([f"{path}: folder {path.parent} does not exist"])
        pipeline.save_toml(self.cfg, path)
        self.path = path
        self.source, self.overrides = str(path), []
        self.saved_text = self.snapshot()
        return path

    def command_line(self) -> str:
        """The ``sphframe run`` command that gives the same config (for the manifest)."""
        import shlex

        parts = ["sphframe", "run", self.source]
        for o in self.overrides:
            parts += ["--set", o]
        return shlex.join(parts)
