import numpy as np
import pyomo.environ as pyo
import pytest
from support.paper import PAPER_M
from support.postures import random_postures

from aros_bench.models.catalog import PAPER_DTS
from aros_bench.models.pyomo_model import build_model
from aros_bench.models.rows import model_rows, model_size
from aros_bench.problem.instance import bounce_posture_instance, final_posture_instance
from aros_bench.problem.motion import time_grid
from aros_bench.robot.kinematics import NUMPY


def instance_of(scene, dt):
    if dt is None:
        return final_posture_instance(scene)
    return bounce_posture_instance(scene, time_grid(dt), scene.robot.theta_home_rad)


@pytest.mark.parametrize(("name", "dt"), list(PAPER_M))
def test_row_count_equals_paper(scenes, name, dt):
    instance = instance_of(scenes[name], dt)
    problem = build_model(instance)
    assert PAPER_M[(name, dt)] == problem.M
    assert problem.n_vars == (7 if dt is None else 10)
    assert model_size(instance) == (problem.n_vars, problem.M)  # what `list problems` shows


def test_paper_dts_are_the_tables():
    assert PAPER_DTS == (0.1, 0.05, 0.025)


def _set(problem, x):
    for j in range(1, 12):
        if not problem.variable[j].fixed:
            problem.variable[j].set_value(float(x[j - 1]))


def _pyomo_rows(problem):
    return [
        (
            c.name,
            pyo.value(c.body),
            c.lower if c.lower is None else pyo.value(c.lower),
            c.upper if c.upper is None else pyo.value(c.upper),
        )
        for c in problem.model.component_data_objects(pyo.Constraint, active=True)
    ]


@pytest.mark.parametrize(("name", "dt"), [("P2", None), ("P3", None), ("P4", 0.25), ("P1", 0.5)])
def test_pyomo_rows_equal_numpy_rows_at_random_postures(scenes, name, dt):
    problem = build_model(instance_of(scenes[name], dt))
    instance = problem.instance
    for x in random_postures(scenes[name].robot, 3, seed=7):
        x = x.copy()
        for j, value in instance.fixed.items():
            x[j - 1] = value
        _set(problem, x)
        expected = model_rows(instance, list(x), NUMPY)
        got = _pyomo_rows(problem)
        assert len(got) == len(expected)
        for (label, body, lower, upper), row in zip(got, expected, strict=True):
            index = ",".join(str(i) for i in row.index)
            assert label == (f"{row.block}[{index}]" if row.index else row.block)
            assert body == pytest.approx(float(row.body), rel=1e-9, abs=1e-9)
            assert (lower, upper) == (row.lower, row.upper)


def test_row_order_follows_model_md(scenes):
    problem = build_model(instance_of(scenes["P2"], 0.1))
    names = [
        c.parent_component().name for c in problem.model.component_data_objects(pyo.Constraint, active=True)
    ]
    blocks = list(dict.fromkeys(names))
    assert blocks == ["joint_limit", "obstacle", "finger_coupling", "bounce_limit"]
    obstacle_keys = list(problem.model.obstacle.keys())
    assert obstacle_keys[0] == (1, "O1", 1)
    assert obstacle_keys[21] == (1, "O2", 1)
    assert obstacle_keys[42] == (1, "column", 1)
    assert obstacle_keys[63] == (2, "O1", 1)
    pa = build_model(instance_of(scenes["P1"], None))
    pa_blocks = list(
        dict.fromkeys(c.parent_component().name for c in pa.model.component_data_objects(pyo.Constraint))
    )
    assert pa_blocks == ["position", "orientation", "obstacle", "joint_limit"]


def test_kinematics_are_named_expressions_not_inlined(scenes):
    problem = build_model(instance_of(scenes["P1"], 0.1))
    model = problem.model
    assert len(model.theta) == 9 * 11
    assert len(model.sphere_center) == 9 * 21 * 3
    row = model.obstacle[5, "O1", 21]
    named = [arg for arg in _walk(row.body) if getattr(arg, "is_named_expression_type", lambda: False)()]
    assert named, "sphere centres must enter the rows as named Expressions"


def _walk(expr):
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        if getattr(node, "is_named_expression_type", lambda: False)():
            continue
        stack.extend(getattr(node, "args", ()))


def test_fixed_joints(scenes):
    pa = build_model(instance_of(scenes["P3"], None))
    fixed = {j for j in range(1, 12) if pa.variable[j].fixed}
    assert fixed == {8, 9, 10, 11}
    star = pa.instance.grip.theta_star_rad
    assert [pa.variable[j].value for j in (9, 10, 11)] == [star] * 3
    pb = build_model(instance_of(scenes["P3"], 0.05))
    assert {j for j in range(1, 12) if pb.variable[j].fixed} == {8}


def test_trajectory_ends(scenes):
    from aros_bench.problem.motion import posture_at

    scene = scenes["P1"]
    theta0 = scene.robot.theta_home_rad
    theta_f = theta0 + 0.1
    theta_b = theta0 - 0.2
    np.testing.assert_allclose(posture_at(0.0, theta0, theta_f, theta_b), theta0, atol=1e-15)
    np.testing.assert_allclose(posture_at(1.0, theta0, theta_f, theta_b), theta_f, atol=1e-12)
    np.testing.assert_allclose(posture_at(0.5, theta0, theta_f, theta_b), theta0 + 0.05 - 0.2, atol=1e-12)


@pytest.mark.parametrize("problem", ["P1b", "P2b", "P3b", "P4b"])
def test_pb_violations_at_once_equal_the_rows_one_by_one(problem):
    """row_violations evaluates Pb's rows for every instant at once; the rows of models/rows.py,
    one by one, give the same largest violation and the same worst row's name."""
    from aros_bench.models.catalog import resolve_instance, resolve_scene
    from aros_bench.models.feasibility import _each_row, row_violations

    rng = np.random.default_rng(11)
    for dt in (0.1, 0.05):
        instance = resolve_instance(resolve_scene(problem, None, None)[0], "b", dt)
        robot = instance.scene.robot
        for k in range(12):
            if k % 3:
                x = rng.uniform(robot.theta_min_rad - 0.3, robot.theta_max_rad + 0.3)
            else:
                x = instance.start_rad + rng.normal(0.0, 0.02, 11)
            if k % 4 == 0:
                x[7], x[9] = 0.0, x[8]  # the fixed spread and the coupling held: other rows decide
            want, got = _each_row(instance, x), row_violations(instance, x)
            assert got[1] == want[1]
            assert abs(got[0] - want[0]) <= 1e-12 * max(1.0, want[0])
