"""Issue 26's acceptance on the Panda: `run --scene problems/panda/P1.toml --part b --grid adaptive`
gives a certified plan, its record names the robot, and `verify` re-checks the run clean."""

import hashlib
import json

from support.cli import aros

from aros_bench import problems_dir


def test_panda_p1b_adaptive_is_certified_and_verifies(tmp_path):
    out = tmp_path / "panda"
    ran = aros("run", "--scene", problems_dir() / "panda" / "P1.toml", "--part", "b", "--grid", "adaptive",
               "--out", out, "--json")  # fmt: skip
    assert ran.code == 0, ran.err
    (record,) = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    assert record["status"] == "optimal" and record["certified"] is True and record["collision_free"] is True
    assert record["robot"] == "panda"
    assert record["robot_sha256"] == hashlib.sha256((problems_dir() / "panda.toml").read_bytes()).hexdigest()
    assert len(record["x"]) == len(record["theta_f"]) == 8
    assert record["M"] >= 16 + 9 * (16 + 32 * 2)  # the grid's M (the formula) plus the working set
    verified = aros("verify", out)
    assert verified.code == 0, verified.out
    assert "0 disagreements" in verified.out + verified.err


def test_a_panda_record_of_another_robot_file_is_flagged(tmp_path):
    out = tmp_path / "panda"
    assert aros("run", "--scene", problems_dir() / "panda" / "P3.toml", "--part", "a", "--out", out).code == 0
    record = json.loads((out / "records.jsonl").read_text())
    record["robot_sha256"] = "0" * 64
    (out / "records.jsonl").write_text(json.dumps(record) + "\n")
    verified = aros("verify", out)
    assert verified.code == 1
    assert "robot file changed" in verified.out
