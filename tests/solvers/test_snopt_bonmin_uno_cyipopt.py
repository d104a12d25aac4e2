"""The snopt, bonmin, uno-filtersqp and cyipopt plugins on HS071, an infeasible HS071 and P1a."""

import numpy as np
import pytest
from support.hs071 import F_STAR, hs071, infeasible_hs071

from aros_bench.errors import UserError
from aros_bench.solvers import bonmin, cyipopt_solver, snopt, uno
from aros_bench.solvers.base import Claim, Limits

FACTORIES = {}
for module in (snopt, bonmin, uno, cyipopt_solver):
    module.register_all(FACTORIES.__setitem__)
TOL = 1e-6


@pytest.fixture(params=sorted(FACTORIES))
def plugin(request):
    solver = FACTORIES[request.param]()
    ok, why = solver.available()
    if not ok:
        pytest.skip(f"{request.param}: {why}")
    return solver


def solve(plugin, nlp, tmp_path, **options):
    limits = Limits(time_s=30.0, log_path=tmp_path / f"{plugin.name}.log")
    return plugin.solve(nlp, plugin.options.merge(plugin.name, options), limits)


def feasible(nlp, x) -> bool:
    if x is None or not np.all(np.isfinite(x)):
        return False
    g = nlp.g(x)
    return bool(
        np.all(x >= nlp.lbx - TOL) and np.all(x <= nlp.ubx + TOL)
        and np.all(g >= nlp.lbg - TOL) and np.all(g <= nlp.ubg + TOL)
    )  # fmt: skip


def test_registered_names():
    assert set(FACTORIES) == {"snopt", "bonmin", "uno-filtersqp", "cyipopt"}
    assert {name: FACTORIES[name]().family for name in FACTORIES} == {
        "snopt": "snopt", "bonmin": "bonmin", "uno-filtersqp": "uno", "cyipopt": "ipopt",
    }  # fmt: skip


def test_hs071(plugin, tmp_path):
    nlp = hs071()
    result = solve(plugin, nlp, tmp_path)
    assert result.claim == Claim.CONVERGED, result.solver_status
    assert abs(nlp.f(result.x) - F_STAR) <= TOL * F_STAR
    assert feasible(nlp, result.x)
    assert plugin.version()
    assert (tmp_path / f"{plugin.name}.log").stat().st_size > 0


def test_p1a(plugin, p1a_nlp, tmp_path):
    result = solve(plugin, p1a_nlp, tmp_path)
    assert result.claim in tuple(Claim)
    if result.claim == Claim.CONVERGED:
        assert feasible(p1a_nlp, result.x)


def test_infeasible_hs071_is_not_converged(plugin, tmp_path):
    nlp = infeasible_hs071()
    result = solve(plugin, nlp, tmp_path)
    assert not (result.claim == Claim.CONVERGED and feasible(nlp, result.x))


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_unknown_option_is_rejected(name):
    solver = FACTORIES[name]()
    with pytest.raises(UserError, match="unknown option"):
        solver.options.merge(name, {"no_such_option": 1})
    kinds = solver.options.kinds  # a declared key of a numeric kind (bonmin's algorithm takes a string)
    known = sorted(key for key in solver.options.extra if kinds.get(key, float) in (int, float))[0]
    assert known in solver.options.merge(name, {known: 1})
