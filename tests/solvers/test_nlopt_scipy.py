"""The nlopt and scipy plugins on HS071: the optimum, option checking, an infeasible variant and a
tiny time limit."""

import numpy as np
import pytest
from support.hs071 import F_STAR, hs071, infeasible_hs071

from aros_bench.errors import UserError
from aros_bench.nlp.compiled import CompiledNLP
from aros_bench.solvers import nlopt_solvers, scipy_solvers
from aros_bench.solvers.base import Claim, Limits, Solver

PLUGINS: dict = {}
nlopt_solvers.register_all(PLUGINS.__setitem__)
scipy_solvers.register_all(PLUGINS.__setitem__)
NAMES = ["nlopt-slsqp", "nlopt-auglag", "scipy-slsqp", "scipy-trust-constr"]
# trust-constr's default gtol stops at 17.014034; these reach f* (the recorded defaults stay as they are)
TIGHT = {"scipy-trust-constr": {"gtol": 1e-12, "xtol": 1e-16, "barrier_tol": 1e-12}}


def plugin(name: str) -> Solver:
    solver = PLUGINS[name]()
    assert solver.name == name
    assert solver.available() == (True, "")
    return solver


def violation(nlp: CompiledNLP, x: np.ndarray) -> float:
    g = nlp.g(x)
    rows = np.maximum(nlp.lbg - g, g - nlp.ubg)
    bounds = np.maximum(nlp.lbx - x, x - nlp.ubx)
    return float(np.max(np.concatenate([rows, bounds]), initial=0.0))


@pytest.fixture(scope="module")
def nlp() -> CompiledNLP:
    return hs071()


@pytest.fixture(scope="module")
def infeasible() -> CompiledNLP:
    return infeasible_hs071()  # Σ x² = 200: at most 100 on [1, 5]⁴


def test_all_registered() -> None:
    assert sorted(PLUGINS) == sorted(NAMES)
    assert {PLUGINS[name]().family for name in NAMES} == {"nlopt", "scipy"}


@pytest.mark.parametrize("name", NAMES)
def test_hs071_optimum(name: str, nlp: CompiledNLP) -> None:
    solver = plugin(name)
    result = solver.solve(nlp, solver.options.merge(name, TIGHT.get(name, {})), Limits(time_s=30))
    assert result.claim == Claim.CONVERGED, result.solver_status
    assert nlp.f(result.x) == pytest.approx(F_STAR, rel=1e-6)
    assert np.all(result.x >= nlp.lbx) and np.all(result.x <= nlp.ubx)
    assert violation(nlp, result.x) <= 1e-6
    assert result.evaluations["f"] > 0


@pytest.mark.parametrize("name", NAMES)
def test_unknown_option(name: str) -> None:
    solver = plugin(name)
    with pytest.raises(UserError, match="no_such_option"):
        solver.options.merge(name, {"no_such_option": 1})
    assert solver.options.merge(name, {}) == solver.options.defaults


@pytest.mark.parametrize("name", NAMES)
def test_infeasible_never_claims_a_feasible_optimum(name: str, infeasible: CompiledNLP) -> None:
    solver = plugin(name)
    fewer = {"scipy-trust-constr": {"maxiter": 300}}.get(name, {})  # its 3000 iterations take 9 s
    result = solver.solve(infeasible, solver.options.merge(name, fewer), Limits(time_s=30))
    assert result.claim in tuple(Claim)
    if result.claim == Claim.CONVERGED:
        assert result.x is not None and violation(infeasible, result.x) > 1e-6


def test_tiny_time_limit(nlp: CompiledNLP) -> None:
    solver = plugin("scipy-trust-constr")
    result = solver.solve(nlp, solver.options.merge(solver.name, {}), Limits(time_s=1e-9))
    assert result.claim in (Claim.TIME_LIMIT, Claim.CONVERGED)


def test_defaults_recorded() -> None:
    assert PLUGINS["nlopt-slsqp"]().options.defaults == {"ftol_rel": 1e-10, "maxeval": 20000}
    assert PLUGINS["scipy-slsqp"]().options.defaults == {"ftol": 1e-10, "maxiter": 3000}
    assert PLUGINS["scipy-trust-constr"]().options.defaults == {"gtol": 1e-8, "maxiter": 3000}
