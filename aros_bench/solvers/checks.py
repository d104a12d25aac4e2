"""The conformance checks every solver plugin must pass, shipped so that a plugin's author can run
them on a plugin of their own (in the spirit of scikit-learn's `check_estimator`). In a test module:

    import pytest
    from aros_bench.judge.plugin_bench import HarnessBench
    from aros_bench.solvers.checks import parametrize_with_checks

    @pytest.fixture(scope="module")
    def bench():
        return HarnessBench()

    @parametrize_with_checks(["my-solver"])  # registered names (entry point, or registry.register)
    def test_my_solver(plugin, check, bench):
        check(plugin, bench)

or, without pytest, `check_plugin("my-solver", HarnessBench())`. The checks, by name:

1. available_is_a_bool_and_a_reason: (True, "") or (False, why);
2. version_is_a_nonempty_string;
3. facts_are_declared: name, family, table order, paper row, packages, and known failures and check
   options that name checks;
4. options_are_declared_once: each option with its kind and what it does, the defaults of their kind;
5. status_map_is_data: rows of claims, no row hidden by an earlier one;
6. hs071_solved_and_verified: HS071 at the plugin's defaults gives a point we verify ourselves
   (skipped for a plugin of the poly form: HS071 has no such form);
7. record_has_status_options_and_version: the harness's solve of a real problem (P1a) gives a record
   with a harness status, the merged options and a version;
8. output_goes_to_the_log_only: nothing reaches file descriptors 1 and 2, and the log file is made;
9. log_is_not_empty: the solver's output is in the log;
10. time_limit_honoured: a 0.2 s limit on a large problem (P4b, Δ = 0.025; for a plugin of the poly
   form, P1a in it) within 10 s of slack;
11. unknown_option_key_refused (a malformed key, for a plugin that takes any key).

The checks from 7 on need the harness (a real problem, a judged solve, the statuses), which a
solver plugin may not import: a `Bench` supplies them. bench.Bench has HS071 alone, and the checks
it cannot serve skip; judge/plugin_bench.HarnessBench serves them all. A plugin's known failures
(Solver.known_failures: check name → KnownFailure) become xfail marks, and its check_options give
a check the options it runs with (documented settings, e.g. for HS071).
"""

from __future__ import annotations

import dataclasses
import re
import tempfile
import time
import unittest
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import UserError
from . import registry
from .base import Claim, KnownFailure, Limits, Solver, StatusMap
from .bench import HS071_F_STAR, Bench, Ran, terminal_output
from .describe import option_table
from .options import OptionSpec

if TYPE_CHECKING:
    import pytest


SMALL_TIME_LIMIT_S = 3.0  # checks 7–9 need a record, not an optimum: keep slow solvers short
TIGHT_LIMIT_S = 0.2
SLACK_S = 10.0
KINDS = (bool, int, float, str)
DISTRIBUTION = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


@dataclass(frozen=True)
class Check:
    """One conformance check: `check(plugin_name, bench)` passes, fails by an assertion, or skips."""

    name: str
    run: Callable[[str, Bench], None]

    def __call__(self, plugin: str, bench: Bench | None = None) -> None:
        self.run(plugin, Bench() if bench is None else bench)

    def __repr__(self) -> str:
        return self.name


def usable(name: str) -> Solver:
    """The plugin for `name`, skipping the check when it cannot run here."""
    solver = registry.get(name)
    ok, why = solver.available()
    if not ok:
        raise unittest.SkipTest(f"{name} is not available: {why}")
    return solver


# 1–5: what a plugin is and declares -------------------------------------------------------------
def available_is_a_bool_and_a_reason(name: str, bench: Bench) -> None:
    answer = registry.get(name).available()
    assert isinstance(answer, tuple) and len(answer) == 2, answer
    ok, why = answer
    assert isinstance(ok, bool), answer
    assert isinstance(why, str), answer
    if ok:
        assert why == "", f"available but with a reason: {why!r}"
    else:
        assert why.strip(), "unavailable without a reason"


def version_is_a_nonempty_string(name: str, bench: Bench) -> None:
    version = usable(name).version()
    assert isinstance(version, str), version
    assert version.strip(), repr(version)


def facts_are_declared(name: str, bench: Bench) -> None:
    plugin = registry.get(name)
    assert plugin.name == name, f"registered as {name!r}, named {plugin.name!r}"
    assert isinstance(plugin.family, str) and plugin.family.strip(), plugin.family
    order = plugin.table_order
    assert order is None or (isinstance(order, int) and not isinstance(order, bool)), order
    assert isinstance(plugin.paper_row, str) and plugin.paper_row.strip(), plugin.paper_row
    assert isinstance(plugin.packages, tuple), plugin.packages
    assert all(isinstance(p, str) and DISTRIBUTION.match(p) for p in plugin.packages), plugin.packages
    assert len(set(plugin.packages)) == len(plugin.packages), plugin.packages
    names = {check.name for check in CHECKS}
    for key, failure in plugin.known_failures.items():
        assert key in names, f"known failure of no check: {key!r}"
        assert isinstance(failure, KnownFailure) and failure.reason.strip(), failure
    for key, options in plugin.check_options.items():
        assert key in names, f"options for no check: {key!r}"
        assert isinstance(options, Mapping), options


def options_are_declared_once(name: str, bench: Bench) -> None:
    spec = registry.get(name).options
    assert isinstance(spec, OptionSpec), type(spec)
    rows = spec.rows()
    keys = [option.key for option in rows]
    assert len(set(keys)) == len(keys), keys
    for option in rows:
        assert option.kind in KINDS, f"{option.key}: kind {option.kind}"
        assert (option.doc or option.native).strip(), f"{option.key}: nothing says what it does"
        if option.default is not None:
            assert type(option.default) is option.kind, (option.key, option.default)
    assert spec.defaults == {o.key: o.default for o in rows if o.default is not None}, spec.defaults
    assert set(keys) == spec.declared(), (keys, spec.declared())
    assert not set(spec.refused) & set(keys), f"declared and refused: {set(spec.refused) & set(keys)}"
    assert spec.merge(name, {}) == spec.defaults
    table = option_table(spec)
    for key in [*keys, *spec.refused]:
        assert f"| {key} |" in table, f"{key} is not in the rendered option table"


def status_map_is_data(name: str, bench: Bench) -> None:
    status_map = registry.get(name).status_map
    assert isinstance(status_map, StatusMap), f"{name} declares no status map (Solver.status_map)"
    assert status_map.of.strip() and status_map.rows, status_map
    assert isinstance(status_map.otherwise, Claim), status_map.otherwise
    for row in status_map.rows:
        assert isinstance(row.claim, Claim) and row.statuses, row
        for status in row.statuses:
            assert isinstance(status, str | int | range) and not isinstance(status, bool), status
            sample = status.start if isinstance(status, range) else status
            sample = sample.replace("*", "x") if isinstance(sample, str) else sample
            assert status_map.claim(sample) == row.claim, f"{status!r} is taken by an earlier row"


# 6: HS071 ---------------------------------------------------------------------------------------
def hs071_solved_and_verified(name: str, bench: Bench) -> None:
    solver = usable(name)
    if solver.form != "trig":
        raise unittest.SkipTest(f"{name} takes the {solver.form} form, which HS071 does not have")
    nlp = bench.hs071()
    assert nlp.var_names == ["x[1]", "x[2]", "x[3]", "x[4]"]  # so x[i] below is x_{i+1}
    settings = dict(solver.check_options.get("hs071_solved_and_verified", {}))
    options = solver.options.merge(name, settings)
    limits = Limits(time_s=60.0, log_path=Path(bench.scratch.name) / f"hs071-{name}.log")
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
    assert abs(f - HS071_F_STAR) <= 1e-4 * HS071_F_STAR, (f, result.solver_status)


# 7–9: through the harness -----------------------------------------------------------------------
def record_has_status_options_and_version(name: str, bench: Bench) -> None:
    solver = usable(name)
    ran = bench.solve(name, registry.solver_options(name, {}), SMALL_TIME_LIMIT_S, None)  # no log folder

    assert ran.status in bench.statuses, ran.status
    assert ran.status not in bench.not_run, (ran.status, ran.message)
    assert ran.options == solver.options.merge(name, {}) == dict(solver.options.defaults)
    assert ran.solver_version is not None


def logged_solve(name: str, bench: Bench) -> tuple[Ran, str, str]:
    """The plugin's solve with a log folder, and what reached the terminal meanwhile (once a bench:
    checks 8 and 9 read the same solve)."""
    if name not in bench.logged:
        options = registry.solver_options(name, {})
        bench.warm()  # whatever came before the solve is not the solver's
        folder = Path(tempfile.mkdtemp(prefix=f"{name}-", dir=bench.scratch.name))
        with terminal_output() as printed:
            ran = bench.solve(name, options, SMALL_TIME_LIMIT_S, folder)
        out, err = printed
        bench.logged[name] = (ran, out, err)
    return bench.logged[name]


def output_goes_to_the_log_only(name: str, bench: Bench) -> None:
    usable(name)
    ran, out, err = logged_solve(name, bench)

    assert out == "" and err == "", f"printed to the terminal:\nstdout: {out[:500]!r}\nstderr: {err[:500]!r}"
    assert ran.log is not None, "the harness named no log file"
    assert ran.log.is_file(), sorted(p.name for p in ran.log.parent.iterdir())


def log_is_not_empty(name: str, bench: Bench) -> None:
    usable(name)
    ran, _, _ = logged_solve(name, bench)
    assert ran.log is not None and ran.log.is_file(), ran
    assert ran.log.stat().st_size > 0, f"empty log ({ran.status}, {ran.solver_status})"


# 10–11 ------------------------------------------------------------------------------------------
def time_limit_honoured(name: str, bench: Bench) -> None:
    solver = usable(name)
    options = registry.solver_options(name, {})
    large = bench.large(solver.form)
    nlp = dataclasses.replace(large, x0=large.x0.copy())  # as the harness hands it over
    limits = Limits(time_s=TIGHT_LIMIT_S, log_path=Path(bench.scratch.name) / f"large-{name}.log")
    solver.setup(nlp, options, limits)  # not solving (the harness books it in build_s): not timed
    began = time.perf_counter()
    result = solver.solve(nlp, options, limits)
    wall = time.perf_counter() - began

    assert isinstance(result.claim, Claim), result.claim
    if result.claim == Claim.TIME_LIMIT:  # stopped by the limit: the harness must not call it solved
        assert bench.judge(result.claim, True) == bench.time_limit_status
    if re.search(r"time", result.solver_status, re.IGNORECASE):  # the solver says it ran out of time
        assert result.claim not in (Claim.CONVERGED, Claim.ACCEPTABLE), result.solver_status
    assert wall <= TIGHT_LIMIT_S + SLACK_S, (
        f"returned after {wall:.1f} s with a {TIGHT_LIMIT_S} s limit ({result.claim}, {result.solver_status})"
    )


def unknown_option_key_refused(name: str, bench: Bench) -> None:
    solver = usable(name)
    spec = solver.options
    if spec.any_key:  # any key goes to the solver (ampl.AnyOptions); malformed ones do not
        assert spec.merge(name, {"no_such_option_xyz": 1}) == {**spec.defaults, "no_such_option_xyz": 1}
        for bad in ("no such option", "key=value", "tab\tkey", ""):
            try:
                spec.merge(name, {bad: 1})
            except UserError:
                continue
            raise AssertionError(f"{name} took the malformed key {bad!r}")
        return
    try:
        registry.get(name).options.merge(name, {"no_such_option_xyz": 1})
    except UserError as error:
        assert "no_such_option_xyz" in str(error), str(error)
        return
    raise AssertionError(f"{name} took the unknown option no_such_option_xyz")


CHECKS = tuple(
    Check(function.__name__, function)
    for function in (
        available_is_a_bool_and_a_reason,
        version_is_a_nonempty_string,
        facts_are_declared,
        options_are_declared_once,
        status_map_is_data,
        hs071_solved_and_verified,
        record_has_status_options_and_version,
        output_goes_to_the_log_only,
        log_is_not_empty,
        time_limit_honoured,
        unknown_option_key_refused,
    )
)


def plugin_checks(
    plugins: Iterable[str], checks: Sequence[Check] = CHECKS
) -> Iterator[tuple[str, Check, KnownFailure | None]]:
    """(plugin name, check, the plugin's known failure of it or None) for every pair."""
    for name in plugins:
        known = registry.get(name).known_failures
        for check in checks:
            yield name, check, known.get(check.name)


def parametrize_with_checks(plugins: Iterable[str], checks: Sequence[Check] = CHECKS) -> pytest.MarkDecorator:
    """pytest.mark.parametrize over ("plugin", "check") for every plugin and check, with ids
    "<plugin>-<check>" and each known failure as its xfail mark (a failure must be an assertion)."""
    import pytest

    params = []
    for name, check, known in plugin_checks(plugins, checks):
        marks = []
        if known is not None:
            marks.append(
                pytest.mark.xfail(
                    reason=known.reason, strict=known.strict, run=known.run, raises=AssertionError
                )
            )
        params.append(pytest.param(name, check, id=f"{name}-{check.name}", marks=marks))
    return pytest.mark.parametrize(("plugin", "check"), params)


def check_plugin(name: str, bench: Bench | None = None, checks: Sequence[Check] = CHECKS) -> dict[str, str]:
    """Every check on one plugin without pytest: check → "passed", "skipped: …", "known failure: …"
    or "not run: …"; an AssertionError names every check that failed unexpectedly (or passed
    against a strict known failure)."""
    bench = Bench() if bench is None else bench
    outcomes: dict[str, str] = {}
    wrong = []
    for plugin, check, known in plugin_checks([name], checks):
        if known is not None and not known.run:
            outcomes[check.name] = f"not run: {known.reason}"
            continue
        try:
            check(plugin, bench)
        except unittest.SkipTest as why:
            outcomes[check.name] = f"skipped: {why}"
        except AssertionError as error:
            outcomes[check.name] = f"known failure: {known.reason}" if known else f"failed: {error}"
            if known is None:
                wrong.append(f"{check.name}: {error}")
        else:
            outcomes[check.name] = "passed"
            if known is not None and known.strict:
                wrong.append(f"{check.name} passes: drop its known failure ({known.reason})")
    if wrong:
        raise AssertionError(f"{name} does not conform: " + "; ".join(wrong))
    return outcomes
