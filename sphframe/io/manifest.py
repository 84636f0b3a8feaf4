"""What a run's manifest records besides its result: the plugins composed, the versions and the
machine, in plain JSON."""

from __future__ import annotations

import math
import os
import platform
from pathlib import Path
from typing import Any

import numpy as np

from sphframe import registry
from sphframe.errors import PluginError
from sphframe.version import __version__


def jsonable(obj: Any) -> Any:
    """Plain JSON: non-finite floats become null, numpy scalars and arrays become Python."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def plugin_info(cfg: Any) -> dict[str, Any]:
    """Each composed plugin with the distribution and version that provided it."""

    def one(group: str, kind: str) -> dict[str, str]:
        try:
            pi = registry.info(group, kind)
            return {
                "kind": kind,
                "distribution": pi.distribution,
                "version": pi.version,
                "class": pi.value,
            }
        except PluginError:
            return {"kind": kind, "distribution": "<unknown>", "version": "", "class": ""}

    out: dict[str, Any] = {"scene": one("scenes", cfg.scene.kind)}
    for section, group in registry.SECTION_GROUPS.items():
        if section not in type(cfg).model_fields:
            continue
        value = getattr(cfg, section)
        if isinstance(value, list):
            out[section] = [one(group, v.kind) for v in value]
        else:
            out[section] = one(group, value.kind)
    return out


def environment() -> dict[str, Any]:
    """Versions of what computed the numbers, and the machine they ran on."""
    import numba

    try:
        threads = int(numba.get_num_threads())
    except Exception:  # noqa: BLE001 - informational only
        threads = None
    return {
        "versions": {
            "sphframe": __version__,
            "numba": numba.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "machine": {
            "platform": platform.platform(),
            "machine": platform.machine(),
            "processor": platform.processor(),
            "cpu_count": os.cpu_count(),
            "numba_threads": threads,
            "hostname": platform.node(),
        },
    }
