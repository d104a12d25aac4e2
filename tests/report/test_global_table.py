"""`table --table global` and Table 1's proof note (issue 25 item 4), from synthetic records: the
best verified point, the best bound no verified point contradicts, the gap, the times to gaps."""

import pandas as pd
from support.records import record

from aros_bench.judge.record_view import views
from aros_bench.report.global_table import GLOBAL, proof_note, proofs, time_to_gap
from aros_bench.report.tables import render


def pa(solver: str, **fields) -> dict:
    return record(part="a", solver=solver, **fields)


LOCAL = pa("ipopt", objective=1.025087)
GUROBI = pa(
    "gurobi",
    objective=1.0250871,
    dual_bound=1.0249900,
    form="poly",
    bound_trace=[[0.1, None, 0.0], [2.0, 1.03, 1.0], [9.0, 1.0250871, 1.0249]],
)
WRONG = pa(
    "scip-global",
    status="time_limit",
    objective=None,
    x=None,
    dual_bound=1.3,
    form="poly",
    bound_trace=[[1.0, None, 1.3]],
)


def test_the_best_uncontradicted_bound_proves_the_best_verified_point():
    (proof,) = proofs([LOCAL, GUROBI, WRONG]).values()  # scip-global's 1.3 is above 1.025087
    assert (proof.objective, proof.found_by) == (1.025087, "ipopt")
    assert (proof.bound, proof.proven_by) == (1.02499, "gurobi")
    assert proof.proven and proof.gap < 1e-4
    note = proof_note(proofs([LOCAL, GUROBI, WRONG]))
    assert note is not None and "P1a (bound 1.024990 by gurobi" in note


def test_a_gap_above_the_tolerance_is_not_proven_and_table_1_says_nothing():
    weak = pa("gurobi", objective=None, x=None, status="time_limit", dual_bound=1.0)
    (proof,) = proofs([LOCAL, weak]).values()
    assert not proof.proven and proof.gap > 1e-2
    assert proof_note(proofs([LOCAL, weak])) is None
    assert "proven globally" not in render([LOCAL, weak], table=1)


def test_time_to_gap_reads_the_solvers_own_progress():
    trace = GUROBI["bound_trace"]  # gaps: none, (1.03 − 1) / 1.03 = 0.029, 1.8e-4
    assert time_to_gap(trace, 0.05) == 2.0
    assert time_to_gap(trace, 1e-2) == time_to_gap(trace, 1e-3) == 9.0
    assert time_to_gap(trace, 1e-4) is None


def test_time_to_gap_is_against_the_verified_objective_when_there_is_one():
    below = [[5.0, 1.0249, 1.02485]]  # its own point 2e-4 under the verified optimum: own gap 4.9e-5
    assert time_to_gap(below, 1e-4) == 5.0
    assert time_to_gap(below, 1e-4, objective=1.025087) is None  # (1.025087 − 1.02485) / 1.025087 = 2.3e-4
    assert time_to_gap(below, 1e-3, objective=1.025087) == 5.0


def test_the_table_times_a_solver_against_the_best_verified_point():
    under = pa(
        "scip-global",
        objective=1.0249,
        status="infeasible_point",
        max_violation=2.6e-5,  # mm: refused by our check
        dual_bound=1.02485,
        form="poly",
        bound_trace=[[5.0, 1.0249, 1.02485]],
    )
    row = GLOBAL.build(views([LOCAL, under]), "first").frame.iloc[0]
    assert row["objective"] == 1.025087 and row["scip-global_s_to_0.001"] == 5.0
    assert pd.isna(row["scip-global_s_to_0.0001"])


def test_the_table_leaves_out_the_trace_of_a_contradicted_bound():
    model = GLOBAL.build(views([LOCAL, GUROBI, WRONG]), "first")
    row = model.frame.iloc[0]
    assert model.solvers == ["scip-global", "gurobi"]
    assert row["gurobi_s_to_0.01"] == 9.0 and pd.isna(row["gurobi_s_to_0.0001"])
    assert all(pd.isna(row[f"scip-global_s_to_{t:g}"]) for t in (1e-2, 1e-3, 1e-4))
    text = render([LOCAL, GUROBI, WRONG], table="global")
    assert "gurobi 9.0 / 9.0 / —" in text and "scip-global — / — / —" in text
