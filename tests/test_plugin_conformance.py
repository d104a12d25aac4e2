"""Conformance checks every registered solver plugin must pass, in the spirit of scikit-learn's
check_estimator: the tests are parametrized over `registry.names()` as collected at import time,
so a plugin gets every check by being registered.

1. available() is a (bool, str) pair with a reason when False (unavailable plugins are skipped
   in every later check);
2. version() is a non-empty string;
3. HS071 at the plugin's defaults: a point we verify ourselves (bounds, rows, f*);
4. solve_one on P1a gives a record with a harness status, the merged options and a version;
5. the solver's output goes to the run's log, nothing to file descriptors 1 and 2;
6. a 0.2 s time limit on P4b (Δ = 0.025) is honoured within 10 s of slack;
7. an unknown option key is refused (a malformed key, for the plugins that accept any key).

Where a plugin does not conform today, its single case is marked xfail with what was measured,
so the marker has to be revisited when the plugin changes.
"""

from __future__ import annotations

import dataclasses
import re
import time

import numpy as np
import pytest
from hs071 import F_STAR, hs071

from aros_bench.errors import UserError
from aros_bench.judge.solve import log_file_name, solve_one
from aros_bench.judge.status import Status, classify
from aros_bench.models.catalog import resolve_instance
from aros_bench.nlp.compiled import compile_model
from aros_bench.nlp.prepared import prepare
from aros_bench.problem.instance import final_posture_instance
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, Limits, Solver
from aros_bench.solvers.registry import solver_options

NAMES = registry.names()  # at import time: a plugin registered later is not collected

# Documented settings that reach f* on HS071 where the defaults stop short (module docstrings).
HS071_OPTIONS = {
    # scipy_solvers: "With the default gtol trust-constr stops on HS071 at f = 17.014034 …;
    # gtol 1e-12, xtol 1e-16, barrier_tol 1e-12 reach f* = 17.0140173."
    "scipy-trust-constr": {"gtol": 1e-12, "xtol": 1e-16, "barrier_tol": 1e-12},
}
# Families whose OptionSpec takes any key (ampl.AnyOptions: `ampl:<exe>` and `couenne`); they
# refuse keys with whitespace or '=' instead.
ANY_KEY_FAMILIES = {"ampl"}

P1A_TIME_LIMIT_S = 3.0  # checks 4 and 5 need a record, not an optimum: keep slow solvers short
TIGHT_LIMIT_S = 0.2
SLACK_S = 10.0

# Measured failures of check 5: the log is created but stays empty, as these solvers print nothing
# at their defaults (nlopt has no output at all; scipy prints only with disp/verbose, which the
# conformance check does not set). They still must not print to fd 1/2 and must create the log.
SILENT = {
    name: f"{name} writes no output at all: the log file is created but stays 0 bytes"
    for name in ("nlopt-slsqp", "nlopt-auglag", "scipy-slsqp", "scipy-trust-constr")
}
# Measured failures of check 6.
IGNORES_TIME_LIMIT = {
    "snopt": pytest.mark.xfail(
        reason="SNOPT 7.4 (drake 1.51.1) does not act on 'Time limit' = 0.2: on P4b Δ=0.025 it "
        "runs on to INFO 1 (about 7 s on the compiled engine, 12–30 s before issue 11)",
        raises=AssertionError,
        strict=False,  # a fast idle machine may finish inside the slack
    ),
    "scip": pytest.mark.xfail(
        reason="SCIP 10.0.2 on P4b Δ=0.025 with limits/time = 0.2: readProblem alone takes ~6 s "
        "outside the limit, optimize() returned after 16 s in one run and in two others grew past "
        "24 GB RSS and was OOM-killed after ~3 min; not run, it would take the test process "
        "(and the shared machine) down",
        run=False,
    ),
}


def marked(marks: dict[str, pytest.MarkDecorator]) -> list:
    return [pytest.param(name, marks=marks[name]) if name in marks else name for name in NAMES]


def plugin_or_skip(name: str) -> Solver:
    solver = registry.get(name)
    ok, why = solver.available()
    if not ok:
        pytest.skip(f"{name} is not available: {why}")
    return solver


@pytest.fixture(scope="module")
def p1a(scenes):
    return prepare(final_posture_instance(scenes["P1"]))


@pytest.fixture(scope="module")
def p4b(scenes):
    return prepare(resolve_instance(scenes["P4"], "b", 0.025))


# 1 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_available_is_a_bool_and_a_reason(name: str) -> None:
    answer = registry.get(name).available()
    assert isinstance(answer, tuple) and len(answer) == 2, answer
    ok, why = answer
    assert isinstance(ok, bool), answer
    assert isinstance(why, str), answer
    if ok:
        assert why == "", f"available but with a reason: {why!r}"
    else:
        assert why.strip(), "unavailable without a reason"


# 2 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_version_is_a_nonempty_string(name: str) -> None:
    version = plugin_or_skip(name).version()
    assert isinstance(version, str), version
    assert version.strip(), repr(version)


# 3 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_hs071_solved_and_verified(name: str, tmp_path) -> None:
    solver = plugin_or_skip(name)
    nlp = compile_model(hs071())
    assert nlp.var_names == ["x[1]", "x[2]", "x[3]", "x[4]"]  # so x[i] below is x_{i+1}
    options = solver.options.merge(name, HS071_OPTIONS.get(name, {}))
    limits = Limits(time_s=60.0, log_path=tmp_path / "hs071.log")
    solver.setup(nlp, options, limits)
    result = solver.solve(nlp, options, limits)

    assert isinstance(result.claim, Claim), result.claim
    assert result.claim in (Claim.CONVERGED, Claim.ACCEPTABLE), (result.claim, result.solver_status)
    assert result.x is not None, result.solver_status
    x = np.asarray(result.x, dtype=float)
    assert x.shape == (nlp.n,) == (4,)
    assert np.all(np.isfinite(x)), x
    assert np.all(x >= 1.0 - 1e-7) and np.all(x <= 5.0 + 1e-7), x
    assert np.prod(x) >= 25.0 - 1e-6, np.prod(x)
    assert abs(np.sum(x**2) - 40.0) <= 1e-6, np.sum(x**2)
    f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    assert abs(f - F_STAR) <= 1e-4 * F_STAR, (f, result.solver_status)


# 4 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_record_has_status_options_and_version(name: str, p1a) -> None:
    solver = plugin_or_skip(name)
    options = solver_options(name, {})
    record = solve_one(p1a, name, options, P1A_TIME_LIMIT_S, "conformance")

    assert record.status in {status.value for status in Status}, record.status
    assert record.status not in (Status.ERROR, Status.NOT_INSTALLED, Status.SKIPPED), (
        record.status,
        record.message,
    )
    assert record.options == solver.options.merge(name, {}) == dict(solver.options.defaults)
    assert record.solver_version is not None


# 5 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_output_goes_to_the_log_only(name: str, p1a, tmp_path, capfd) -> None:
    plugin_or_skip(name)
    options = solver_options(name, {})
    capfd.readouterr()  # whatever came before the solve is not the solver's
    record = solve_one(p1a, name, options, P1A_TIME_LIMIT_S, "conformance", log_dir=tmp_path)
    out, err = capfd.readouterr()

    assert out == "" and err == "", f"printed to the terminal:\nstdout: {out[:500]!r}\nstderr: {err[:500]!r}"
    log = tmp_path / log_file_name(p1a.instance.name, None, name, 0, 0)
    assert log.is_file(), sorted(p.name for p in tmp_path.iterdir())
    size = log.stat().st_size
    if name in SILENT:  # pinned: once it writes something, take it out of SILENT
        assert size == 0, f"{name} now writes {size} bytes to its log: drop it from SILENT"
        pytest.xfail(SILENT[name])
    assert size > 0, f"empty log ({record.status}, {record.solver_status})"


# 6 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", marked(IGNORES_TIME_LIMIT))
def test_time_limit_honoured(name: str, p4b, tmp_path) -> None:
    solver = plugin_or_skip(name)
    options = solver_options(name, {})
    nlp = dataclasses.replace(p4b.nlp, x0=p4b.nlp.x0.copy())  # as solve_one hands it over
    limits = Limits(time_s=TIGHT_LIMIT_S, log_path=tmp_path / "p4b.log")
    solver.setup(nlp, options, limits)  # not solving (harness: build_s), so not timed
    began = time.perf_counter()
    result = solver.solve(nlp, options, limits)
    wall = time.perf_counter() - began

    assert isinstance(result.claim, Claim), result.claim
    if result.claim == Claim.TIME_LIMIT:  # stopped by the limit: the harness must not call it solved
        assert classify(result.claim, True) == Status.TIME_LIMIT
    if re.search(r"time", result.solver_status, re.IGNORECASE):  # the solver says it ran out of time
        assert result.claim not in (Claim.CONVERGED, Claim.ACCEPTABLE), result.solver_status
    assert wall <= TIGHT_LIMIT_S + SLACK_S, (
        f"returned after {wall:.1f} s with a {TIGHT_LIMIT_S} s limit ({result.claim}, {result.solver_status})"
    )


# 7 ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_unknown_option_key_refused(name: str) -> None:
    solver = plugin_or_skip(name)
    if solver.family in ANY_KEY_FAMILIES:  # any key goes to the executable; malformed ones do not
        assert solver.options.merge(name, {"no_such_option_xyz": 1}) == {
            **solver.options.defaults,
            "no_such_option_xyz": 1,
        }
        for bad in ("no such option", "key=value", "tab\tkey", ""):
            with pytest.raises(UserError):
                solver.options.merge(name, {bad: 1})
        return
    with pytest.raises(UserError, match="no_such_option_xyz"):
        registry.get(name).options.merge(name, {"no_such_option_xyz": 1})
