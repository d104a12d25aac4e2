"""Every local solver plugin on P1a through the whole harness (compile, solve, verify).

Most reach a verified optimum at their defaults. Where one does not, the options that get it
there are given here and the default behaviour is pinned too, so a change either way shows.
"""

import pytest

from aros_bench.judge.solve import solve_one
from aros_bench.solvers import registry
from aros_bench.solvers.registry import solver_options

AT_DEFAULTS = {  # solver: the statuses it reaches from θ0 at its own defaults
    "ipopt": {"optimal"},
    "ipopt-lbfgs": {"optimal"},  # a worse local optimum, 17.197519, as in results/paper
    "cyipopt": {"optimal"},
    "uno-filtersqp": {"optimal"},
    "nlopt-slsqp": {"optimal"},
    "scipy-slsqp": {"optimal"},
    "nlopt-auglag": {"feasible"},  # ends with nlopt's FAILURE code at a feasible point
    "snopt": {"iteration_limit"},  # 1000 major iterations without row scaling
    "bonmin": {"local_infeasibility"},  # its inner Ipopt settings declare P1a infeasible
}
TUNED = {  # options that make the same solver reach a verified optimum
    "snopt": {"scale_option": 2},
    "bonmin": {"num_resolve_at_root": 10},  # 5 sufficed until a change of rounding (issue 11)
}


@pytest.mark.parametrize("solver", sorted(AT_DEFAULTS))
def test_p1a_at_defaults(p1a_prepared, solver):
    if not registry.get(solver).available()[0]:
        pytest.skip(registry.get(solver).available()[1])
    record = solve_one(p1a_prepared, solver, None, 60.0, "test")
    assert record.status in AT_DEFAULTS[solver], (record.status, record.solver_status, record.message)
    if record.status in ("optimal", "feasible"):
        assert record.max_violation <= 1e-6
        assert record.objective >= 1.025085 - 1e-6  # nothing beats the best known P1a (docs/model.md)


@pytest.mark.parametrize("solver", sorted(TUNED))
def test_p1a_with_tuned_options(p1a_prepared, solver):
    if not registry.get(solver).available()[0]:
        pytest.skip(registry.get(solver).available()[1])
    record = solve_one(p1a_prepared, solver, solver_options(solver, TUNED[solver]), 60.0, "test")
    assert record.status == "optimal", (record.solver_status, record.message)
    assert record.max_violation <= 1e-6
