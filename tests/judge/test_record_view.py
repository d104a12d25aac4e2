"""RecordView (judge/record_view.py): a record read once, with the schema's defaults and the judgement every
table shares."""

import dataclasses

import pytest

from aros_bench.judge.record_view import (
    ABSENT,
    COLLIDES,
    FAILED,
    FEASIBLE,
    LOCAL_INFEASIBLE,
    OPTIMAL,
    RecordView,
    instance_label,
    views,
)

POINT = [0.1 * i for i in range(11)]


def old_pb(**overrides) -> dict:
    """A Pb record as schema 3 wrote it: no grid, perturbation, time_limit_s or certificate keys."""
    record = {
        "schema_version": 3,
        "problem": "P1b",
        "scene": "P1",
        "scene_file": "problems/P1.toml",
        "scene_sha256": "0" * 64,
        "part": "b",
        "dt": 0.1,
        "N_T": 10,
        "M": 579,
        "solver": "ipopt",
        "repeat": 0,
        "start": 0,
        "status": "optimal",
        "objective": 4.579811,
        "cpu_s": 0.25,
        "max_violation": 0.0,
        "feas_tol": 1e-6,
        "collision_free": True,
        "x": POINT,
        "jobs": 2,
    }
    return record | overrides


def test_an_old_record_reads_with_the_schemas_defaults():
    view = RecordView.of(old_pb())
    assert view.grid == "fixed" and view.fixed
    assert view.perturbation is None and view.unperturbed
    assert view.time_limit_s is None and view.certified is None
    assert view.n_steps == 10 and view.jobs == 2 and view.M == 579
    assert view.get("rounds") is None and view.get("schema_version") == 3
    no_jobs = RecordView.of({k: v for k, v in old_pb().items() if k != "jobs"})
    assert no_jobs.jobs == 1  # a record that does not say ran alone


def test_instance_and_label():
    pb = RecordView.of(old_pb(dt=0.1 + 1e-15))
    assert pb.instance == ("P1b", 0.1, "fixed") and pb.label == "P1b Δ=0.1"
    adaptive = RecordView.of(old_pb(grid="adaptive", dt=0.05, N_T=20, perturbation=3, repeat=1))
    assert adaptive.instance == ("P1b", 0.05, "adaptive")
    assert adaptive.label == "P1b adaptive from Δ=0.05"
    assert adaptive.name == "P1b adaptive from Δ=0.05 ipopt start 0 perturbation 3 repeat 1"
    pa = RecordView.of(old_pb(problem="P1a", part="a", dt=None, N_T=None, collision_free=None))
    assert pa.instance == ("P1a", None, "fixed") and pa.label == "P1a" and pa.dt is None
    assert instance_label(("P2b", 0.025, "adaptive"), sep="\n") == "P2b\nadaptive\nfrom Δ=0.025"


@pytest.mark.parametrize(
    ("overrides", "kind", "solved"),
    [
        ({}, OPTIMAL, True),
        ({"collision_free": False}, COLLIDES, False),  # optimal on its grid, collides between points
        ({"collision_free": None}, COLLIDES, False),  # an optimal Pb without its dense check
        ({"grid": "adaptive", "collision_free": False}, COLLIDES, False),
        ({"x": None}, FAILED, False),  # optimal, but no point to re-check the objective at
        ({"x": POINT[:7]}, FAILED, False),
        ({"objective": None}, FAILED, False),
        ({"status": "feasible"}, FEASIBLE, False),
        ({"status": "time_limit"}, FEASIBLE, False),  # with a feasible point
        ({"status": "time_limit", "max_violation": 1e-3}, FAILED, False),
        ({"status": "time_limit", "max_violation": 1e-3, "feas_tol": 1e-2}, FEASIBLE, False),
        ({"status": "local_infeasibility", "x": None}, LOCAL_INFEASIBLE, False),
        ({"status": "infeasible_point"}, FAILED, False),
        ({"status": "not_installed", "x": None}, ABSENT, False),
        ({"status": "skipped", "x": None}, ABSENT, False),
        ({"part": "a", "problem": "P1a", "dt": None, "collision_free": None}, OPTIMAL, True),
    ],
    ids=[
        "optimal-pb",
        "collides-between-points",
        "pb-without-dense-check",
        "adaptive-collides",
        "no-point",
        "short-point",
        "no-objective",
        "feasible",
        "time-limit-feasible-point",
        "time-limit-infeasible-point",
        "time-limit-within-its-own-tol",
        "local-infeasibility",
        "infeasible-point",
        "not-installed",
        "skipped",
        "optimal-pa",
    ],
)
def test_kind_and_solved(overrides, kind, solved):
    view = RecordView.of(old_pb(**overrides))
    assert (view.kind, view.solved) == (kind, solved)


def test_a_view_is_read_once_and_frozen():
    record = old_pb()
    view = RecordView.of(record)
    assert RecordView.of(view) is view and views([record, view])[1] is view
    assert view.raw is record  # the dict stays as read: views are for reading
    with pytest.raises(dataclasses.FrozenInstanceError):
        view.grid = "adaptive"  # type: ignore[misc]
    renamed = view.with_problem("P1b (P1.toml 00000000)")
    assert renamed.problem != view.problem and renamed.raw is record and record["problem"] == "P1b"


def test_the_clock_split_of_an_old_record_follows_from_its_grid():
    """plan_s and judge_s (schema 7): on a fixed grid a planner pays the solve alone and every check
    was judgement, so an older fixed record reads plan_s = cpu_s and judge_s = check_s; an older
    adaptive record mixed the loop's checks into check_s, so its split is unknown, never guessed."""
    fixed = RecordView.of(old_pb(check_s=0.04))
    assert (fixed.plan_s, fixed.judge_s) == (0.25, 0.04)
    adaptive = RecordView.of(old_pb(check_s=0.04, grid="adaptive", schema_version=6))
    assert (adaptive.plan_s, adaptive.judge_s) == (None, None)
    new = RecordView.of(old_pb(check_s=0.04, grid="adaptive", plan_s=0.3, judge_s=0.01, schema_version=7))
    assert (new.plan_s, new.judge_s) == (0.3, 0.01)


def test_table_3_shows_what_planning_costs_not_the_checks():
    from aros_bench.report.tables import render

    record = old_pb(grid="adaptive", rounds=3, check_s=9.0, plan_s=0.5, judge_s=0.125, certified=True)
    text = render([record], "3", "markdown")
    assert "Plan (s)" in text and "Judge (s)" in text and "Check (s)" not in text
    row = next(line for line in text.splitlines() if line.startswith("| ipopt"))
    assert "0.500" in row and "0.125" in row and "9.000" not in row
