"""A dual bound is a claim (issue 25 item 3): `verify` flags one above a verified feasible
objective of the same instance in the run, and never takes it as proven."""

import json

from aros_bench.judge.bound_claims import BOUND_REL_TOL, mark_contradicted
from aros_bench.judge.verify_run import contradicted_bounds
from aros_bench.store.records import RECORDS_JSONL

POINT = [0.1] * 11


def pa(solver: str, **fields) -> dict:
    record = {
        "problem": "P1a",
        "part": "a",
        "scene_sha256": "a" * 64,
        "solver": solver,
        "start": 0,
        "repeat": 0,
        "status": "optimal",
        "objective": 1.025087,
        "x": POINT,
        "max_violation": 0.0,
        "feas_tol": 1e-6,
    }
    return record | fields


def test_a_bound_above_a_verified_objective_is_flagged_naming_the_point():
    local = pa("ipopt")
    global_row = pa("scip", status="time_limit", objective=None, x=None, dual_bound=1.2)
    (line,) = contradicted_bounds([local, global_row], verified=[local, global_row])
    assert "P1a scip start 0" in line and "1.2" in line and "P1a ipopt start 0" in line
    assert "contradicted, not proven" in line


def test_a_bound_at_or_below_the_best_point_within_tolerance_is_no_contradiction():
    local = pa("ipopt")
    f = local["objective"]
    below = pa("scip", objective=f, dual_bound=f - 1e-4)
    at_tolerance = pa("scip", repeat=1, objective=f, dual_bound=f * (1 + 0.5 * BOUND_REL_TOL))
    assert contradicted_bounds([local, below, at_tolerance], verified=[local, below, at_tolerance]) == []


def test_only_verified_feasible_points_of_the_same_instance_refute_a_bound():
    bound = pa("scip", status="time_limit", objective=None, x=None, dual_bound=1.2)
    unverified = pa("ipopt")  # its re-check disagreed: it refutes nothing
    infeasible = pa("nlopt-slsqp", status="infeasible_point", max_violation=0.5)
    other_scene = pa("snopt", scene_sha256="b" * 64)
    pointless = pa("bonmin", x=None)  # an objective without its point cannot be re-checked
    records = [bound, unverified, infeasible, other_scene, pointless]
    assert contradicted_bounds(records, verified=[bound, infeasible, other_scene, pointless]) == []


def write_run(folder, records: list[dict]) -> None:
    text = "".join(json.dumps(r) + "\n" for r in records)
    (folder / RECORDS_JSONL).write_text(text + '{"cut short', encoding="utf-8")


def test_a_sweep_marks_the_contradicted_bound_in_its_record_and_verify_agrees(tmp_path):
    local = pa("ipopt", bound_contradicted=None)
    refuted = pa(
        "scip-global", status="time_limit", objective=None, x=None, dual_bound=1.2, bound_contradicted=None
    )
    proven = pa("gurobi", dual_bound=1.0249, bound_contradicted=None)
    old = pa("scip", dual_bound=1.3)  # a record of schema < 8 has no such key: it is left alone
    write_run(tmp_path, [local, refuted, proven, old])
    assert mark_contradicted(tmp_path) == 2  # the new record's and the old one's bounds
    lines = (tmp_path / RECORDS_JSONL).read_text(encoding="utf-8").splitlines()
    stored = [json.loads(line) for line in lines[:-1]]
    assert [r.get("bound_contradicted", "absent") for r in stored] == [None, True, None, "absent"]
    assert lines[-1] == '{"cut short'  # a line cut short stays as it was
    assert [line for line in contradicted_bounds(stored, stored) if "bound_contradicted" in line] == []


def test_verify_names_a_stored_flag_that_todays_judgement_does_not_share():
    local = pa("ipopt")
    flagged = pa("gurobi", dual_bound=1.0, bound_contradicted=True)  # 1.0 < 1.025087: not contradicted
    (line,) = contradicted_bounds([local, flagged], verified=[local, flagged])
    assert "P1a gurobi start 0" in line and "bound_contradicted True → None" in line
