"""The poly form as a solver is handed it (nlp/poly_form.py): the same problem as the trig form at
every lifted point, its rows as data equal to its compiled rows, θ read back unchanged, and the
scene's reference posture lifted into a feasible incumbent."""

import numpy as np
import pyomo.environ as pyo
import pytest

from aros_bench.errors import UserError
from aros_bench.nlp.polynomial import Polynomial, TrigLink
from aros_bench.nlp.prepared import prepare, start_points
from aros_bench.problem.instance import final_posture_instance


def violation(nlp, x) -> float:
    g = nlp.g(x)
    rows = np.maximum(np.maximum(nlp.lbg - g, g - nlp.ubg), 0.0)
    box = np.maximum(np.maximum(nlp.lbx - x, x - nlp.ubx), 0.0)
    return float(max(rows.max(initial=0.0), box.max(initial=0.0)))


def data_rows(rows, x) -> np.ndarray:
    """The rows as nlp.g writes them (body = s − sin θ for a trig link), from the data alone."""
    values = []
    for row in rows.rows:
        if isinstance(row, TrigLink):
            function = np.sin if row.function == "sin" else np.cos
            values.append(x[row.value] - function(x[row.angle]))
        else:
            values.append(row.at(x))
    return np.array(values)


@pytest.fixture(scope="module", params=["P1", "P2", "P3", "P4"])
def prepared(request, scenes):
    return prepare(final_posture_instance(scenes[request.param]))


def test_rows_as_data_equal_the_compiled_rows_at_lifted_and_unlifted_points(prepared):
    poly = prepared.poly
    rows = poly.rows
    assert isinstance(rows.objective, Polynomial)
    assert sum(isinstance(r, TrigLink) for r in rows.rows) == 14  # sin and cos of 7 free joints
    rng = np.random.default_rng(3)
    for start in start_points(prepared, 5):
        lifted = poly.lift(start)
        off = lifted + rng.normal(scale=0.1, size=lifted.shape)  # not on the lifting: still equal
        for x in (lifted, off):
            assert np.allclose(data_rows(rows, x), poly.nlp.g(x), rtol=1e-12, atol=1e-9)
            assert rows.objective.at(x) == pytest.approx(poly.nlp.f(x), rel=1e-12, abs=1e-12)


def test_a_lifted_point_is_the_trig_point_the_judge_sees(prepared):
    for start in start_points(prepared, 5):
        nlp = prepared.nlp_for("poly", start)
        assert np.array_equal(prepared.free_theta("poly", nlp.x0), start)
        assert nlp.f(nlp.x0) == pytest.approx(prepared.nlp.f(start), rel=1e-13, abs=1e-14)
        trig_violation = violation(prepared.nlp, start)
        assert violation(nlp, nlp.x0) == pytest.approx(trig_violation, rel=1e-9, abs=1e-9)


def test_the_incumbent_is_the_reference_posture_lifted_onto_its_rows(prepared):
    """Moved by at most 2e−6 rad onto its rows to 1e−11 (Gurobi's tolerance is 1e−9), its
    objective no more than 2e−6 relative above the reference's."""
    nlp = prepared.nlp_for("poly", prepared.nlp.x0)
    reference = prepared.instance.scene.reference.theta_f_rad
    free = reference[[j - 1 for j in prepared.instance.free_joints]]
    assert np.allclose(prepared.free_theta("poly", nlp.incumbent), free, rtol=0, atol=2e-6)
    assert violation(nlp, prepared.poly.lift(free)) > 1e-9  # as IPOPT left it: Gurobi refuses it
    assert violation(nlp, nlp.incumbent) <= 1e-11
    assert nlp.f(nlp.incumbent) == pytest.approx(prepared.nlp.f(free), rel=2e-6)
    assert nlp.polynomial is prepared.poly.rows


def test_the_orthonormality_rows_hold_at_random_postures_and_at_the_reference(prepared):
    """RᵀR = I and RRᵀ = I of every lifted frame, redundant rows the relaxation gains by: they hold
    to rounding at every lifted θ within the limits and at the lifted reference posture."""
    poly = prepared.poly
    names = [k for k, name in enumerate(poly.nlp.row_names) if name.startswith("orthonormal[")]
    assert len(names) == 72  # frames 2–7 of the arm, 6 column and 6 row identities each
    robot, rng = prepared.instance.scene.robot, np.random.default_rng(25)
    free = [j - 1 for j in prepared.instance.free_joints]
    postures = [rng.uniform(robot.theta_min_rad, robot.theta_max_rad)[free] for _ in range(20)]
    postures.append(prepared.instance.scene.reference.theta_f_rad[free])
    for theta in postures:
        x = poly.lift(theta)
        g = poly.nlp.g(x)[names]
        assert np.abs(g - poly.nlp.lbg[names]).max() <= 1e-12
        assert np.array_equal(poly.nlp.lbg[names], poly.nlp.ubg[names])  # equalities
    for k in names:
        assert isinstance(poly.rows.rows[k], Polynomial)  # quadratic, no trig


def inside(x, lbx, ubx) -> bool:
    return bool(np.all(x >= lbx - 1e-12) and np.all(x <= ubx + 1e-12))


def test_the_incumbent_ball_holds_the_incumbent_and_every_posture_at_least_as_good(prepared):
    """The narrowed box of option `ball` (ball_at) is a valid cut: postures around θ0 out to 1.5×
    the ball's radius, every one that is at most the cut's objective lies inside its bounds (θ,
    sines and cosines), and the incumbent does too. It is narrower than the joint limits."""
    nlp = prepared.nlp_for("poly", prepared.nlp.x0)
    ball, poly = nlp.incumbent_ball, prepared.poly
    assert ball.cut == pytest.approx(nlp.f(nlp.incumbent), rel=2e-6) and ball.cut > nlp.f(nlp.incumbent)
    assert inside(nlp.incumbent, ball.lbx, ball.ubx)
    assert np.all(ball.lbx >= nlp.lbx) and np.all(ball.ubx <= nlp.ubx)
    narrowed = (ball.ubx - ball.lbx)[poly.theta_columns] < (nlp.ubx - nlp.lbx)[poly.theta_columns] - 0.1
    assert narrowed.sum() >= 3  # rad: the ball is a real cut on every paper Pa
    robot, rng = prepared.instance.scene.robot, np.random.default_rng(26)
    free = [j - 1 for j in prepared.instance.free_joints]
    theta0 = robot.theta_home_rad[free]
    radius = np.sqrt(ball.cut)
    better = 0
    for _ in range(400):
        direction = rng.normal(size=len(free))
        theta = theta0 + direction / np.linalg.norm(direction) * radius * rng.uniform(0.0, 1.5)
        theta = np.clip(theta, robot.theta_min_rad[free], robot.theta_max_rad[free])
        x = poly.lift(theta)
        if nlp.f(x) <= ball.cut:
            better += 1
            assert inside(x, ball.lbx, ball.ubx), theta
        if not inside(x, ball.lbx, ball.ubx):
            assert nlp.f(x) > ball.cut
    assert better >= 50  # the sample did test the claim


def test_a_narrowed_nlp_writes_its_own_nl(prepared):
    """The .nl cache is keyed by the bounds as well as the start: the narrowed NLP, sharing the
    cache with the whole one, must not be handed the whole one's file."""
    nlp = prepared.nlp_for("poly", prepared.nlp.x0)
    narrowed = nlp.narrowed_to_incumbent()
    whole_folder, _ = nlp.nl_folder()
    narrowed_folder, _ = narrowed.nl_folder()
    assert whole_folder != narrowed_folder
    assert (whole_folder / "problem.nl").read_bytes() != (narrowed_folder / "problem.nl").read_bytes()


def test_the_poly_form_without_orthonormality_rows_is_the_same_problem(prepared):
    """The flag leaves every other row and the objective as they were: only its rows go."""
    from aros_bench.models.lifted import build_poly_model

    plain = build_poly_model(prepared.instance, orthonormal=False).model
    assert not hasattr(plain, "orthonormal")
    full = prepared.poly.model
    kept = {c.name for c in full.component_data_objects(pyo.Constraint, active=True)}
    without = {c.name for c in plain.component_data_objects(pyo.Constraint, active=True)}
    assert without == {name for name in kept if not name.startswith("orthonormal[")}


def test_a_pb_has_no_poly_form(scenes):
    from aros_bench.models.catalog import resolve_instance

    prepared = prepare(resolve_instance(scenes["P1"], "b", 0.1))
    with pytest.raises(UserError, match="Pa only"):
        prepared.nlp_for("poly", prepared.nlp.x0)
