"""`aros-bench verify` checks a record's structure against its scene (issue 22 items 19, 20), and
the tables refuse a record that contradicts itself on its face (item 27). Every case tampers with
a copy of one record of a small run made here; the committed results/ are never touched."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support.cli import Ran, aros, assert_one_line_exit_2

from aros_bench.judge.verify_run import recheck_run
from aros_bench.store.records import SCHEMA_VERSION

CONFIG = """\
problems = ["P1a", "P1b"]
dts = [0.1]
solvers = ["ipopt"]
grids = ["fixed", "adaptive"]
starts = 2
perturbed = 1
time_limit_s = 30
"""


@pytest.fixture(scope="module")
def records(tmp_path_factory) -> list[dict]:
    folder = tmp_path_factory.mktemp("structure")
    (folder / "tiny.toml").write_text(CONFIG)
    assert aros("bench", "--config", folder / "tiny.toml", "--out", folder / "run", "-j", "1").code == 0
    lines = (folder / "run" / "records.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


def _one(records: list[dict], part: str, grid: str, start: int = 0, copy: int | None = None) -> dict:
    (record,) = [
        r
        for r in records
        if (r["part"], r["grid"], r["start"], r["perturbation"]) == (part, grid, start, copy)
    ]
    return json.loads(json.dumps(record))  # a copy to tamper with


def _run_of(tmp_path: Path, *records: dict) -> Path:
    out = tmp_path / f"run{len(list(tmp_path.glob('run*')))}"
    out.mkdir()
    (out / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return out


def _disagreements(tmp_path: Path, record: dict) -> list[str]:
    _, lines = recheck_run(_run_of(tmp_path, record))
    return lines


def _named(lines: list[str], label: str, key: str) -> bool:
    return any(line.startswith(f"{label}: ") and key in line for line in lines)


ADAPTIVE = "P1b adaptive from Δ=0.1 ipopt start 0 repeat 0"


def test_the_untouched_run_agrees(records, tmp_path):
    assert any(r["grid"] == "adaptive" and r["working_set"] for r in records)
    count, lines = recheck_run(_run_of(tmp_path, *records))
    assert (count, lines) == (len(records), [])


@pytest.mark.parametrize(
    ("change", "key"),
    [
        (lambda r: r.pop("working_set"), "working_set"),
        (lambda r: r.update(working_set=[]), "rows_final"),
        (lambda r: r.update(M=1), "M 1"),
        (lambda r: r.update(rounds=0), "rounds 0"),
        (lambda r: r.update(rounds=r["rounds"] + len(r["working_set"])), "rounds"),
        (lambda r: r.update(rows_final=r["rows_final"] - 1), "rows_final"),
        (lambda r: r.update(rows_to_solver=r["rows_to_solver"] + 1), "rows_to_solver"),
        (lambda r: r.update(n_vars=7), "n_vars"),
        (lambda r: r.update(instants=r["instants"][1:]), "instants"),
    ],
    ids=[
        "no-working-set",
        "empty-working-set",
        "M",
        "no-rounds",
        "rounds",
        "rows_final",
        "rows",
        "n_vars",
        "tau",
    ],
)
def test_a_tampered_adaptive_record_is_named_with_its_key(records, tmp_path, change, key):
    record = _one(records, "b", "adaptive")
    change(record)
    lines = _disagreements(tmp_path, record)
    assert _named(lines, ADAPTIVE, key), lines


def test_an_adaptive_record_relabelled_fixed(records, tmp_path):
    record = _one(records, "b", "adaptive")
    record["grid"] = "fixed"
    lines = _disagreements(tmp_path, record)
    label = "P1b Δ=0.1 ipopt start 0 repeat 0"
    assert _named(lines, label, f"M {record['M']}, but the instance has 579 on a fixed grid"), lines
    assert _named(lines, label, "rounds"), lines


@pytest.mark.parametrize("part", ["a", "b"])
def test_a_perturbed_copy_relabelled_as_start_0(records, tmp_path, part):
    record = _one(records, part, "fixed", copy=1)
    record["perturbation"] = None
    lines = _disagreements(tmp_path, record)
    label = f"P1{part}{' Δ=0.1' if part == 'b' else ''} ipopt start 0 repeat 0"
    assert lines == [f"{label}: start_x is not start 0 of the start set"]


def test_a_start_relabelled_and_a_copy_of_another_start(records, tmp_path):
    record = _one(records, "a", "fixed", start=1)
    record["start"] = 0
    assert _disagreements(tmp_path, record) == [
        "P1a ipopt start 0 repeat 0: start_x is not start 0 of the start set"
    ]
    record = _one(records, "a", "fixed", copy=1)
    record["start"] = 1
    (line,) = _disagreements(tmp_path, record)
    assert "perturbation 1 on start 1" in line


@pytest.mark.parametrize("version", [SCHEMA_VERSION + 1, 99, 0])
def test_an_unknown_schema_version_is_one_line(records, tmp_path, version):
    record = _one(records, "a", "fixed")
    record["schema_version"] = version
    assert _disagreements(tmp_path, record) == [
        f"P1a ipopt start 0 repeat 0: schema_version {version} is not a version this code knows "
        f"(1 … {SCHEMA_VERSION})"
    ]


def test_a_schema_version_that_is_not_an_integer_is_refused(records, tmp_path):
    record = _one(records, "a", "fixed")
    record["schema_version"] = "5"
    assert_one_line_exit_2(
        aros("verify", _run_of(tmp_path, record)), "schema_version"
    )  # malformed: bad input


@pytest.mark.parametrize(
    ("row", "what"),
    [
        (lambda r: [r[0], r[1], "nowhere"], "names object 'nowhere'"),
        (lambda r: [r[0], 99, r[2]], "names sphere 99"),
        (lambda r: [r[0], 0, r[2]], "names sphere 0"),
        (lambda r: [1.5, r[1], r[2]], "is at τ = 1.5, not in (0, 1)"),
    ],
    ids=["unknown-object", "sphere-out-of-range", "sphere-0", "tau"],
)
def test_a_bad_working_set_row_is_one_line_not_a_traceback(records, tmp_path, row, what):
    record = _one(records, "b", "adaptive")
    record["working_set"].append(row(record["working_set"][0]))
    verified = aros("verify", _run_of(tmp_path, record))
    assert verified.code == 1 and "Traceback" not in verified.err
    lines = verified.out.splitlines()
    assert _named(lines, ADAPTIVE, f"working_set[{len(record['working_set']) - 1}] {what}"), lines
    assert len(lines) == 1  # the row is named once; the rest of the record still agrees


def test_a_joint_row_out_of_range_is_named(records, tmp_path):
    record = _one(records, "b", "adaptive")
    record["working_set"][0] = [0.5, 12, "joint_low"]
    lines = _disagreements(tmp_path, record)
    assert _named(lines, ADAPTIVE, "working_set[0] names joint 12"), lines


# ------------------------------------------------------------------------- item 27: the tables


def _table(tmp_path: Path, *records: dict, table: str = "2") -> Ran:
    return aros("table", _run_of(tmp_path, *records), "--table", table)


@pytest.mark.parametrize("table", ["2", "3", "stats", "motion"])
def test_certified_but_not_collision_free_is_refused(records, tmp_path, table):
    record = _one(records, "b", "fixed")
    record.update(certified=True, collision_free=False)
    shown = _table(tmp_path, record, table=table)
    assert_one_line_exit_2(
        shown, "P1b Δ=0.1 ipopt start 0 repeat 0", "certified true but collision_free false"
    )


def test_optimal_pb_without_its_dense_check_is_refused(records, tmp_path):
    record = _one(records, "b", "fixed")
    assert record["status"] == "optimal"
    record["collision_free"] = None
    assert_one_line_exit_2(_table(tmp_path, record), "without collision_free")


def test_an_adaptive_record_relabelled_fixed_is_refused(records, tmp_path):
    record = _one(records, "b", "adaptive")
    record["grid"] = "fixed"
    assert_one_line_exit_2(_table(tmp_path, record), "grid fixed but the adaptive loop's")


def test_an_m_unlike_its_columns_is_refused(records, tmp_path):
    fixed = [r for r in records if r["grid"] == "fixed" and r["perturbation"] is None]
    shown = _table(tmp_path, *fixed, table="1")
    assert shown.code == 0 and shown.err == ""
    tampered = _one(records, "a", "fixed", start=1)  # its column: P1a, start 0 (M 45) first
    tampered["M"] = 1
    shown = _table(tmp_path, _one(records, "a", "fixed"), tampered, table="1")
    assert_one_line_exit_2(shown, "P1a ipopt start 1 repeat 0: M 1 in a column whose records have M 45")
