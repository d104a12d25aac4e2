"""The poly form as a solver is handed it (nlp/poly_form.py): the same problem as the trig form at
every lifted point, its rows as data equal to its compiled rows, θ read back unchanged, and the
scene's reference posture lifted into a feasible incumbent."""

import numpy as np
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


def test_the_incumbent_is_the_reference_posture_lifted_and_feasible(prepared):
    nlp = prepared.nlp_for("poly", prepared.nlp.x0)
    reference = prepared.instance.scene.reference.theta_f_rad
    free = reference[[j - 1 for j in prepared.instance.free_joints]]
    assert np.allclose(prepared.free_theta("poly", nlp.incumbent), free, rtol=0, atol=0)
    assert violation(nlp, nlp.incumbent) <= 1e-6
    assert nlp.polynomial is prepared.poly.rows


def test_a_pb_has_no_poly_form(scenes):
    from aros_bench.models.catalog import resolve_instance

    prepared = prepare(resolve_instance(scenes["P1"], "b", 0.1))
    with pytest.raises(UserError, match="Pa only"):
        prepared.nlp_for("poly", prepared.nlp.x0)
