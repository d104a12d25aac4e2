"""`aros-bench list` and `export`: the problems with the paper's M, the runs under a folder, and every
export format offered writes its file."""

from __future__ import annotations

import json
from pathlib import Path

from support.cli import aros
from support.paper import PAPER_M


def test_list_problems_json_reproduces_paper_m():
    result = aros("list", "problems", "--json")
    assert result.code == 0 and result.err == "", result.err
    rows = [json.loads(line) for line in result.out.splitlines()]
    assert {(r["scene"], r["dt"]): r["M"] for r in rows} == PAPER_M
    assert all(set(r) == {"problem", "part", "scene", "dt", "n_vars", "M"} for r in rows)
    assert sum(r["part"] == "b" for r in rows) == 12


def _nl_header(path):
    lines = path.read_text().splitlines()
    n_vars, n_rows = (int(v) for v in lines[1].split()[:2])
    return n_vars, n_rows


def test_export_nl_header_counts(tmp_path):
    out = tmp_path / "p2a.nl"
    result = aros("export", "--problem", "P2a", "--format", "nl", "--out", out)
    assert result.code == 0, result.output
    assert _nl_header(out) == (7, 66)
    assert (tmp_path / "p2a.row").read_text().splitlines()[0] == "position[x]"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_every_export_format_offered_writes_its_file(tmp_path):
    from aros_bench.cli.app import export_command

    offered = next(p for p in export_command.params if p.name == "fmt").type.choices
    assert set(offered) == {"nl", "gms"}
    for fmt in offered:
        target = tmp_path / f"P2a.{fmt}"
        assert aros("export", "--problem", "P2a", "--format", fmt, "--out", target).code == 0
        text = target.read_text()
        assert text.strip()
        if fmt == "gms":
            assert "SOLVE GAMS_MODEL USING nlp minimizing" in text


def test_list_runs_finds_every_run_under_a_folder(tmp_path):
    """Item 13: `list runs` shows each run with its date, record count and status summary."""
    held = [json.loads(line) for line in Path("results/paper/records.jsonl").read_text().splitlines()[:3]]
    statuses = ("optimal", "optimal", "time_limit")
    for name in ("a", "deeper/b"):
        folder = tmp_path / name
        folder.mkdir(parents=True)
        records = [
            r | {"timestamp": "2026-12-21T08:00:00+00:00", "status": s}
            for r, s in zip(held, statuses, strict=True)
        ]
        (folder / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (tmp_path / "empty").mkdir()
    listed = aros("list", "runs", "--under", tmp_path, "--json")
    assert listed.code == 0
    rows = [json.loads(line) for line in listed.out.splitlines()]
    assert [r["run"] for r in rows] == [str(tmp_path / "a"), str(tmp_path / "deeper/b")]
    assert rows[0]["records"] == 3 and rows[0]["statuses"] == "optimal 2, time_limit 1"
    assert rows[0]["date"] == "2026-12-21"
    assert aros("list", "runs", "--under", tmp_path / "nowhere").code == 2
