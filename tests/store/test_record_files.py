"""A run's record files (store/reading.py, store/records.py): a damaged or malformed records.jsonl
is refused in one line naming its line and key, a claim without a point is never taken, two sweeps
in one folder are refused, and what a fresh record says."""

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO

from aros_bench import problems_dir
from aros_bench.store.reading import read_records
from aros_bench.store.records import SCHEMA_VERSION


def damaged(p1a_run: Path, tmp_path: Path, *lines: str) -> Path:
    """A copy of the shared P1a run (conftest.py) whose records.jsonl holds these lines ("GOOD" = the
    real record)."""
    good = (p1a_run / "records.jsonl").read_text().strip()
    run = tmp_path / "damaged"
    shutil.copytree(p1a_run, run)
    (run / "records.jsonl").write_text("".join((good if line == "GOOD" else line) + "\n" for line in lines))
    return run


def edited(p1a_run: Path, tmp_path: Path, **changes) -> Path:
    record = json.loads((p1a_run / "records.jsonl").read_text())
    record.update(changes)
    return damaged(p1a_run, tmp_path, json.dumps(record))


@pytest.mark.parametrize(
    "changes",
    [
        {"x": None, "objective": 0.5},
        {"x": [0.1, 0.2, 0.3], "objective": 0.5},
        {"status": "feasible", "x": None},
    ],
    ids=["optimal-without-point", "point-of-wrong-length", "feasible-without-point"],
)
def test_a_claim_without_a_point_is_never_taken(p1a_run, tmp_path, changes):
    run = edited(p1a_run, tmp_path, **changes)
    if isinstance(changes.get("x"), list):  # malformed: refused as bad input
        assert_one_line_exit_2(aros("verify", run), "line 1", "x")
        assert_one_line_exit_2(aros("table", run), "line 1", "x")
        return
    verified = aros("verify", run)
    assert verified.code == 1
    assert "no point to check" in verified.out
    shown = aros("table", run, "--table", "1", "--format", "csv")
    assert shown.code == 0
    table = shown.out
    assert "0.5" not in table and ",True," not in table  # no objective shown, nothing bold


@pytest.mark.parametrize(
    ("line", "key"),
    [
        ("[1, 2, 3]", "JSON object"),
        ('{"objective": 1e400}', "string"),
        ("MISSING_STATUS", "status"),
        ("OBJECTIVE_ABC", "objective"),
        ("CPU_SLOW", "cpu_s"),
        ("OBJECTIVE_INF", "objective"),
        ("ALL_NULL", "run_id"),
    ],
)
@pytest.mark.parametrize("command", ["table", "verify", "report"])
def test_malformed_records_are_one_line_and_exit_2(p1a_run, tmp_path, line, key, command):
    record = json.loads((p1a_run / "records.jsonl").read_text())
    variants = {
        "MISSING_STATUS": {k: v for k, v in record.items() if k != "status"},
        "OBJECTIVE_ABC": {**record, "objective": "abc"},
        "CPU_SLOW": {**record, "cpu_s": "slow"},
        "OBJECTIVE_INF": {**record, "objective": float("inf")},
        "ALL_NULL": dict.fromkeys(record),
    }
    text = json.dumps(variants[line]) if line in variants else line
    run = damaged(p1a_run, tmp_path, "GOOD", text)
    assert_one_line_exit_2(aros(command, run), "line 2", key)
    assert not (run / "report.md").exists()


def test_a_line_cut_short_in_the_middle_is_named(p1a_run, tmp_path):
    run = damaged(p1a_run, tmp_path, "GOOD", '{"run_id": "cut sh', "GOOD")
    records = read_records(run, warn=lambda message: None)
    assert len(records) == 2
    err = aros("verify", run).err  # the two whole records are the same solve: refused as two sweeps
    assert "line 2" in err and "cut it short" in err


def test_two_sweeps_in_one_directory_are_refused(p1a_run, tmp_path):
    run = damaged(p1a_run, tmp_path, "GOOD", "GOOD")
    for command in ("table", "verify"):
        assert_one_line_exit_2(aros(command, run), "two sweeps")


def test_small_ones(p1a_run):
    record = read_records(p1a_run)[0]
    assert record["scene_file"] == "problems/P1.toml"  # valid on any clone
    assert record["schema_version"] == SCHEMA_VERSION == 9
    assert (
        record["robot"] == "aros"
        and record["robot_sha256"] == hashlib.sha256((problems_dir() / "aros.toml").read_bytes()).hexdigest()
    )
    verified = aros("verify", p1a_run)
    assert verified.code == 0
    assert "dt=None" not in verified.out
    shown = aros("table", p1a_run)
    assert shown.code == 0
    table = shown.out
    assert "Table 1." in table and "No Pb records" not in table  # a Pa-only run shows Table 1 alone
    baseline = (REPO / "results" / "baseline.csv").read_text()
    assert "0.10000000000000001" not in baseline and ",0.1," in baseline


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ('"objective": 1' + "0" * 400, "objective"),
        ('"solver": "\\ud800"', "solver"),
        ('"M": 1' + "0" * 30, "M"),
        ({"dense_where": {"tau": "x"}}, "dense_where"),
        ({"provenance": {"packages": "x"}}, "provenance"),
    ],
    ids=[
        "objective-past-float",
        "solver-lone-surrogate",
        "M-past-int64",
        "dense_where-tau-text",
        "packages-text",
    ],
)
def test_more_malformed_records(p1a_run, tmp_path, change, key):
    if isinstance(change, dict):
        run = edited(p1a_run, tmp_path, **change)
    else:  # what json.dumps would never write: edit the text
        text = (p1a_run / "records.jsonl").read_text().strip()
        field = change.split(":")[0]
        start = text.index(field + ":")
        end = text.index(", ", start)
        run = damaged(p1a_run, tmp_path, text[:start] + change + text[end:])
    for command in ("table", "verify", "report"):
        assert_one_line_exit_2(aros(command, run), "line 1", key)


def test_a_pb_record_needs_its_grid_and_final_posture(tmp_path):
    out = tmp_path / "b"
    assert aros("run", "--problem", "P1b", "--dt", "0.5", "--solver", "ipopt", "--out", out).code == 0
    cases = (({"theta_f": None}, "theta_f"), ({"dt": None}, "dt"), ({"dt": 0.3}, "dt"))
    for number, (changes, key) in enumerate(cases):
        run = edited(out, tmp_path / str(number), **changes)
        assert_one_line_exit_2(aros("table", run), "line 1", key)
