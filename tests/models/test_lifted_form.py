"""Pa's second algebraic form, `poly` (models/lifted.py): a QCQP built from the same rows as the trig
model, which it must equal at every lifted point; and `export --form poly`."""

import math

import numpy as np
import pyomo.environ as pyo
import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.lifted import build_poly_model, cos_range, lift_point, sin_range
from aros_bench.models.pyomo_model import build_model

PAPER_PA = ("P1a", "P2a", "P3a", "P4a")


def pa(problem: str):
    return resolve_instance(resolve_scene(problem, None, None)[0], "a", None)


def random_postures(instance, count: int, seed: int) -> list[np.ndarray]:
    robot, rng = instance.scene.robot, np.random.default_rng(seed)
    found = []
    for _ in range(count):
        theta = rng.uniform(robot.theta_min_rad, robot.theta_max_rad)
        for joint, value in instance.fixed.items():
            theta[joint - 1] = value
        found.append(theta)
    return found


@pytest.mark.parametrize("problem", PAPER_PA)
def test_the_lifted_rows_at_the_lifted_point_are_the_trig_rows(problem):
    """At any θ within the limits, every row of the trig model equals the same row of the poly
    model at the lifted point, the lifting rows hold there, and the objectives agree."""
    instance = pa(problem)
    trig, poly = build_model(instance).model, build_poly_model(instance).model
    trig_rows = list(trig.component_data_objects(pyo.Constraint, active=True))
    for theta in random_postures(instance, 6, seed=hash(problem) % 1000):
        for j in trig.theta_f:
            if not trig.theta_f[j].fixed:
                trig.theta_f[j].value = float(theta[j - 1])
        lift_point(poly, list(theta))
        for row in trig_rows:
            lifted = poly.find_component(row.name)
            assert lifted is not None, row.name
            want = pyo.value(row.body)
            assert pyo.value(lifted.body) == pytest.approx(want, rel=1e-12, abs=1e-9), row.name
        for block in ("lifted_def", "trig_sin", "trig_cos", "trig_circle", "orthonormal"):
            for row in getattr(poly, block).values():
                assert pyo.value(row.body) == pytest.approx(pyo.value(row.upper), abs=1e-9), row.name
        assert pyo.value(poly.objective) == pytest.approx(pyo.value(trig.objective), rel=1e-14)
        for var in poly.component_data_objects(pyo.Var):  # the lifted point is inside every bound
            assert var.lb is None or var.value >= var.lb - 1e-9, var.name
            assert var.ub is None or var.value <= var.ub + 1e-9, var.name


@pytest.mark.parametrize("problem", PAPER_PA)
def test_the_poly_form_is_a_qcqp_of_55_variables_with_14_trig_rows(problem):
    """The issue's prototype: 55 variables, 14 trig-defining rows; every other row at most quadratic."""
    model = build_poly_model(pa(problem)).model
    free = [v for v in model.component_data_objects(pyo.Var) if not v.fixed]
    assert len(free) == 55
    trig = [*model.trig_sin.values(), *model.trig_cos.values()]
    assert len(trig) == 14
    others = [r for r in model.component_data_objects(pyo.Constraint, active=True) if r not in set(trig)]
    assert max(r.body.polynomial_degree() for r in others) == 2
    assert all(r.body.polynomial_degree() is not None for r in others)


@pytest.mark.parametrize(("low", "high"), [(-0.3, 0.4), (-2.0, 2.5), (1.0, 1.2), (-math.pi, 0.1), (0.2, 7.0)])
def test_sin_and_cos_ranges_bound_every_value_and_are_reached(low, high):
    taus = np.linspace(low, high, 20001)
    for bounds, f in ((sin_range(low, high), np.sin), (cos_range(low, high), np.cos)):
        values = f(taus)
        assert bounds[0] <= values.min() + 1e-12 and values.max() <= bounds[1] + 1e-12
        assert values.min() == pytest.approx(bounds[0], abs=1e-6)
        assert values.max() == pytest.approx(bounds[1], abs=1e-6)


def test_export_form_poly_writes_the_lifted_nl_and_refuses_pb(tmp_path):
    poly = ["export", "--form", "poly", "--format", "nl"]
    assert aros(*poly, "--problem", "P1a", "--out", tmp_path / "p.nl").code == 0
    header = (tmp_path / "p.nl").read_text().splitlines()[1].split()
    assert header[:2] == ["55", "172"]  # variables, constraints: 100, and 72 orthonormality rows
    refused = aros(*poly, "--problem", "P1b", "--dt", "0.1", "--out", tmp_path / "b.nl")
    assert_one_line_exit_2(refused, "Pa only")
    assert not (tmp_path / "b.nl").exists()
