import numpy as np
import pyomo.environ as pyo
import pytest
from pyomo.core.expr.calculus.derivatives import Modes, differentiate
from support.hs071 import hs071

from aros_bench.errors import UserError
from aros_bench.models.catalog import resolve_instance
from aros_bench.models.pyomo_model import build_model
from aros_bench.nlp.compiled import compile_model
from aros_bench.problem.motion import time_grid

TOL = 1e-9


def close(a, b):
    return abs(a - b) <= TOL * (1 + abs(b))


def instance_of(scenes, name, dt):
    return resolve_instance(scenes[name], "a" if dt is None else "b", dt)


@pytest.mark.parametrize(
    ("name", "dt", "rows"),
    [("P1", None, 25), ("P2", None, 46), ("P3", 0.1, 379), ("P4", 0.1, 568), ("P1", 0.05, 799)],
)
def test_rows_to_solver_match_model_md(scenes, name, dt, rows):
    problem = build_model(instance_of(scenes, name, dt))
    nlp = compile_model(problem.model)
    assert nlp.m == rows
    assert nlp.M == problem.M
    assert nlp.n == problem.n_vars


@pytest.mark.parametrize(("name", "dt"), [("P2", None), ("P4", None), ("P3", 0.25)])
def test_values_and_first_derivatives_equal_pyomo(scenes, name, dt):
    inst = instance_of(scenes, name, dt)
    problem = build_model(inst)
    nlp = compile_model(problem.model)
    free = [problem.variable[j] for j in inst.free_joints]
    rows = {c.name: c for c in problem.model.component_data_objects(pyo.Constraint, active=True)}
    rng = np.random.default_rng(1)
    low = np.where(np.isfinite(nlp.lbx), nlp.lbx, -3)
    high = np.where(np.isfinite(nlp.ubx), nlp.ubx, 3)
    for _ in range(3):
        x = rng.uniform(low, high)
        for var, value in zip(free, x, strict=True):
            var.set_value(float(value))
        assert close(nlp.f(x), pyo.value(problem.model.objective))
        grad = differentiate(problem.model.objective.expr, wrt_list=free, mode=Modes.reverse_numeric)
        np.testing.assert_allclose(nlp.grad(x), grad, rtol=TOL, atol=TOL)
        g = nlp.g(x)
        jac = nlp.jac(x).toarray()
        for i, name_ in enumerate(nlp.row_names):
            body = rows[name_].body
            assert close(g[i], pyo.value(body)), name_
            expected = differentiate(body, wrt_list=free, mode=Modes.reverse_numeric)
            np.testing.assert_allclose(jac[i], expected, rtol=TOL, atol=TOL, err_msg=name_)


def test_hessian_against_finite_differences(scenes):
    nlp = compile_model(build_model(instance_of(scenes, "P3", None)).model)
    rng = np.random.default_rng(2)
    x = nlp.x0 + rng.normal(0, 0.1, nlp.n)
    lam = rng.normal(0, 1, nlp.m)
    lower = nlp.hess(x, 1.0, lam).toarray()
    hess = lower + lower.T - np.diag(np.diag(lower))

    def grad_lagrangian(z):
        return nlp.grad(z) + nlp.jac(z).T @ lam

    h = 1e-6
    fd = np.array(
        [(grad_lagrangian(x + h * e) - grad_lagrangian(x - h * e)) / (2 * h) for e in np.eye(nlp.n)]
    )
    np.testing.assert_allclose(hess, fd, rtol=1e-5, atol=1e-5)


def test_presolve_turns_single_variable_rows_into_bounds(scenes):
    inst = instance_of(scenes, "P1", None)
    nlp = compile_model(build_model(inst).model)
    robot = scenes["P1"].robot
    free = [j - 1 for j in inst.free_joints]
    np.testing.assert_allclose(nlp.lbx, robot.theta_min_rad[free])
    np.testing.assert_allclose(nlp.ubx, robot.theta_max_rad[free])
    assert not any(name.startswith("joint_limit") for name in nlp.row_names)


def test_pb_bounds_are_the_tightest_over_time(scenes):
    inst = resolve_instance(scenes["P1"], "b", 0.1)
    nlp = compile_model(build_model(inst).model)
    from aros_bench.problem.motion import bounce_profile, direct_profile

    robot = scenes["P1"].robot
    j = 2  # θ2, 0-based 1
    theta0, theta_f = robot.theta_home_rad[j - 1], inst.theta_f_rad[j - 1]
    limits = [robot.theta_min_rad[j - 1]]
    for i in inst.grid.interior:
        tau = inst.grid.tau(i)
        q = bounce_profile(tau)
        limits.append(
            theta0 + (robot.theta_min_rad[j - 1] - theta0 - (theta_f - theta0) * direct_profile(tau)) / q
        )
    assert nlp.lbx[j - 1] == pytest.approx(max(limits), abs=1e-12)


def test_constant_row_that_fails_is_user_error():
    m = pyo.ConcreteModel()
    m.x = pyo.Var(initialize=1.0)
    m.y = pyo.Var(initialize=2.0)
    m.y.fix()
    m.bad = pyo.Constraint(expr=m.y >= 3)
    m.objective = pyo.Objective(expr=m.x**2)
    with pytest.raises(UserError, match="bad"):
        compile_model(m)


def test_hs071_compiles():
    nlp = hs071()
    assert (nlp.n, nlp.m) == (4, 2)
    assert nlp.f(np.array([1.0, 5, 5, 1])) == pytest.approx(16.0)
    assert list(nlp.lbx) == [1.0] * 4
    time_grid(0.1)
