"""`aros-bench verify-point`: an outside solution judged with the checks of every solve (issue 10,
item 18). Points come from real ipopt runs (conftest.py's shared P1a and P1b), a .sol is written by
hand for the exported .nl."""

import json
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.judge.verify_run import recheck_record
from aros_bench.store.records import RECORD_KEYS

P1A_FREE = [0, 1, 2, 3, 4, 5, 6]  # joint indices (0-based) of Pa's free joints
P1B_FREE = [0, 1, 2, 3, 4, 5, 6, 8, 9, 10]


def verify(*args: str) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `aros-bench verify-point ARGS`."""
    ran = aros("verify-point", *args)
    return ran.code, ran.out, ran.err


def verify_json(*args: str) -> tuple[int, dict]:
    code, out, err = verify(*args, "--json")
    lines = out.splitlines()
    assert len(lines) == 1, (out, err)
    return code, json.loads(lines[0])


def record_of(run: Path) -> dict:
    """The one record of a shared ipopt run (conftest.py)."""
    (record,) = [json.loads(line) for line in (run / "records.jsonl").read_text().splitlines()]
    return record


def write_x(path: Path, values, comment: str = "") -> Path:
    path.write_text(f"# joint angles, rad{comment}\n" + ", ".join(repr(float(v)) for v in values) + "\n")
    return path


def write_sol(path: Path, names: list[str], x: list[float], code: int = 0, message: str = "KNITRO: done"):
    """A text .sol for the exported P1a (45 rows, no duals): primals in the order of `names`."""
    primals = [x[int(name.split("[")[1].rstrip("]")) - 1] for name in names]
    lines = ["", message, "", "Options", "3", "1", "1", "0", "45", "0", str(len(names)), str(len(names))]
    lines += [repr(v) for v in primals] + [f"objno 0 {code}"]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def p1a(p1a_run) -> dict:
    return record_of(p1a_run)


@pytest.fixture(scope="module")
def p1b(p1b_run) -> dict:
    return record_of(p1b_run)


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("nl")
    assert aros("export", "--problem", "P1a", "--format", "nl", "--out", folder / "P1a.nl").code == 0
    return folder


def test_a_good_point_is_feasible_with_the_runs_objective(p1a, tmp_path, monkeypatch):
    assert p1a["status"] == "optimal"
    monkeypatch.chdir(tmp_path)
    path = write_x(tmp_path / "x.txt", p1a["x"], comment=" # from ipopt")
    before = set(tmp_path.rglob("*"))
    code, record = verify_json("--problem", "P1a", "--x", str(path))
    assert code == 0
    assert set(record) == set(RECORD_KEYS)
    assert record["status"] == "feasible"  # a bare point carries no claim: never `optimal`
    assert record["solver"] == "outside"
    assert abs(record["objective"] - p1a["objective"]) <= 1e-12
    assert record["x"] == p1a["x"] and record["theta_f"] == p1a["x"]
    assert record["max_violation"] <= record["feas_tol"]
    assert record["collision_free"] is None and record["dt"] is None
    assert (record["M"], record["n_vars"]) == (p1a["M"], p1a["n_vars"])
    assert recheck_record(record) == []  # `aros-bench verify` agrees with the record
    code, out, err = verify("--problem", "P1a", "--x", str(path), "--solver-name", "knitro")
    assert code == 0 and err == ""
    assert out.splitlines()[0] == "P1a outside:knitro: feasible — the point passes: feasible"
    assert set(tmp_path.rglob("*")) == before  # nothing written


@pytest.mark.parametrize("joint", [1, 7, 8])  # free joints, and θ8 which Pa fixes at 0
def test_one_joint_moved_is_infeasible_exit_1(p1a, tmp_path, joint):
    x = list(p1a["x"])
    x[joint - 1] += 0.1
    code, record = verify_json("--problem", "P1a", "--x", str(write_x(tmp_path / "x.txt", x)))
    assert code == 1
    assert record["status"] == "failed"  # no claim, not feasible (infeasible_point needs a claim)
    assert record["max_violation"] > 1e-3
    assert record["x"] == x  # judged as given: a fixed joint is not put back
    assert "worst row" in record["message"]
    if joint == 8:
        assert "fixed theta8" in record["message"]
    assert recheck_record(record) == []
    code, out, _ = verify("--problem", "P1a", "--x", str(tmp_path / "x.txt"))
    assert code == 1 and "fails: not feasible" in out.splitlines()[0]


def test_free_variables_give_the_same_result_as_all_joints(p1a, tmp_path):
    full = verify_json("--problem", "P1a", "--x", str(write_x(tmp_path / "all.txt", p1a["x"])))
    free = [p1a["x"][i] for i in P1A_FREE]
    short = verify_json("--problem", "P1a", "--x", str(write_x(tmp_path / "free.txt", free)))
    keys = ("status", "objective", "max_violation", "x", "theta_f", "message")
    assert full[0] == short[0] == 0
    assert {k: full[1][k] for k in keys} == {k: short[1][k] for k in keys}


def test_a_sol_for_the_exported_nl_round_trips(p1a, exported, tmp_path):
    names = (exported / "P1a.col").read_text().split()
    assert sorted(names) == sorted(f"theta_f[{j}]" for j in range(1, 8))
    sol = write_sol(exported / "P1a.sol", names, p1a["x"], code=0)
    code, record = verify_json("--problem", "P1a", "--sol", str(sol), "--solver-name", "knitro")
    assert code == 0
    assert record["x"] == p1a["x"]
    assert abs(record["objective"] - p1a["objective"]) <= 1e-12
    assert record["solver"] == "outside:knitro"
    assert record["status"] == "optimal"  # the .sol claims convergence and our check agrees
    assert record["solver_status"] == "KNITRO: done (solve_result_num 0)"
    # mapped by name, not by position: a shuffled .col (given with --col) gives the same point
    shuffled = names[::-1]
    (tmp_path / "other.col").write_text("\n".join(shuffled) + "\n")
    again = write_sol(tmp_path / "answer.sol", shuffled, p1a["x"])
    code, other = verify_json("--problem", "P1a", "--sol", str(again), "--col", str(tmp_path / "other.col"))
    assert code == 0 and other["x"] == p1a["x"]


@pytest.mark.parametrize(
    ("number", "message", "moved", "status", "exit_code"),
    [
        (100, "acceptable", False, "feasible", 0),
        (200, "infeasible", False, "local_infeasibility", 0),  # the claim is kept; the point is judged
        (401, "Maximum CPU Time Exceeded", False, "time_limit", 0),
        (0, "optimal", True, "infeasible_point", 1),  # a false claim of convergence
        (400, "Maximum Iterations Exceeded", True, "iteration_limit", 1),
    ],
)
def test_a_sol_claim_is_judged(p1a, exported, tmp_path, number, message, moved, status, exit_code):
    names = (exported / "P1a.col").read_text().split()
    x = list(p1a["x"])
    x[2] += 0.1 if moved else 0.0
    (tmp_path / "s.col").write_text((exported / "P1a.col").read_text())
    sol = write_sol(tmp_path / "s.sol", names, x, code=number, message=message)
    code, record = verify_json("--problem", "P1a", "--sol", str(sol))
    assert (code, record["status"]) == (exit_code, status)
    assert recheck_record(record) == []


def test_a_pb_point_is_not_collision_free_as_the_run_found(p1b, tmp_path):
    assert p1b["status"] == "optimal" and p1b["collision_free"] is False
    path = write_x(tmp_path / "x.txt", p1b["x"])
    code, record = verify_json("--problem", "P1b", "--dt", "0.1", "--x", str(path))
    assert code == 1  # feasible on its grid, but the dense check fails
    assert record["status"] == "feasible"
    assert record["collision_free"] is False
    assert abs(record["objective"] - p1b["objective"]) <= 1e-12
    assert abs(record["dense_min_margin"] - p1b["dense_min_margin"]) <= 1e-12
    assert record["dense_where"] == p1b["dense_where"]
    assert (record["dt"], record["N_T"], record["theta_f"]) == (p1b["dt"], p1b["N_T"], p1b["theta_f"])
    assert recheck_record(record) == []
    free = [p1b["x"][i] for i in P1B_FREE]
    code, short = verify_json(
        "--problem", "P1b", "--dt", "0.1", "--x", str(write_x(tmp_path / "f.txt", free))
    )
    assert code == 1 and short["x"] == record["x"] and short["collision_free"] is False
    code, out, _ = verify("--problem", "P1b", "--dt", "0.1", "--x", str(path))
    assert "not collision-free between grid points" in out.splitlines()[0]
    assert any(line.strip().startswith("dense check") for line in out.splitlines())


def write_bad_inputs(tmp: Path, p1a_x: list[float], col: Path) -> None:
    (tmp / "three.txt").write_text("1 2 3\n")
    (tmp / "word.txt").write_text("0.1, 0.2, abc\n")
    (tmp / "nan.txt").write_text(" ".join(["0.1"] * 10 + ["nan"]) + "\n")
    (tmp / "huge.txt").write_text(" ".join(["1e5"] * 11) + "\n")
    (tmp / "binary.txt").write_bytes(b"\x80\x81\xff\xfe")
    (tmp / "sub").mkdir()
    write_x(tmp / "x.txt", p1a_x)
    names = col.read_text().split()
    for stem in ("good", "short", "junk"):
        (tmp / f"{stem}.col").write_text(col.read_text())
    write_sol(tmp / "good.sol", names, p1a_x)
    write_sol(tmp / "short.sol", names[:-1], p1a_x)  # 6 primals, the .col names 7
    (tmp / "junk.sol").write_text("not a sol file at all\n")
    write_sol(tmp / "lonely.sol", names, p1a_x)  # no lonely.col beside it


X = "--x {tmp}/x.txt"
BAD_CASES = {
    "missing --x file": "--problem P1a --x {tmp}/missing.txt",
    "missing --sol file": "--problem P1a --sol {tmp}/missing.sol",
    "no .col beside the .sol": "--problem P1a --sol {tmp}/lonely.sol",
    "missing --col file": "--problem P1a --sol {tmp}/good.sol --col {tmp}/no.col",
    "wrong count": "--problem P1a --x {tmp}/three.txt",
    "not a number": "--problem P1a --x {tmp}/word.txt",
    "nan": "--problem P1a --x {tmp}/nan.txt",
    "not an angle in rad": "--problem P1a --x {tmp}/huge.txt",
    "binary --x": "--problem P1a --x {tmp}/binary.txt",
    "a directory as --x": "--problem P1a --x {tmp}/sub",
    "wrong number of primals": "--problem P1a --sol {tmp}/short.sol",
    "not a .sol": "--problem P1a --sol {tmp}/junk.sol",
    "a P1a answer for P1b": "--problem P1b --dt 0.1 --sol {tmp}/good.sol",
    "Pa given --dt": f"--problem P1a --dt 0.1 {X}",
    "Pb without --dt": f"--problem P1b {X}",
    "Pb, bad --dt": f"--problem P1b --dt 0.03 {X}",
    "unknown problem": f"--problem P9z {X}",
    "no problem": X,
    "both --sol and --x": f"--problem P1a --sol {{tmp}}/good.sol {X}",
    "neither --sol nor --x": "--problem P1a",
    "--col with --x": f"--problem P1a --col {{tmp}}/good.col {X}",
    "empty --solver-name": f"--problem P1a --solver-name= {X}",
    "unknown flag": f"--problem P1a --frobnicate {X}",
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_input_is_one_line_and_exit_2(p1a, exported, tmp_path, monkeypatch, case):
    write_bad_inputs(tmp_path, p1a["x"], exported / "P1a.col")
    args = BAD_CASES[case].format(tmp=tmp_path).split()
    monkeypatch.chdir(tmp_path)
    before = set(tmp_path.rglob("*"))
    ran = aros("verify-point", *args)
    assert_one_line_exit_2(ran)
    assert ran.out == ""
    assert set(tmp_path.rglob("*")) == before
