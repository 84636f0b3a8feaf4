"""``sphframe bench ... --json``: the tables as one JSON document on stdout, nothing else there."""

from __future__ import annotations

import json

import pytest

from sphframe.bench._table import BenchTable, Column
from sphframe.cli import main


def _run(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr().out
    return json.loads(out)  # the whole of stdout is the document


def test_dam_break_json_rows_hold_the_raw_values(capsys):
    data = _run(capsys, ["bench", "dam_break", "--sizes", "1500", "--steps", "3", "--json"])
    assert data["bench"] == "dam_break" and data["machine"]["cores"] >= 1
    tables = {t["name"]: t for t in data["tables"]}
    assert set(tables) == {"throughput", "solution", "parts"}
    (row,) = tables["throughput"]["rows"]
    assert [c["key"] for c in tables["throughput"]["columns"]] == list(row)
    assert row["particles"] > row["fluid"] > 0 and row["equations"] == "defaults"
    # the derived figures are those of the raw ones, unrounded
    assert row["particle_steps_per_s"] == pytest.approx(row["particles"] / row["s_per_step"])
    assert row["scaling"] == pytest.approx(row["s_per_step_1_thread"] / row["s_per_step"])
    assert row["spread"] >= 0.0 and isinstance(data["notes"], list)
    assert {c["key"]: c["unit"] for c in tables["throughput"]["columns"]}["s_per_step"] == "s"
    (sol,) = tables["solution"]["rows"]
    assert sol["front_rms"] is None  # not asked for (--front): null, not NaN
    assert sol["pair_passes"] >= 1
    (parts,) = tables["parts"]["rows"]
    shares = [v for k, v in parts.items() if k not in ("n", "equations")]
    assert all(0.0 <= v <= 1.0 for v in shares)


def test_neighbours_json(capsys):
    data = _run(capsys, ["bench", "neighbours", "--sizes", "400", "--repeat", "1", "--json"])
    rows = data["tables"][0]["rows"]
    searches = [r["search"] for r in rows]
    assert searches == ["cell_list", "cell_list (1 thread)", "kdtree", "all_pairs"]
    assert all(r["same_count"] is True for r in rows)
    assert rows[0]["vs_cell_list"] == 1.0


def test_a_row_must_fill_every_column():
    t = BenchTable("t", "title", [Column("a", "A"), Column("b", "B")])
    with pytest.raises(ValueError, match="keys \\['a'\\] for columns \\['a', 'b'\\]"):
        t.add_row({"a": 1}, ["1", "2"])


def test_bench_set_changes_every_configuration_and_a_bad_one_is_refused(monkeypatch, capsys):
    from sphframe.bench import dam_break as bench

    seen = {}

    def fake_main(args):
        seen["cfg"] = bench._config(20)
        return 0

    monkeypatch.setattr(bench, "_main", fake_main)
    assert main(["bench", "dam_break", "--set", "neighbour_search.reorder=3"]) == 0
    assert seen["cfg"]["neighbour_search"] == {"reorder": 3}
    assert bench.SETS == [] and "neighbour_search" not in bench._config(20)  # not kept
    assert main(["bench", "dam_break", "--set", "neighbour_search.reordr=1"]) == 2
    assert "neighbour_search.reordr" in capsys.readouterr().err


def test_gauges_json(capsys):
    data = _run(capsys, ["bench", "gauges", "--sizes", "800", "--repeat", "1", "--json"])
    rows = data["tables"][0]["rows"]
    assert [r["what"] for r in rows] == ["rate evaluation", "probe", "height", "front", "force"]
    assert rows[0]["per_rate_evaluation"] == 1.0 and all(r["best_s"] > 0 for r in rows)


def test_block_spread_is_the_range_over_the_median():
    from sphframe.bench.dam_break import block_spread

    assert block_spread([1.0, 1.1, 0.9, 1.0, 1.2]) == pytest.approx(0.3)
    assert block_spread([2.0]) == 0.0 and block_spread([]) == 0.0


def test_an_unsteady_machine_is_named_and_a_steady_one_is_not():
    from sphframe.bench.dam_break import UNSTEADY, steadiness_note

    steady = {"particles": 10104, "spread": 0.05, "scaling": 1.9}
    assert steadiness_note([steady], threads=2) is None
    noisy = {"particles": 99800, "spread": UNSTEADY + 0.2, "scaling": 1.7}
    note = steadiness_note([steady, noisy], threads=2)
    assert note is not None and "99,800" in note and "10,104" not in note and "45 %" in note
    # one thread beating two is the machine, whatever the blocks say
    inverted = {"particles": 10104, "spread": 0.05, "scaling": 0.95}
    assert "one thread ran faster than 2" in (steadiness_note([inverted], threads=2) or "")
    assert steadiness_note([inverted], threads=1) is None  # --threads 1: nothing to beat


def test_the_warning_goes_to_stderr_with_json(capsys):
    from sphframe.bench._table import Report

    report = Report("x", as_json=True)
    report.notes.append("unsteady machine: test")
    report.emit()
    out, err = capsys.readouterr()
    assert json.loads(out)["notes"] == ["unsteady machine: test"]
    assert "warning: unsteady machine: test" in err
