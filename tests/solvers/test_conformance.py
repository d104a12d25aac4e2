"""Every registered solver plugin passes the conformance checks the package ships
(aros_bench/solvers/checks.py), in the spirit of scikit-learn's check_estimator: the checks are
parametrized over `registry.names()` as collected at import time, so a plugin gets every check by
being registered. Where a plugin does not conform today, it says so itself (Solver.known_failures,
with what was measured), and the check is marked xfail from there.
"""

from __future__ import annotations

import pytest

from aros_bench.judge.plugin_bench import HarnessBench
from aros_bench.solvers import registry
from aros_bench.solvers.checks import CHECKS, Check, parametrize_with_checks

NAMES = registry.names()  # at import time: a plugin registered later is not collected


@pytest.fixture(scope="module")
def bench() -> HarnessBench:
    return HarnessBench()


@parametrize_with_checks(NAMES)
def test_plugin_conforms(plugin: str, check: Check, bench: HarnessBench) -> None:
    check(plugin, bench)


def test_every_check_runs_on_every_plugin() -> None:
    """The parametrization is the full product, with ids a reader can pick: ipopt-hs071_solved_…"""
    params = parametrize_with_checks(NAMES).mark.args[1]
    ids = [param.id for param in params]
    assert ids == [f"{name}-{check.name}" for name in NAMES for check in CHECKS]
    assert len(CHECKS) == 11 and len(set(ids)) == len(ids)
