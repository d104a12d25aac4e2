"""`aros-bench verify` (judge/verify_run.py) re-checks a run from its records alone: an untouched run
agrees, a tampered point, status or certificate row is named."""

import json

from support.cli import aros, assert_one_line_exit_2
from support.runs import copy_run


def tampered(run, tmp_path, change) -> str:
    """`verify` on a copy of the run whose one record `change` has edited."""
    out = copy_run(run, tmp_path)
    path = out / "records.jsonl"
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record) + "\n")
    return out


def test_verify_agrees_with_an_untouched_run(p3a_run):
    result = aros("verify", p3a_run)
    assert result.code == 0
    assert "0 disagreements" in result.err


def test_verify_flags_a_tampered_record(p3a_run, tmp_path):
    def moved(record):
        record["x"][0] += 0.3  # the point no longer grasps the wheel, yet the record says optimal

    result = aros("verify", tampered(p3a_run, tmp_path, moved))
    assert result.code == 1
    assert "not feasible now" in result.output
    assert "objective" in result.output


def test_verify_missing_run_directory(tmp_path):
    assert_one_line_exit_2(aros("verify", tmp_path / "none"))


def test_verify_flags_a_status_the_point_does_not_support(p3a_run, tmp_path):
    def failed(record):
        record["status"] = "failed"  # the point is feasible: the harness would have said feasible or better

    result = aros("verify", tampered(p3a_run, tmp_path, failed))
    assert result.code == 1
    assert "status failed but the point is feasible now" in result.output


def test_verify_flags_a_moved_certificate_row(p1b_certified, tmp_path):
    """certified_where is re-derived like certified_min_margin: a record naming another row fails."""
    run, _ = p1b_certified
    assert aros("verify", run).code == 0

    def other_sphere(record):
        record["certified_where"]["sphere"] = record["certified_where"]["sphere"] % 21 + 1

    result = aros("verify", tampered(run, tmp_path, other_sphere))
    assert result.code == 1
    assert "certified_where" in result.output
