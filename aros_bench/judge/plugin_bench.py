"""The harness's half of the plugin conformance checks (solvers/checks.py): the real problems and
the judged solve those checks need, which a solver plugin may not import (models, the judge).

It lives in the judge because that is the lowest room that sees them all: P1a and P4b come from
models/ and nlp/, a solve is judged and recorded by solve.py, a status is status.py's. A plugin's
author runs every check with it:

    from aros_bench.judge.plugin_bench import HarnessBench
    from aros_bench.solvers.checks import check_plugin

    check_plugin("my-solver", HarnessBench())
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..models.catalog import resolve_instance, resolve_scene
from ..nlp.prepared import Prepared, prepare
from ..problem.instance import final_posture_instance
from ..solvers.base import Claim
from ..solvers.bench import Bench, Ran
from .solve import log_file_name, solve_one
from .status import Status, classify

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP


class HarnessBench(Bench):
    """P1a (Pa of scene P1) solved, judged and recorded by solve_one; P4b at Δ = 0.025 as the problem
    too large for a 0.2 s limit (P1a in the poly form, for global solvers); the statuses of
    judge/status.py. Each is built once, when first used."""

    statuses = frozenset(Status)
    not_run = frozenset({Status.ERROR, Status.NOT_INSTALLED, Status.SKIPPED})
    time_limit_status = Status.TIME_LIMIT

    @functools.cached_property
    def small(self) -> Prepared:
        return prepare(final_posture_instance(resolve_scene("P1a", None, None)[0]))

    @functools.cached_property
    def big(self) -> Prepared:
        return prepare(resolve_instance(resolve_scene("P4a", None, None)[0], "b", 0.025))

    def warm(self) -> None:
        self.small  # noqa: B018 - built before a check watches the terminal

    def large(self, form: str = "trig") -> CompiledNLP:
        """P4b at Δ = 0.025; in the poly form (Pa only) P1a, which takes a global solver a minute."""
        if form == "poly":
            return self.small.nlp_for(form, self.small.nlp.x0)
        return self.big.nlp

    def solve(self, name: str, options: dict[str, Any], time_limit_s: float, log_dir: Path | None) -> Ran:
        record = solve_one(self.small, name, options, time_limit_s, "conformance", log_dir=log_dir)
        log = None
        if log_dir is not None:
            log = log_dir / log_file_name(self.small.instance.name, None, name, 0, 0)
        version = record.solver_version
        return Ran(record.status, record.message, record.solver_status, record.options, version, log)

    def judge(self, claim: Claim, feasible: bool) -> str:
        return classify(claim, feasible)
