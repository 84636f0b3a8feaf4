"""sphframe's Textual terminal UI (import name ``sphframe_tui``): ``sphframe tui``.

Textual is imported only here, never by ``sphframe`` itself, so the CLI starts as fast as
without it. :func:`main` is what ``sphframe tui [SCENE | CONFIG.toml]`` calls.
"""

from __future__ import annotations

import sys


def main(target: str | None = None, write_output: bool = True) -> int:
    """Open the app on a scene's defaults or a TOML config; returns the exit status.

    A target that cannot be read (an unknown scene, a file that is not TOML) raises
    :class:`sphframe.config.models.ConfigError` before the screen is taken over; a config that reads
    but does not validate opens with its problems marked at their fields.
    """
    from .draft import Draft

    draft = Draft.open(target) if target else Draft.for_scene("dam_break")
    if not (sys.stdin.isatty() and sys.stdout.isatty()):
        from sphframe.errors import ConfigError

        raise ConfigError(
            [
                "tui: the terminal UI needs a terminal, and standard input or output is a "
                "pipe or a file; run it in a terminal (or use sphframe run)"
            ]
        )
    from .app import SphApp

    SphApp(draft, write_output=write_output).run()
    return 0
