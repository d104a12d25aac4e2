"""The judgement of a solve (judge/status.py, judge/independent.py, judge/solve.py): a status from
the solver's claim and our own check, the dense check between grid points, the start set, and the
records `run` writes."""

import dataclasses
import json

import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.fake_solvers import FakeSolver

from aros_bench.judge.independent import dense_check, posture_at_many, verify_point
from aros_bench.judge.solve import solve_one
from aros_bench.judge.status import Status, classify, uncertified, without_point, worker_lost
from aros_bench.models.catalog import resolve_instance
from aros_bench.models.rows import model_rows
from aros_bench.nlp.prepared import prepare, start_points
from aros_bench.problem.instance import bounce_posture_instance, final_posture_instance
from aros_bench.problem.motion import time_grid
from aros_bench.problem.scene import SceneObject
from aros_bench.robot.kinematics import NUMPY, posture
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, SolveResult
from aros_bench.store.reading import read_records
from aros_bench.store.records import RECORD_KEYS


class ClaimsSuccessAtStart(FakeSolver):
    """A dishonest test plugin: says 'converged' and returns the start unchanged."""

    name = "liar"

    def solve(self, nlp, options, limits):
        return SolveResult(x=nlp.x0.copy(), claim=Claim.CONVERGED, solver_status="I am done")


@pytest.fixture
def liar():
    registry.register("liar", ClaimsSuccessAtStart)
    yield "liar"
    registry.unregister("liar")


def test_wrong_success_claim_is_infeasible_point(p1a_prepared, liar):
    record = solve_one(p1a_prepared, liar, None, 10.0, "t")
    assert record.solver_status == "I am done"
    assert record.status == "infeasible_point"  # θ0 does not grasp the column
    assert record.max_violation > 1e-6


def test_target_enclosed_by_obstacle_is_never_optimal(scenes):
    scene = scenes["P1"]
    box = SceneObject("box", scene.target.position_mm, (0.0, 0.0, 0.0), (150.0, 150.0, 150.0))
    enclosed = dataclasses.replace(scene, obstacles=(box,))
    prepared = prepare(final_posture_instance(enclosed))
    record = solve_one(prepared, "ipopt", None, 30.0, "t")
    assert record.status != "optimal"
    assert record.status in (
        "local_infeasibility",
        "infeasible_point",
        "iteration_limit",
        "failed",
        "time_limit",
    )


@pytest.mark.parametrize(
    ("claim", "feasible", "status"),
    [
        ("converged", True, "optimal"),
        ("converged", False, "infeasible_point"),
        ("infeasible", True, "local_infeasibility"),
        ("time_limit", True, "time_limit"),
        ("acceptable", True, "feasible"),
        ("iteration_limit", True, "feasible"),
        ("iteration_limit", False, "iteration_limit"),
        ("failed", False, "failed"),
        ("acceptable", False, "failed"),
    ],
)
def test_status_order(claim, feasible, status):
    assert classify(claim, feasible) == status


@pytest.mark.parametrize(
    ("claim", "status"),
    [
        ("converged", "failed"),
        ("time_limit", "time_limit"),
        ("infeasible", "local_infeasibility"),
        ("iteration_limit", "iteration_limit"),
        ("acceptable", "failed"),
        (None, "failed"),
    ],
)
def test_an_answer_without_a_point_keeps_its_claim_unless_it_claims_convergence(claim, status):
    assert without_point(claim) == status


@pytest.mark.parametrize(
    ("status", "timed_out", "after"),
    [
        ("optimal", False, "feasible"),
        ("optimal", True, "time_limit"),
        ("feasible", False, "feasible"),
        ("infeasible_point", False, "infeasible_point"),
        ("local_infeasibility", True, "time_limit"),
    ],
)
def test_an_uncertified_adaptive_point_is_never_optimal(status, timed_out, after):
    assert uncertified(Status(status), timed_out) == after


def test_a_lost_worker_is_a_time_limit_only_when_killed_on_a_limit():
    assert (worker_lost(True), worker_lost(False)) == ("time_limit", "error")


def test_dense_check_catches_a_pass_between_grid_points(scenes):
    scene = scenes["P1"]
    theta_f = scene.reference.theta_f_rad
    grid = time_grid(0.1)
    plain = bounce_posture_instance(scene, grid, theta_f)
    theta_b = plain.start_rad  # θb = θ0: the direct movement only

    tau = np.array([0.55])  # between the grid points 0.5 and 0.6
    theta = [v[0] for v in posture_at_many(plain, tau, theta_b)]
    tip = np.array(posture(scene.robot, theta).spheres[10][0], dtype=float)  # F1's fingertip sphere
    pebble = SceneObject("pebble", tuple(tip), (0.0, 0.0, 0.0), (2.0, 2.0, 2.0))
    instance = dataclasses.replace(
        plain, scene=dataclasses.replace(scene, obstacles=(*scene.obstacles, pebble))
    )
    # at every grid point the pebble is clear of every sphere (its rows hold) ...
    pebble_rows = [r for r in model_rows(instance, list(theta_b), NUMPY) if r.index[1:2] == ("pebble",)]
    assert pebble_rows and min(float(r.body) for r in pebble_rows) >= 1.0
    # ... yet the fingertip passes through it between them
    dense = dense_check(instance, theta_b)
    assert not dense.collision_free
    assert dense.where["object"] == "pebble"
    assert 0.5 < dense.where["tau"] < 0.6


def test_footnote_4_with_the_best_known_final_posture(scenes):
    """docs/model.md §12: at Δ = 0.1 ipopt's P1b trajectory passes through the column between grid points
    (margin ≈ 0.06 at τ ≈ 0.92, a finger sphere); at Δ = 0.025 it is collision-free."""
    coarse = solve_one(prepare(resolve_instance(scenes["P1"], "b", 0.1)), "ipopt", None, 60.0, "t")
    assert coarse.status == "optimal"
    assert coarse.collision_free is False
    assert coarse.dense_where["object"] == "column"
    assert coarse.dense_where["sphere"] > 6  # a finger sphere
    assert coarse.dense_min_margin == pytest.approx(0.06, abs=0.01)
    assert coarse.dense_where["tau"] == pytest.approx(0.92, abs=0.01)
    fine = solve_one(prepare(resolve_instance(scenes["P1"], "b", 0.025)), "ipopt", None, 60.0, "t")
    assert fine.status == "optimal"
    assert fine.collision_free is True


def test_start_set_is_deterministic(scenes):
    prepared = prepare(final_posture_instance(scenes["P2"]))
    first, second = start_points(prepared, 5), start_points(prepared, 5)
    np.testing.assert_array_equal(np.array(first), np.array(second))
    np.testing.assert_array_equal(first[0], prepared.nlp.x0)
    assert all(np.all(s >= prepared.nlp.lbx) and np.all(s <= prepared.nlp.ubx) for s in first)
    assert len({tuple(s) for s in first}) == 5


def test_run_json_records(tmp_path):
    out = tmp_path / "run"
    args = ["--problem", "P1b", "--dt", "0.1", "--solver", "ipopt", "--starts", "2", "--json"]
    result = aros("run", *args, "--out", out)
    assert result.code == 0, result.output
    lines = [json.loads(line) for line in result.out.splitlines()]
    assert len(lines) == 2
    for record in lines:
        assert tuple(record) == RECORD_KEYS
        assert (record["M"], record["rows_to_solver"], record["N_T"]) == (579, 379, 10)
        assert len(record["x"]) == 11 and len(record["theta_f"]) == 11
        assert record["collision_free"] in (True, False)
        assert record["evaluations"]["f"] > 0
    assert [r["start"] for r in lines] == [0, 1]
    assert read_records(out) == lines
    header = (out / "records.csv").read_text().splitlines()[0].split(",")
    assert "x11" in header and "theta_f1" in header


BAD_RUNS = [
    ["--problem", "P1a", "--solver", "nosuch"],
    ["--problem", "P1a", "--option", "ipopt.no_such_key=1"],
    ["--problem", "P1a", "--option", "ipopt-lbfgs.tol=1"],
    ["--problem", "P1a", "--dt", "0.1"],
    ["--problem", "P1b"],
    ["--problem", "P1b", "--dt", "0.3"],
    ["--problem", "P9a"],
    ["--problem", "P1a", "--starts", "0"],
    ["--problem", "P1b", "--dt", "0.1", "--theta-f-deg", "1,2,3"],
]


@pytest.mark.parametrize("args", BAD_RUNS, ids=" ".join)
def test_run_bad_input_one_line_exit_2_nothing_written(tmp_path, args):
    out = tmp_path / "never"
    assert_one_line_exit_2(aros("run", *args, "--out", out))
    assert not out.exists()


def test_a_row_that_is_not_a_number_is_violated(scenes):
    x = np.full(11, np.nan)
    check = verify_point(final_posture_instance(scenes["P1"]), x)
    assert not check.feasible and check.max_violation == float("inf")


def test_log_names_never_collide():
    from aros_bench.judge.solve import log_file_name

    names = {log_file_name("P1a", None, s, 0, 0) for s in ("ampl:/a/b_c", "ampl:/a_b/c", "ampl:a/b/c")}
    assert len(names) == 3
    assert len(log_file_name("P1b", 0.1, "ampl:/" + "x" * 400, 0, 0)) < 120
