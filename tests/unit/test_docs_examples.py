"""Every example in README.md, docs/*.md and examples/*/README.md is checked (issue 19).

Each fenced block is checked by its kind (``tests/helpers/docblocks.py``: the info string, or
a ``<!-- check: ... -->`` marker on the line above the fence):

* a TOML config validates against the model (a fragment after merging into its scene);
* each ``sphframe …`` command parses with the real CLI parser, and each ``--set PATH`` (and
  ``--sweep PATH``) exists: the command's config resolves, or for a value written as a shell
  variable the path is found in the resolved config;
* Python blocks run, in order, in one namespace per page, in a temporary folder, at the size
  the marker gives;
* a block that shows a command's output is compared with that output (run times, run-folder
  time stamps and ``...`` excepted).

``tests/unit/test_plugin_guide.py`` goes further with docs/plugins.md's example package (its
kernel passes conformance, its scene runs twice): it reads the same ``file`` blocks.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import re
import shlex
import sys
import tomllib
from pathlib import Path

import pytest
from helpers import docblocks
from helpers.docblocks import Block

from sphframe.config.pipeline import resolve_config

BLOCKS = docblocks.all_blocks()


def _by(kind: str) -> list[Block]:
    return [b for b in BLOCKS if b.kind == kind]


def _ids(blocks: list[Block]) -> list[str]:
    return [b.where for b in blocks]


def test_every_block_is_checked_by_a_known_rule():
    assert len(BLOCKS) > 40  # the pages were found
    unknown = [(b.where, b.kind) for b in BLOCKS if b.kind not in docblocks.KINDS]
    assert not unknown, f"unknown check kinds (see tests/helpers/docblocks.py): {unknown}"
    unexplained = [b.where for b in BLOCKS if b.kind == "skip" and not (b.arg or b.info)]
    assert not unexplained, f"a skipped block says why: {unexplained}"
    # a console block that shows output says how it is compared: replayed (session) or not
    for b in _by("commands"):
        if b.info == "console" and not b.arg:
            text = re.sub(r"\\\n\s*", " ", b.text)  # continuation lines
            shown = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("$")]
            assert not shown, f"{b.where}: output lines in a console block: mark it session"


def test_no_example_hides_in_an_indented_block():
    # an indented code block is not checked: an example is fenced
    for page in docblocks.PAGES:
        text = docblocks._FENCE.sub("", page.read_text())
        hidden = re.findall(
            r"^(?: {4}|\t)\s*(?:\$ )?(?:sphframe |import |from \w+ import )", text, re.M
        )
        assert not hidden, f"{page.relative_to(docblocks.ROOT)}: indented example {hidden}"


# ---- TOML -----------------------------------------------------------------------------------
@pytest.mark.parametrize("block", _by("config"), ids=_ids(_by("config")))
def test_toml_config_validates(block):
    from sphframe import load_config

    load_config(tomllib.loads(block.text))


def check_fragment(block: Block) -> None:
    from sphframe import load_config

    data = tomllib.loads(block.text)
    data["scene"] = {"kind": block.arg, **data.get("scene", {})}
    load_config(data)


def test_toml_fragments_validate_in_their_scene():
    # the pages have none at present: the rule is shown on two fragments of its own
    for block in _by("fragment"):
        check_fragment(block)
    page = docblocks.ROOT / "README.md"
    check_fragment(
        Block(page, 1, "toml", "[kernel]\nkind = 'wendland_c2'\n", "fragment", "diffusion")
    )
    from sphframe.errors import ConfigError

    with pytest.raises(ConfigError, match="kernel.h_factor"):
        check_fragment(Block(page, 1, "toml", "[kernel]\nh_factor = -1\n", "fragment", "diffusion"))


def _within(part, whole) -> bool:
    """Every key of ``part`` is in ``whole`` with a value within it; a list's items are each
    equal to one of ``whole``'s (an excerpt may leave items out, never change one)."""
    if isinstance(part, dict):
        return isinstance(whole, dict) and all(
            k in whole and _within(v, whole[k]) for k, v in part.items()
        )
    if isinstance(part, list) and isinstance(whole, list):
        return all(any(p == w for w in whole) for p in part)
    return part == whole


@pytest.mark.parametrize("block", _by("excerpt"), ids=_ids(_by("excerpt")))
def test_toml_excerpt_is_in_its_config_file_which_validates(block):
    path = docblocks.ROOT / block.arg
    assert _within(tomllib.loads(block.text), tomllib.loads(path.read_text())), block.where
    resolve_config(str(path), [])


@pytest.mark.parametrize(
    "path",
    sorted(p for p in (docblocks.ROOT / "examples").glob("*/*.toml") if p.name != "pyproject.toml"),
    ids=lambda p: str(p.relative_to(docblocks.ROOT)),
)
def test_every_example_config_validates(path):
    """Each example config in examples/*/ loads and validates (its reference files too)."""
    resolve_config(str(path), [])


@pytest.mark.parametrize("block", _by("toml"), ids=_ids(_by("toml")))
def test_toml_excerpt_parses_and_names_real_entry_point_groups(block):
    from sphframe import registry

    data = tomllib.loads(block.text)
    groups = data.get("project", {}).get("entry-points", {})
    assert groups, f"{block.where}: a toml excerpt is an entry-point table"
    assert set(groups) <= set(registry.GROUPS.values()), groups


# ---- commands -------------------------------------------------------------------------------
_SEPARATORS = {"&&", "||", "|", ";", "&"}


def commands(text: str) -> list[list[str]]:
    """The ``sphframe …`` command lines of a block (prompts, comments, environment settings
    and continuation lines handled; each command of a ``&&`` chain on its own)."""
    out = []
    joined = re.sub(r"\\\n\s*", " ", text)
    for line in joined.splitlines():
        line = line.strip()
        if line.startswith("$ "):
            line = line[2:]
        lex = shlex.shlex(line, posix=True, punctuation_chars=True)
        lex.whitespace_split = True
        lex.commenters = "#"
        try:
            tokens = list(lex)
        except ValueError:  # not a shell line (an output line with a quote)
            continue
        segment: list[str] = []
        redirect = False
        for tok in [*tokens, ";"]:
            if redirect:  # the file of a redirection is not an argument
                redirect = False
                continue
            if tok in (">", ">>", "<", ">&", "&>"):
                if segment and segment[-1].isdigit():  # 2> file: the 2 is the stream's
                    segment.pop()
                redirect = True
                continue
            if tok in _SEPARATORS:
                while segment and re.fullmatch(r"[A-Z_][A-Z0-9_]*=.*", segment[0]):
                    segment.pop(0)
                if segment and segment[0] == "sphframe":
                    out.append(segment)
                segment = []
            else:
                segment.append(tok)
    return out


def _walk(data, path: str):
    node = data
    for key in path.split("."):
        if isinstance(node, list):
            node = node[int(key)]
        else:
            node = node[key]
    return node


def _check_overrides(where: str, target: str, overrides: list[str]) -> None:
    """The overrides apply to ``target`` (a scene): the config resolves; a value that is a shell
    variable (``scene.n=$n``) is replaced by the current value at that path, which must exist."""
    from sphframe.config.pipeline import resolve_config, to_dict
    from sphframe.study.grid import toml_value

    plain = [o for o in overrides if "$" not in o]
    if len(plain) < len(overrides):
        current = to_dict(resolve_config(target, plain))
        for o in overrides:
            if "$" in o:
                path = o.split("=", 1)[0]
                try:
                    value = _walk(current, path)
                except (KeyError, IndexError, ValueError):
                    raise AssertionError(f"{where}: --set {path}: no such setting") from None
                plain.append(f"{path}={toml_value(value)}")
    resolve_config(target, plain)


def check_command(where: str, argv: list[str], validate: bool = True) -> None:
    from sphframe import registry
    from sphframe.cli import build_parser

    parser = build_parser()
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            args = parser.parse_args(argv[1:])
    except SystemExit as exc:
        assert exc.code == 0, f"{where}: {shlex.join(argv)}: {err.getvalue().strip()}"
        return
    if not validate:  # a session shows bad commands on purpose; it replays them
        return
    scenes = registry.available("scenes")
    if args.command == "run" and args.target in scenes and args.resume is None:
        _check_overrides(where, args.target, args.overrides)
    elif args.command == "study" and args.target in scenes:
        for sweep in args.sweeps:
            path, _, values = sweep.partition("=")
            for v in values.split(","):
                _check_overrides(where, args.target, [*args.overrides, f"{path}={v}"])
    elif args.command == "tui" and args.target is not None:
        assert args.target in scenes or args.target.endswith(".toml"), (where, args.target)
    elif args.command == "schema" and args.scene is not None:
        assert args.scene in scenes, (where, args.scene)
    elif args.command == "check" and args.what == "kernel":
        registry.get("kernels", args.name)


_COMMAND_BLOCKS = [b for b in BLOCKS if b.kind in ("commands", "session")]


@pytest.mark.parametrize("block", _COMMAND_BLOCKS, ids=_ids(_COMMAND_BLOCKS))
def test_commands_parse_and_their_settings_exist(block):
    for argv in commands(block.text):
        check_command(block.where, argv, validate=block.kind == "commands")


def test_the_command_reader_finds_chains_prompts_and_variables():
    text = "$ NUMBA_NUM_THREADS=1 sphframe run diffusion --set scene.n=20  # a comment\n"
    text += "pip install -e . && sphframe run dam_break\nrunning diffusion: 'x\n"
    text += "sphframe run dam_break --set scene.n=$n \\\n    --set kernel.kind=wendland_c2\n"
    text += "sphframe plugins --format json 2>/dev/null > plugins.json | jq .\n"
    assert commands(text) == [
        ["sphframe", "run", "diffusion", "--set", "scene.n=20"],
        ["sphframe", "run", "dam_break"],
        ["sphframe", "run", "dam_break", "--set", "scene.n=$n", "--set", "kernel.kind=wendland_c2"],
        ["sphframe", "plugins", "--format", "json"],
    ]
    check_command("here", commands(text)[2])
    with pytest.raises(AssertionError, match="no such setting"):
        check_command("here", ["sphframe", "run", "dam_break", "--set", "scene.nn=$n"])
    from sphframe.errors import ConfigError

    with pytest.raises(ConfigError, match="kernel.h_factor"):
        check_command("here", ["sphframe", "run", "diffusion", "--set", "kernel.h_factor=-1"])
    with pytest.raises(AssertionError, match="unrecognized arguments"):
        check_command("here", ["sphframe", "run", "diffusion", "--sett", "x=1"])


@pytest.mark.parametrize("block", _by("synopsis"), ids=_ids(_by("synopsis")))
def test_a_synopsis_names_only_real_options(block):
    from sphframe.cli import build_parser

    sub = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    text = re.sub(r"\\?\n\s*", " ", block.text)
    words = text.split()
    assert words[0] == "sphframe" and words[1] in sub, block.where
    known = set(sub[words[1]]._option_string_actions)
    named = set(re.findall(r"(?<![\w-])(--?[a-z][a-z-]*)", text))
    assert named and named <= known, (block.where, named - known)


# ---- outputs --------------------------------------------------------------------------------
@pytest.fixture
def own_plugins_only(monkeypatch):
    """The pages show sphframe's own plugins: installed third-party ones are left out."""
    from sphframe import registry

    monkeypatch.setenv(registry.AUTOLOAD_ENV, "1")
    registry.refresh()
    yield
    monkeypatch.undo()
    registry.refresh()


def _main(argv: list[str]) -> str:
    from sphframe.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        main(argv)
    return out.getvalue() + err.getvalue()


@pytest.mark.parametrize("block", _by("output"), ids=_ids(_by("output")))
def test_a_shown_output_is_the_commands_output(block, tmp_path, monkeypatch, own_plugins_only):
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(block.arg)
    assert argv[0] == "sphframe"
    assert _main(argv[1:]) == block.text


_BOX = re.compile(r"[\u2500-\u257f]")
_MASKS = [
    (re.compile(r"\d{8}-\d{6}"), "STAMP"),  # a run folder's time stamp
    (re.compile(r"(wall time|of which output|startup) [0-9.]+ m?s"), r"\1 TIME"),
    (re.compile(r"particle-steps/s [0-9.e+]+"), "particle-steps/s RATE"),
]


def normalised(text: str) -> str:
    """Text compared as a reader reads it: the table borders, line breaks (rich wraps at the
    terminal's width) and spacing dropped; times and time stamps masked."""
    text = " ".join(_BOX.sub(" ", text).split())
    for pattern, repl in _MASKS:
        text = pattern.sub(repl, text)
    return text


def matches(expected: str, actual: str) -> bool:
    """``expected`` (normalised) is ``actual`` (normalised), ``...`` standing for any text."""
    parts = [re.escape(p.strip()) for p in normalised(expected).split("...")]
    return re.fullmatch(r"\s*(.*?)\s*".join(parts), normalised(actual), re.S) is not None


def test_matching_masks_times_and_takes_ellipses():
    shown = "│ wall time │ 0.631 s │\n│ steps │ 5,000 │\n...\nno output written"
    assert matches(shown, "┃ wall time  ┃  12.5 ms ┃\n┃ steps ┃ 5,000 ┃\nmore\nno output written")
    assert not matches(shown, "│ wall time │ 0.631 s │\n│ steps │ 5,001 │\nno output written")


@pytest.mark.parametrize("block", _by("session"), ids=_ids(_by("session")))
def test_a_console_session_prints_what_it_shows(block, tmp_path, monkeypatch, own_plugins_only):
    monkeypatch.chdir(tmp_path)
    runs: list[tuple[str, list[str]]] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            runs.append((line[2:], []))
        else:
            runs[-1][1].append(line)
    for command, shown in runs:
        (argv,) = commands(command)
        actual = _main(argv[1:])
        assert matches("\n".join(shown), actual), (
            f"{block.where}: `{command}` printed\n{actual}\nwhere the page shows\n"
            + "\n".join(shown)
        )


# ---- Python ---------------------------------------------------------------------------------
def _file_blocks(page: Path) -> list[Block]:
    return [b for b in docblocks.blocks(page) if b.kind == "file"]


def write_files(page: Path, root: Path) -> list[str]:
    """The page's ``file`` blocks written under ``root`` as packages; their module names."""
    names = []
    for b in _file_blocks(page):
        path = root / b.arg
        path.parent.mkdir(parents=True, exist_ok=True)
        for parent in path.relative_to(root).parents:
            if str(parent) != ".":
                (root / parent / "__init__.py").touch()
        path.write_text(b.text)
        names.append(".".join(Path(b.arg).with_suffix("").parts))
    return names


def _prelude_cloud() -> dict:
    """operators.md's names: a jittered 2D lattice of 20 x 20 particles with fields, its
    neighbour list and the cubic spline compiled for it."""
    import numpy as np
    from scipy.spatial import cKDTree

    from sphframe.data.neighbours import NeighbourList
    from sphframe_plugins.kernels.cubic_spline import CubicSpline

    rng = np.random.default_rng(1)
    dx, dim = 0.05, 2
    g = (np.arange(20) + 0.5) * dx
    x = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    x += rng.uniform(-0.1, 0.1, x.shape) * dx
    h = 1.3 * dx
    rows = cKDTree(x).query_ball_point(x, 2 * h)
    nl = NeighbourList.from_rows([np.asarray(r, dtype=np.int64) for r in rows], 2 * h, None)
    m = np.full(len(x), 1000.0 * dx**dim)
    return {
        "np": np,
        "x": x,
        "dim": dim,
        "h": h,
        "nl": nl,
        "m": m,
        "rho": np.full(len(x), 1000.0),
        "f": np.sin(x[:, 0]),
        "p": x[:, 1] ** 2,
        "T": x[:, 0] * x[:, 1],
        "v": np.stack([x[:, 1], -x[:, 0]], -1),
        "ck": CubicSpline().compiled(h, dim),
    }


def _prelude_run_folder() -> dict:
    """user_guide.md's run folder ``runs/diffusion-20261212-220454``: a small diffusion run."""
    from sphframe.cli import main

    rc = main(
        [
            "run",
            "diffusion",
            "--quiet",
            "--out",
            "runs/diffusion-20261212-220454",
            *("--set", "scene.n=8", "--set", "scene.t_end=0.01", "--set", "scene.steady_tol=0"),
        ]
    )
    assert rc == 0
    return {}


def _prelude_guide_kernel() -> dict:
    """plugins.md's kernel class, from its package (the page's ``file`` blocks)."""
    from sph_wendland4.kernel import WendlandC4  # type: ignore[import-not-found]

    return {"WendlandC4": WendlandC4}


PRELUDES = {
    "cloud": _prelude_cloud,
    "run_folder": _prelude_run_folder,
    "guide_kernel": _prelude_guide_kernel,
}

PY_PAGES = sorted({b.page for b in BLOCKS if b.kind in ("python", "file")})


PY_IDS = [p.relative_to(docblocks.ROOT).as_posix() for p in PY_PAGES]


@pytest.mark.parametrize("page", PY_PAGES, ids=PY_IDS)
def test_python_blocks_run(page, tmp_path, monkeypatch):
    from sphframe import registry

    monkeypatch.chdir(tmp_path)
    pkgs = tmp_path / "_packages"
    pkgs.mkdir()
    monkeypatch.syspath_prepend(str(pkgs))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    modules = write_files(page, pkgs)
    before = set(sys.modules)
    import numba

    threads = numba.get_num_threads()  # a benchmark script sets one thread
    registered = {g: dict(r) for g, r in registry._registered.items()}
    try:
        for name in modules:
            importlib.import_module(name)
        namespace: dict = {"__name__": "__doc_example__"}
        for block in [b for b in docblocks.blocks(page) if b.kind == "python"]:
            for name in block.options.get("prelude", []):
                namespace.update(PRELUDES[name]())
            argv = [shlex.split(a) for a in block.options.get("argv", [])]
            monkeypatch.setattr(sys, "argv", ["example.py", *argv[0]] if argv else sys.argv)
            code = compile(docblocks.small(block), block.where, "exec")
            with contextlib.redirect_stdout(io.StringIO()):
                exec(code, namespace)  # noqa: S102 - the docs' own example
                for test in [v for k, v in list(namespace.items()) if k.startswith("test_")]:
                    test()  # a test the page shows for the reader's suite
                    namespace.pop(test.__name__)
    finally:
        numba.set_num_threads(threads)
        for g, r in registered.items():
            registry._registered[g].clear()
            registry._registered[g].update(r)
        registry.refresh()
        for name in set(sys.modules) - before:
            if name.split(".")[0] in {m.split(".")[0] for m in modules}:
                del sys.modules[name]
