"""The run cache: one JSON file per finished run, named by a hash of what determines it.

The key is the SHA-256 of the run's resolved config (the ``output`` section left out: where a
run would write does not change its numbers), the distribution and version of every composed
plugin, the versions of sphframe, numba, numpy and scipy, and the timing protocol (repeats,
warm-up steps), and the contents of the gauges' reference files (a measured series that is
edited changes the errors). Rerunning a study runs only what changed. A plugin edited in place
without a version bump keeps its key: rerun with ``--force`` after editing code.

Files are written to a temporary name and renamed, so a run interrupted while saving leaves no
half-written entry; an unreadable entry counts as a miss.
"""

from __future__ import annotations

import hashlib
import json
import os
from importlib import metadata
from pathlib import Path
from typing import Any

#: bump when what a record holds changes, so old entries are not read as new ones
FORMAT = 3  # 3: CPU time and work counts


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return ""


def versions() -> dict[str, str]:
    """Versions of what computes the numbers (without importing numba)."""
    import platform

    return {
        **{d: _version(d) for d in ("sphframe", "numba", "numpy", "scipy")},
        "python": platform.python_version(),
    }


def _reference_digests(data: dict[str, Any]) -> dict[str, str]:
    """SHA-256 of each gauge's reference file (by path), so that editing one reruns."""
    out = {}
    for g in data.get("gauges", []):
        file = (g.get("reference") or {}).get("file")
        if file:
            try:
                out[file] = hashlib.sha256(Path(file).read_bytes()).hexdigest()
            except OSError:
                out[file] = "unreadable"
    return out


def run_key(cfg: Any, protocol: dict[str, Any]) -> str:
    """The cache key of one run: a hex SHA-256."""
    from sphframe.config.pipeline import to_dict
    from sphframe.io.manifest import plugin_info

    data = to_dict(cfg)
    data.pop("output", None)
    plugins = plugin_info(cfg)
    payload = {
        "format": FORMAT,
        "config": data,
        "plugins": plugins,
        "versions": versions(),
        "protocol": protocol,
    }
    refs = _reference_digests(data)
    if refs:  # a gauge's measured series: its errors change with the file's contents
        payload["references"] = refs
    text = json.dumps(payload, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class RunCache:
    """``folder/<key>.json`` entries."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        try:
            return json.loads(self.path(key).read_text())
        except (OSError, ValueError):
            return None

    def put(self, key: str, record: dict[str, Any]) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        dest = self.path(key)
        tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(record, sort_keys=True))
        tmp.replace(dest)
