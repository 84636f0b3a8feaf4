"""Textual is imported only by the TUI: the CLI starts without it."""

from __future__ import annotations

import subprocess
import sys

from sphframe import cli


def test_cli_imports_and_runs_plugins_and_dump_config_without_textual() -> None:
    code = (
        "import sys\n"
        "from sphframe import cli\n"
        "assert cli.main(['plugins']) == 0\n"
        "assert cli.main(['run', 'diffusion', '--set', 'scene.n=12', '--dump-config']) == 0\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('textual', 'textual_plot', 'textual_image', 'sphframe_tui'))\n"
        "assert not bad, bad\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_tui_subcommand_refuses_an_unknown_scene_before_taking_the_screen(capsys) -> None:
    assert cli.main(["tui", "dam_brake"]) == 2
    err = capsys.readouterr().err
    assert "unknown scene 'dam_brake'; did you mean 'dam_break'?" in err


def test_tui_subcommand_refuses_a_file_that_is_not_toml(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[scene\nkind = 1")
    assert cli.main(["tui", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
