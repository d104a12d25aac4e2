"""`aros-bench verify` (judge/verify_run.py) re-checks a run from its records alone: an untouched run
agrees, a tampered point, status or certificate row is named."""

import json

from click.testing import CliRunner

from aros_bench.cli.app import cli, main


def _run(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(cli, ["run", "--problem", "P3a", "--solver", "ipopt", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_verify_agrees_with_an_untouched_run(tmp_path):
    out = _run(tmp_path)
    result = CliRunner().invoke(cli, ["verify", str(out)])
    assert result.exit_code == 0
    assert "0 disagreements" in result.stderr


def test_verify_flags_a_tampered_record(tmp_path):
    out = _run(tmp_path)
    path = out / "records.jsonl"
    record = json.loads(path.read_text())
    record["x"][0] += 0.3  # the point no longer grasps the wheel, yet the record says optimal
    path.write_text(json.dumps(record) + "\n")
    result = CliRunner().invoke(cli, ["verify", str(out)])
    assert result.exit_code == 1
    assert "not feasible now" in result.output
    assert "objective" in result.output


def test_verify_missing_run_directory(tmp_path, capsys):
    assert main(["verify", str(tmp_path / "none")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_verify_flags_a_status_the_point_does_not_support(tmp_path):
    out = _run(tmp_path)
    path = out / "records.jsonl"
    record = json.loads(path.read_text())
    record["status"] = "failed"  # the point is feasible, so the harness would have said feasible or better
    path.write_text(json.dumps(record) + "\n")
    result = CliRunner().invoke(cli, ["verify", str(out)])
    assert result.exit_code == 1
    assert "status failed but the point is feasible now" in result.output


def test_verify_flags_a_moved_certificate_row(tmp_path):
    """certified_where is re-derived like certified_min_margin: a record naming another row fails."""
    out = tmp_path / "run"
    args = ["run", "--problem", "P1b", "--dt", "0.1", "--certify", "--out", str(out)]
    assert CliRunner().invoke(cli, args).exit_code == 0
    assert CliRunner().invoke(cli, ["verify", str(out)]).exit_code == 0
    path = out / "records.jsonl"
    record = json.loads(path.read_text())
    record["certified_where"]["sphere"] = record["certified_where"]["sphere"] % 21 + 1
    path.write_text(json.dumps(record) + "\n")
    result = CliRunner().invoke(cli, ["verify", str(out)])
    assert result.exit_code == 1
    assert "certified_where" in result.output
