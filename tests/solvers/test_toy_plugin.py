"""Adding a solver touches its own file and nothing else (issue 23 item 4): a toy plugin defined
here, registered and nothing more, gets a row's place in the tables, its packages in a record's
provenance, its options and status map in `list solvers --format markdown`, and passes the
conformance checks the package ships."""

from __future__ import annotations

from collections.abc import Iterator
from importlib.metadata import version
from types import MappingProxyType
from typing import Any

import numpy as np
import pytest
from support.cli import aros

from aros_bench.judge.plugin_bench import HarnessBench
from aros_bench.judge.solve import solve_one
from aros_bench.report import cells
from aros_bench.solvers import registry
from aros_bench.solvers.base import (
    Claim,
    CpuBudget,
    KnownFailure,
    Limits,
    Option,
    OptionSpec,
    Solver,
    SolveResult,
    StatusMap,
    solver_output_to,
)
from aros_bench.solvers.checks import CHECKS, check_plugin, parametrize_with_checks
from aros_bench.solvers.describe import option_table, status_table


class ToySlsqp(Solver):
    """scipy's SLSQP in a few lines, with every fact a row of the tables needs."""

    name = "toy-slsqp"
    family = "toy"
    table_order = 65  # between couenne (60) and uno-filtersqp (70)
    packages = ("pytest",)  # one no built-in plugin declares: the provenance gains it
    options = OptionSpec.declare(
        Option("maxiter", default=500, doc="SLSQP's iteration limit"),
        Option("ftol", default=1e-10, doc="SLSQP's tolerance on f"),
        owner="scipy",
    )
    status_map = StatusMap.table(
        "SLSQP status",
        [(0, Claim.CONVERGED), (9, Claim.ITERATION_LIMIT)],
        notes=["stopped by its CPU budget → time_limit"],
    )

    def available(self) -> tuple[bool, str]:
        return True, ""

    def version(self) -> str | None:
        return version("scipy")

    def solve(self, nlp: Any, options: dict[str, Any], limits: Limits) -> SolveResult:
        from scipy.optimize import Bounds, NonlinearConstraint, minimize

        budget = CpuBudget(limits.time_s)

        def stop(intermediate_result: Any) -> None:
            if budget.spent():
                raise StopIteration

        rows = []
        for mask in (nlp.equality, ~nlp.equality):  # SLSQP wants the equalities apart
            if mask.any():
                rows.append(
                    NonlinearConstraint(
                        lambda x, mask=mask: nlp.g(x)[mask],
                        nlp.lbg[mask],
                        nlp.ubg[mask],
                        jac=lambda x, mask=mask: nlp.jac_dense(x)[mask],
                    )
                )
        with solver_output_to(limits.log_path):
            result = minimize(
                nlp.f,
                np.clip(nlp.x0, nlp.lbx, nlp.ubx),
                jac=nlp.grad,
                method="SLSQP",
                bounds=Bounds(nlp.lbx, nlp.ubx),
                constraints=rows,
                options=dict(options),
                callback=stop,
            )
            print(f"toy-slsqp: {result.status} {result.message}")  # its log
        claim = Claim.TIME_LIMIT if budget.ran_out else self.status_map.claim(int(result.status))
        return SolveResult(np.asarray(result.x, dtype=float), claim, f"{result.status}: {result.message}")


class ClaimsSilence(ToySlsqp):
    """The toy, declaring a known failure it does not have: the checks say to drop it."""

    name = "toy-claims-silence"
    table_order = None  # no place of its own: after the declared rows, alphabetically
    known_failures = MappingProxyType({"log_is_not_empty": KnownFailure("said to write no log", strict=True)})


@pytest.fixture(scope="module")
def toy() -> Iterator[str]:
    registry.register(ToySlsqp.name, ToySlsqp)
    registry.register(ClaimsSilence.name, ClaimsSilence)
    yield ToySlsqp.name
    registry.unregister(ToySlsqp.name)
    registry.unregister(ClaimsSilence.name)


@pytest.fixture(scope="module")
def bench() -> HarnessBench:
    return HarnessBench()


def test_a_registered_plugin_gets_its_row_in_the_tables(toy: str) -> None:
    order = cells.SOLVER_ORDER
    assert order[order.index("couenne") + 1 : order.index("uno-filtersqp")] == (toy,)
    assert cells.solver_order(["uno-filtersqp", "zeta", toy, "couenne"]) == [
        "couenne",
        toy,
        "uno-filtersqp",
        "zeta",
    ]


def test_its_packages_are_in_the_records_provenance(toy: str, bench: HarnessBench) -> None:
    record = solve_one(bench.small, toy, None, 10.0, "toy")
    assert record.status == "optimal", (record.status, record.solver_status, record.message)
    assert record.options == {"maxiter": 500, "ftol": 1e-10}
    packages = record.provenance["packages"]
    assert packages["pytest"] == version("pytest")
    assert list(packages)[-1] == "pytest"  # the harness's and the built-ins' first, as records list them


def test_its_options_and_status_map_are_listed(toy: str) -> None:
    result = aros("list", "solvers", "--format", "markdown")
    assert result.code == 0 and result.err == "", result.err
    section = result.out.split(f"## `{toy}`\n", 1)[1]
    assert "family toy · table order 65 · paper's row — · packages recorded: pytest" in section
    assert "| maxiter | integer | 500 | ≥ 0 | SLSQP's iteration limit |" in section
    assert option_table(ToySlsqp.options) in section and status_table(ToySlsqp.status_map) in section


def test_it_passes_the_shipped_checks(toy: str, bench: HarnessBench) -> None:
    outcomes = check_plugin(toy, bench)
    assert outcomes == {check.name: "passed" for check in CHECKS}
    params = parametrize_with_checks([toy]).mark.args[1]
    assert [(p.id, list(p.marks)) for p in params] == [(f"{toy}-{check.name}", []) for check in CHECKS]


def test_a_known_failure_it_does_not_have_is_reported(toy: str, bench: HarnessBench) -> None:
    log_check = [check for check in CHECKS if check.name == "log_is_not_empty"]
    with pytest.raises(AssertionError, match="log_is_not_empty passes: drop its known failure"):
        check_plugin(ClaimsSilence.name, bench, log_check)
    (param,) = parametrize_with_checks([ClaimsSilence.name], log_check).mark.args[1]
    (mark,) = param.marks
    assert mark.kwargs == {
        "reason": "said to write no log",
        "strict": True,
        "run": True,
        "raises": AssertionError,
    }
