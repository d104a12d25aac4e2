"""The CPU split of a record (eval_s, solver_s, engine, check_s), the report's table of it, and one
BLAS thread per worker."""

import json
import os

import pytest
from support.cli import aros

from aros_bench.report.split import cpu_split, cpu_split_markdown
from aros_bench.sweep.worker import in_child


def run_json(tmp_path, *args):
    ran = aros("run", *args, "--json", "--out", tmp_path / "out")
    assert ran.code == 0, ran.err
    (line,) = [x for x in ran.out.splitlines() if x.startswith("{")]
    return json.loads(line)


@pytest.mark.parametrize("solver", ["uno-filtersqp", "ipopt"])
def test_a_pb_record_splits_its_cpu(tmp_path, solver):
    record = run_json(tmp_path, "--problem", "P1b", "--dt", "0.1", "--solver", solver)
    assert record["engine"] in ("c", "sx")
    # ipopt's eval_s is casadi's own t_proc_nlp_* statistic, read from the process CPU clock. While
    # the solve's RLIMIT_CPU is armed, Linux samples that clock at the scheduler tick (4 ms here), so
    # on this 50 ms solve it can sum to 0 under load (seen in 2 of 3 loaded suite runs). Our own
    # callbacks' clock (uno's) is the thread's, exact: > 0 there.
    low_ok = record["eval_s"] >= 0 if solver == "ipopt" else record["eval_s"] > 0
    assert low_ok and record["eval_s"] <= record["cpu_s"]
    assert record["solver_s"] == pytest.approx(record["cpu_s"] - record["eval_s"], abs=1e-12)
    assert record["check_s"] > 0  # the dense check ran
    # on a fixed grid a planner pays the solve alone, and the judgement is all of our check
    assert record["plan_s"] == record["cpu_s"] and record["judge_s"] == record["check_s"]


def test_a_pa_record_is_on_the_flat_path(tmp_path):
    record = run_json(tmp_path, "--problem", "P1a", "--solver", "scipy-slsqp")
    assert record["engine"] == "sx" and record["eval_s"] > 0


def test_a_solver_reading_a_nl_file_has_no_split(tmp_path):
    pytest.importorskip("pyscipopt")
    record = run_json(tmp_path, "--problem", "P1a", "--solver", "scip", "--time-limit", "1")
    assert record["eval_s"] is None and record["solver_s"] is None and record["engine"] is None
    assert record["cpu_s"] is not None


def test_split_table_sums_per_solver():
    records = [
        {"solver": "ipopt", "cpu_s": 2.0, "eval_s": 0.5, "solver_s": 1.5, "engine": "c"},
        {"solver": "ipopt", "cpu_s": 1.0, "eval_s": 0.5, "solver_s": 0.5, "engine": "sx"},
        {"solver": "scip", "cpu_s": 3.0, "eval_s": None, "solver_s": None, "engine": None},
        {"solver": "snopt", "cpu_s": None},
    ]
    rows = {row["solver"]: row for row in cpu_split(records)}
    assert set(rows) == {"ipopt", "scip"}
    assert rows["ipopt"]["cpu_s"] == 3.0 and rows["ipopt"]["eval_s"] == 1.0
    assert rows["ipopt"]["callback_share"] == pytest.approx(1 / 3)
    assert rows["ipopt"]["engines"] == ["c", "sx"]
    assert rows["scip"]["eval_s"] is None and rows["scip"]["callback_share"] is None
    text = cpu_split_markdown(records)
    assert "| ipopt | 2 | 3.000 | 1.000 | 2.000 | 33 % | c, sx |" in text
    assert "reads a .nl" in text


def test_a_worker_runs_blas_with_one_thread():
    from threadpoolctl import threadpool_info

    def work() -> str:
        pools = [pool["num_threads"] for pool in threadpool_info()]
        return json.dumps({"pools": pools, "omp": os.environ.get("OMP_NUM_THREADS")})

    outcome = in_child(work, 30.0, 4 << 30)
    seen = json.loads(outcome.payload)
    assert seen["omp"] == "1" and seen["pools"] and set(seen["pools"]) == {1}
