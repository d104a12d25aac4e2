"""The global rows on the poly form (issue 25): scip-global and gurobi through the harness, their
bounds as claims, and the bound trace they keep."""

import math

import numpy as np
import pytest

from aros_bench.judge.solve import solve_one
from aros_bench.nlp.prepared import prepare
from aros_bench.problem.instance import bounce_posture_instance
from aros_bench.problem.motion import time_grid
from aros_bench.solvers import registry
from aros_bench.solvers.base import BoundTrace, relative_gap

GLOBAL_ROWS = ("scip-global", "gurobi")
SHORT_S = 4.0  # long enough for a bound and (from the incumbent) a point, far from a proof


def installed(name: str) -> None:
    ok, why = registry.get(name).available()
    if not ok:
        pytest.skip(f"{name}: {why}")


@pytest.mark.parametrize("name", GLOBAL_ROWS)
def test_a_global_row_solves_the_poly_form_and_the_judge_sees_theta(name, p1a_prepared, tmp_path):
    installed(name)
    options = {"incumbent": True}
    record = solve_one(p1a_prepared, name, options, SHORT_S, "test", log_dir=tmp_path)
    poly = p1a_prepared.poly
    assert record.form == "poly"
    assert record.rows_to_solver == poly.nlp.m > p1a_prepared.nlp.m  # the lifting rows are the solver's
    assert record.M == p1a_prepared.problem.M  # M stays the model's (the paper's)
    assert record.status in ("optimal", "feasible", "time_limit"), (record.status, record.message)
    assert record.x is not None and len(record.x) == 11  # θ, judged in the trig form
    reference = p1a_prepared.instance.scene.reference
    objective = float(np.sum((p1a_prepared.instance.scene.robot.theta_home_rad - reference.theta_f_rad) ** 2))
    # from the incumbent, no worse than it but for Gurobi's tighter feasibility: the reference
    # point meets its rows to 1e-8, so the incumbent is it moved onto them (1.3e-6 above it on P1a)
    assert record.objective <= objective * (1 + 1e-5)
    assert record.dual_bound is not None and record.dual_bound <= record.objective * (1 + 1e-6)
    times = [point[0] for point in record.bound_trace]
    assert times == sorted(times) and times[-1] <= SHORT_S + 5.0


def test_gurobi_with_cutoff_starts_from_the_run_and_cuts_off_above_the_incumbent(p1a_prepared):
    from aros_bench.nlp.compiled import CUT_SLACK
    from aros_bench.solvers.gurobi import _start

    class Model:
        def __init__(self):
            self.params = {}

        def setParam(self, key, value):  # gurobipy's name
            self.params[key] = value

    nlp = p1a_prepared.nlp_for("poly", p1a_prepared.nlp.x0)
    model = Model()
    assert _start(model, nlp, {"incumbent": True, "cutoff": True}) is nlp.x0
    assert model.params == {"Cutoff": pytest.approx(nlp.f(nlp.incumbent) * (1 + CUT_SLACK), rel=1e-15)}
    model = Model()
    assert _start(model, nlp, {"incumbent": True}) is nlp.incumbent and model.params == {}
    assert _start(model, nlp, {"cutoff": True}) is nlp.x0 and model.params == {}


@pytest.mark.parametrize("name", GLOBAL_ROWS)
def test_a_global_row_in_the_incumbents_ball_bounds_the_whole_pa(name, p1a_prepared, tmp_path):
    """Option ball: the search is narrowed, and the bound recorded is one of the whole problem, no
    higher than the incumbent's objective (P1a's best known point, verified)."""
    installed(name)
    options = {"incumbent": True, "ball": True}
    record = solve_one(p1a_prepared, name, options, SHORT_S, "test", log_dir=tmp_path)
    cut = p1a_prepared.nlp_for("poly", p1a_prepared.nlp.x0).incumbent_ball.cut
    assert record.status in ("optimal", "feasible", "time_limit", "infeasible_point"), record.message
    assert record.dual_bound is not None and record.dual_bound <= cut
    assert record.options["ball"] is True


def test_scip_global_stops_once_its_bound_proves_the_incumbent(p1a_prepared):
    """With the incumbent, its own gap is a tenth of the gap, and the event handler ends the solve
    (claim converged) once the dual bound is within the gap of the incumbent's objective while
    SCIP's own best point is no worse than the incumbent."""
    installed("scip-global")
    from aros_bench.solvers.base import CpuBudget
    from aros_bench.solvers.scip_global import ScipGlobal

    class Model:
        def __init__(self):
            self.params, self.primal, self.dual, self.interrupted = {}, 1e20, 0.0, False

        def setParam(self, key, value):
            self.params[key] = value

        def createSol(self):
            return object()

        def getVars(self):
            return []

        def addSol(self, solution, free):
            pass

        def includeEventhdlr(self, handler, name, doc):
            pass

        def getPrimalbound(self):
            return self.primal

        def getDualbound(self):
            return self.dual

        def interruptSolve(self):
            self.interrupted = True

    nlp = p1a_prepared.nlp_for("poly", p1a_prepared.nlp.x0)
    objective = nlp.f(nlp.incumbent)
    plugin, model = ScipGlobal(), Model()
    plugin._budget = CpuBudget(60.0)
    plugin.configure(model, nlp, {"gap": 1e-4, "incumbent": True})
    assert model.params == {"limits/gap": pytest.approx(1e-5)}
    model.primal, model.dual = objective, objective * (1 - 2e-4)
    plugin.on_event(model, 1.0)
    assert not model.interrupted and not plugin._proved
    model.primal, model.dual = objective * (1 + 1e-5), objective * (1 - 0.9e-4)  # SCIP refused it
    plugin.on_event(model, 2.0)
    assert not model.interrupted and not plugin._proved  # its own point is worse: its own gap decides
    model.primal = objective * (1 - 4e-5)  # a point of its own just below the incumbent
    plugin.on_event(model, 3.0)
    assert model.interrupted and plugin._proved


@pytest.mark.parametrize("name", GLOBAL_ROWS)
def test_the_solver_is_handed_the_balls_bounds(name, p1a_prepared, monkeypatch):
    """Option ball changes what reaches the solver: Gurobi's model and SCIP's .nl are built from
    the narrowed bounds (both read lbx/ubx of the NLP they are handed)."""
    installed(name)
    from aros_bench.solvers import gurobi, scip

    handed = []
    if name == "gurobi":
        build = gurobi._build
        monkeypatch.setattr(gurobi, "_build", lambda model, nlp: handed.append(nlp) or build(model, nlp))
    else:
        solve = scip.Scip.solve
        monkeypatch.setattr(
            scip.Scip, "solve", lambda self, nlp, *a: handed.append(nlp) or solve(self, nlp, *a)
        )
    nlp = p1a_prepared.nlp_for("poly", p1a_prepared.nlp.x0)
    plugin = registry.get(name)
    from aros_bench.solvers.base import Limits

    for options in ({"incumbent": True}, {"incumbent": True, "ball": True}):
        plugin.solve(nlp, {**options, "node_limit": 1}, Limits(time_s=1.0))  # what it is handed counts
    whole, narrowed = handed
    assert np.array_equal(whole.lbx, nlp.lbx) and np.array_equal(whole.ubx, nlp.ubx)
    ball = nlp.incumbent_ball
    assert np.array_equal(narrowed.lbx, ball.lbx) and np.array_equal(narrowed.ubx, ball.ubx)


def test_a_bound_is_capped_at_the_balls_cut():
    from types import SimpleNamespace

    from aros_bench.solvers.base import whole_bound

    ball = SimpleNamespace(incumbent_ball=SimpleNamespace(cut=1.025))
    assert whole_bound(ball, 1.03) == 1.025 and whole_bound(ball, 1.0) == 1.0
    assert whole_bound(ball, None) is None
    assert whole_bound(SimpleNamespace(incumbent_ball=None), 1.03) == 1.03


def test_a_record_made_without_a_solve_counts_the_rows_of_the_form(p1a_prepared):
    from aros_bench.judge.solve import base_record

    lost = base_record(p1a_prepared, "scip-global", "test")  # as a sweep writes a worker lost to its limit
    assert (lost.form, lost.rows_to_solver) == ("poly", p1a_prepared.poly.nlp.m)
    assert base_record(p1a_prepared, "ipopt", "test").rows_to_solver == p1a_prepared.nlp.m


@pytest.mark.parametrize("name", GLOBAL_ROWS)
def test_a_pb_is_skipped_by_a_global_row(name, p1a_prepared):
    installed(name)
    instance = bounce_posture_instance(
        p1a_prepared.instance.scene, time_grid(0.1), p1a_prepared.instance.scene.reference.theta_f_rad
    )
    record = solve_one(prepare(instance), name, None, SHORT_S, "test")
    assert record.status == "skipped" and "Pa only" in record.message


def test_the_trace_keeps_every_new_primal_and_each_eighth_of_a_decade_of_gap():
    trace = BoundTrace()
    trace.add(0.0, None, 0.0)
    trace.add(1.0, 2.0, 0.5)  # a first primal: kept
    trace.add(2.0, 2.0, 0.51)  # hardly closer: dropped
    trace.add(3.0, 2.0, 1.9)  # gap 0.75 → 0.05: kept
    trace.add(4.0, 1.99, 1.9)  # a new primal: kept
    trace.add(5.0, 1.99, 1.9001)  # dropped, but the last state is kept on close
    points = trace.close()
    assert [p[0] for p in points] == [0.0, 1.0, 3.0, 4.0, 5.0]
    gaps = [relative_gap(p, d) for _, p, d in points]
    assert gaps[0] is None and math.isclose(gaps[1], 0.75) and gaps[-1] < gaps[-2]
