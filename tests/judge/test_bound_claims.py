"""A dual bound is a claim (issue 25 item 3): `verify` flags one above a verified feasible
objective of the same instance in the run, and never takes it as proven."""

from aros_bench.judge.verify_run import BOUND_REL_TOL, contradicted_bounds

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
