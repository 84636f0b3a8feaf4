"""Which of a scene's errors a study plots, and the ``NAME@end`` aliases.

Every scene reports several errors (``Scene.errors``); a study records all of them and plots
one, the scene's *primary* error, unless ``--error NAME`` picks another. The scene declares it
(:attr:`Scene.primary_error <sphframe.interfaces.Scene.primary_error>`, with what it measures
beside it); a scene that declares none has its first reported error plotted.

``NAME@end``: a scene that names errors by the time they were taken (``L2@t=0.4608``) reports
its final error under a name that changes with the end time (a run stopped at steady state);
the study adds ``NAME@end`` for the errors taken at the run's final time, so one name covers
every run.
"""

from __future__ import annotations

from typing import Any


def primary_error(scene: str) -> str | None:
    """The scene's declared primary error (:attr:`Scene.primary_error
    <sphframe.interfaces.Scene.primary_error>`); None where it declares none (the first
    reported error is plotted) or the scene cannot be loaded (the run refuses it)."""
    from sphframe import registry
    from sphframe.interfaces import Scene

    try:
        cls = registry.get("scenes", scene)
    except Exception:  # noqa: BLE001 - an unusable scene is refused elsewhere
        return None
    # the registry has checked the class against the group's interface: a Scene
    return (cls.primary_error or None) if issubclass(cls, Scene) else None


def with_end_aliases(errors: dict[str, float], t: float) -> dict[str, float]:
    """``errors`` plus ``NAME@end`` for each ``NAME@t=X`` taken at the final time t."""
    out = dict(errors)
    stamp = f"@t={t:.4g}"
    for key, value in errors.items():
        if key.endswith(stamp):
            out.setdefault(key[: -len(stamp)] + "@end", value)
    return out


def pick(errors: dict[str, Any], name: str | None) -> tuple[str | None, float]:
    """(name, value) of the chosen error in one run's errors (NaN when it has none)."""
    if name is None:
        name = next(iter(errors), None)
    v = errors.get(name) if name is not None else None
    return name, float(v) if isinstance(v, (int, float)) else float("nan")
