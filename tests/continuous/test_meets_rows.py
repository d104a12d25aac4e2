"""The adaptive loop's own row check raises no numpy warning on infinite bounds (issue 22 item 29:
"aros-bench: warning: invalid value encountered in divide" leaked to the terminal), and a row that is
not a number does not count as holding."""

import types
import warnings

import numpy as np

from aros_bench.continuous.exchange import meets_rows


def nlp_with(g: np.ndarray, lbg, ubg, lbx, ubx) -> types.SimpleNamespace:
    def values(x):
        return g

    return types.SimpleNamespace(
        g=values, lbg=np.array(lbg), ubg=np.array(ubg), lbx=np.array(lbx), ubx=np.array(ubx)
    )


def test_infinite_bounds_are_no_rows_and_raise_no_warning():
    nlp = nlp_with(np.array([1.0, 5.0]), [0.0, -np.inf], [np.inf, 5.0], [-np.inf, 0.0], [np.inf, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert meets_rows(nlp, np.array([3.0, 0.5]))
        assert not meets_rows(nlp, np.array([3.0, 1.1]))  # x2 above its upper bound 1


def test_a_row_that_is_not_a_number_does_not_hold():
    nlp = nlp_with(np.array([np.nan, 0.0]), [0.0, 0.0], [np.inf, np.inf], [-1.0, -1.0], [1.0, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not meets_rows(nlp, np.zeros(2))
