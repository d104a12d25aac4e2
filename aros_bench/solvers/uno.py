"""Uno through unopy with the `filtersqp` preset: plugin `uno-filtersqp`.

Uno gets the NLP's numeric callbacks: COO Jacobian, lower-triangle Hessian of L = σf + λᵀg
(Uno's MULTIPLIER_POSITIVE convention).

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then handed to a fresh UnoSolver with the preset (`probe`): unopy's set_option raises KeyError for
a key Uno does not have ("… does not exist") and TypeError for a value of another type ("… is not
of type int"); an integer for a real option is retried as a float (`set_option`, in the solve
too). There is no probe solve: set_option does not judge values (max_iterations = −5 fails only in
optimize(), a bad strategy name ends EVALUATION_ERROR, and hessian_model = "bogus" made optimize()
segfault on a one-variable problem, which must not happen in the parent), so an undeclared
option's value is Uno's to judge in the worker; the declared ones have OptionSpec's ranges.

The time limit is CPU seconds. Uno's own time_limit is wall time (uno/tools/Timer.cpp reads
std::chrono::steady_clock since "Improved timer", #847; measured with unopy 0.4.16: a sleeping
objective ended TIME_LIMIT after 0.6 s of wall time and 0.01 s of CPU), so it is not handed over:
Uno's termination callback, called once per iteration, ends the solve (USER_TERMINATION, with the
current iterate) once this process's CPU time since the solve began (time.process_time,
base.CpuBudget) has passed the limit. The solver status is optimization_status/solution_status.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, CpuBudget, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .modules import importable
from .options import Option, OptionSpec

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

PRESET = "Uno's own (preset filtersqp)"
OPTIONS = (
    Option("max_iterations", int, unset=PRESET, doc="Uno's iteration limit"),
    Option("primal_tolerance", float, unset=PRESET, doc="Uno's tolerance on feasibility"),
    Option("dual_tolerance", float, unset=PRESET, doc="Uno's tolerance on stationarity"),
    Option(
        "time_limit",
        float,
        unset="the run's time limit",
        doc="CPU seconds, checked by the plugin (see above); the smaller one wins",
    ),
)
STATUS = StatusMap.table(
    "optimization_status/solution_status",
    [
        (("*/INFEASIBLE_STATIONARY_POINT", "*/INFEASIBLE_SMALL_STEP"), Claim.INFEASIBLE),
        ("SUCCESS/FEASIBLE_KKT_POINT", Claim.CONVERGED),
        (
            ("SUCCESS/FEASIBLE_FJ_POINT", "SUCCESS/FEASIBLE_SMALL_STEP"),
            Claim.ACCEPTABLE,
            "FJ: a Fritz John point, not KKT",
        ),
        ("ITERATION_LIMIT/*", Claim.ITERATION_LIMIT),
        ("TIME_LIMIT/*", Claim.TIME_LIMIT),
    ],
    notes=["USER_TERMINATION by the plugin's CPU check → time_limit"],
)


def claim_of(optimization: str, solution: str) -> Claim:
    return STATUS.claim(f"{optimization}/{solution}")


def set_option(solver: Any, key: str, value: Any) -> None:
    """UnoSolver.set_option, with an integer for a real option retried as a float (unopy picks the
    option's type by the Python type and refuses 1 for a tolerance)."""
    try:
        solver.set_option(key, value)
    except TypeError as error:
        if not isinstance(value, int) or isinstance(value, bool):
            raise
        try:
            solver.set_option(key, float(value))
        except TypeError:
            raise error from None


class Uno(Solver):
    family = "uno"
    table_order = 70
    paper_row = "filterSQP (inside FilMINT and MINLP)"
    packages = ("unopy",)
    status_map = STATUS

    def __init__(self, name: str = "uno-filtersqp", preset: str = "filtersqp"):
        self.name = name
        self.preset = preset
        self.options = OptionSpec.declare(
            *OPTIONS,
            probe=self.probe,
            others='any option Uno has, e.g. globalization_mechanism = "LS"',
            owner="Uno",
        )

    def probe(self, key: str, value: Any) -> str | None:
        """Uno's own verdict on one option's key and type (OptionSpec rule 6); see the docstring."""
        import unopy  # ImportError: not installed, so nothing to ask

        solver = unopy.UnoSolver()
        with solver_output_to(None):
            solver.set_preset(self.preset)
            try:
                set_option(solver, key, value)
            except KeyError:
                return f"unknown option: Uno has no option {key!r}"
            except (TypeError, ValueError, IndexError, RuntimeError) as error:
                return f"refused by Uno: {error}"
        return None

    def available(self) -> tuple[bool, str]:
        return importable("unopy")

    def version(self) -> str | None:
        from importlib.metadata import version

        import unopy

        return f"{unopy.current_uno_version()} (unopy {version('unopy')})"

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        import unopy

        model = unopy.Model(
            unopy.PROBLEM_NONLINEAR, nlp.n, nlp.lbx.tolist(), nlp.ubx.tolist(), unopy.ZERO_BASED_INDEXING
        )

        def objective(x: np.ndarray) -> float:
            return nlp.f(x)

        def gradient(x: np.ndarray, out: np.ndarray) -> None:
            out[:] = nlp.grad(x)

        model.set_objective(unopy.MINIMIZE, objective, gradient)
        if nlp.m:
            jac_rows, jac_cols = nlp.jac_structure

            def constraints(x: np.ndarray, out: np.ndarray) -> None:
                out[:] = nlp.g(x)

            def jacobian(x: np.ndarray, out: np.ndarray) -> None:
                out[:] = nlp.jac_values(x)

            model.set_constraints(
                nlp.m,
                constraints,
                nlp.lbg.tolist(),
                nlp.ubg.tolist(),
                len(jac_rows),
                jac_rows.tolist(),
                jac_cols.tolist(),
                jacobian,
            )
        hess_rows, hess_cols = nlp.hess_structure

        def hessian(x: np.ndarray, sigma: float, y: np.ndarray, out: np.ndarray) -> None:
            out[:] = nlp.hess_values(x, sigma, y)

        model.set_lagrangian_hessian(
            len(hess_rows), unopy.LOWER_TRIANGLE, hess_rows.tolist(), hess_cols.tolist(), hessian
        )
        model.set_lagrangian_sign_convention(unopy.MULTIPLIER_POSITIVE)
        model.set_initial_primal_iterate(nlp.x0.tolist())

        solver = unopy.UnoSolver()
        solver.set_preset(self.preset)
        for key, value in options.items():
            if key != "time_limit":  # Uno's is wall time: the budget below is CPU
                set_option(solver, key, value)
        budget = CpuBudget(min(options.get("time_limit", np.inf), limits.time_s))
        solver.set_termination_callback(lambda *iterate: budget.spent())
        with solver_output_to(limits.log_path):
            solver.set_logger_stream(sys.stdout)
            result = solver.optimize(model)
        optimization, solution = result.optimization_status.name, result.solution_status.name
        claim = claim_of(optimization, solution)
        if budget.ran_out and optimization == "USER_TERMINATION":
            claim = Claim.TIME_LIMIT
        return SolveResult(
            x=np.asarray(result.primal_solution, dtype=float).ravel(),
            claim=claim,
            solver_status=f"{optimization}/{solution}",
            iterations=int(result.number_iterations),
            evaluations={
                "f": int(result.number_objective_evaluations),
                "g": int(result.number_constraint_evaluations),
                "grad": int(result.number_objective_gradient_evaluations),
                "jac": int(result.number_jacobian_evaluations),
                "hess": int(result.number_hessian_evaluations),
            },
        )


def register_all(register: Any) -> None:
    register("uno-filtersqp", lambda: Uno("uno-filtersqp", "filtersqp"))


__doc__ = module_doc(__doc__, Uno())
