"""nlopt: `nlopt-slsqp` (LD_SLSQP) and `nlopt-auglag` (AUGLAG around a local LD_SLSQP).

Only the declared keys: nlopt's settings are the fixed calls of its API (set_ftol_rel, set_maxeval, …),
not a list to query, so there is no probe; OptionSpec checks them (rules in base.py: numbers,
finite, ≥ 0, maxeval and local_maxeval integers — nlopt's own "≤ 0 = off" is 0 here).

Rows lbg ≤ g ≤ ubg become equality constraints g − b = 0 (lbg == ubg) and inequality constraints
lbg − g ≤ 0, g − ubg ≤ 0 (finite sides), each with tolerance 1e-8, with dense Jacobians. x0 is
clipped into the bounds. The time limit is CPU seconds, and nlopt's own (set_maxtime) is wall time
(measured: a sleeping objective ended MAXTIME_REACHED with no CPU spent), so it is not used: the
objective callback compares this process's CPU time since the solve began (time.process_time,
base.CpuBudget) with the limit and raises nlopt.ForcedStop once it has passed. nlopt reports no
iterations; the evaluations are counted here. nlopt never detects infeasibility.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, CpuBudget, KnownFailure, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .modules import importable, module_version
from .options import Option, OptionSpec

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP


def failures(nlopt: Any) -> tuple[type[BaseException], ...]:
    """What nlopt raises on a negative result code: its SWIG wrapper's own classes
    (nlopt.runtime_error, ..., all under nlopt.exception) are not Python's RuntimeError etc."""
    return (RuntimeError, ValueError, MemoryError, nlopt.exception, nlopt.RoundoffLimited, nlopt.ForcedStop)


ROW_TOL = 1e-8
NAMES = {
    1: "SUCCESS", 2: "STOPVAL_REACHED", 3: "FTOL_REACHED", 4: "XTOL_REACHED", 5: "MAXEVAL_REACHED",
    6: "MAXTIME_REACHED", -1: "FAILURE", -2: "INVALID_ARGS", -3: "OUT_OF_MEMORY", -4: "ROUNDOFF_LIMITED",
    -5: "FORCED_STOP",
}  # fmt: skip
BEST = "with the best point evaluated so far"
STATUS = StatusMap.table(
    "nlopt result",
    [
        (("SUCCESS", "STOPVAL_REACHED", "FTOL_REACHED", "XTOL_REACHED"), Claim.CONVERGED),
        ("MAXEVAL_REACHED", Claim.ITERATION_LIMIT),
        ("MAXTIME_REACHED", Claim.TIME_LIMIT, "nothing here sets it"),
        (("FAILURE", "INVALID_ARGS", "OUT_OF_MEMORY", "ROUNDOFF_LIMITED", "FORCED_STOP"), Claim.FAILED, BEST),
    ],
    notes=[f"stopped at the CPU limit (FORCED_STOP by the objective's check) → time_limit, {BEST}"],
)
OPTIONS = (
    Option("ftol_rel", default=1e-10, doc="relative tolerance on f"),
    Option("maxeval", default=20000, doc="objective evaluations, all subproblems together for AUGLAG"),
    Option("xtol_rel", float, unset="nlopt's own (off)", doc="relative tolerance on x"),
)
LOCAL = (
    Option("local_ftol_rel", float, unset="ftol_rel", doc="the local SLSQP's ftol_rel"),
    Option("local_maxeval", int, unset="nlopt's own (off)", doc="the local SLSQP's maxeval"),
)


class _Problem:
    """The NLP's callbacks in nlopt's form, with g and its Jacobian cached per point, evaluation
    counts and the best point seen (least violation first, then least f)."""

    def __init__(self, nlp: CompiledNLP, budget: CpuBudget):
        self.nlp = nlp
        self.budget = budget
        self.eq = nlp.equality
        self.lower = np.isfinite(nlp.lbg) & ~self.eq
        self.upper = np.isfinite(nlp.ubg) & ~self.eq
        self.counts = {"f": 0, "g": 0, "jac": 0}
        self.best: tuple[float, float, np.ndarray] | None = None  # (violation, f, x)
        self._last: dict[str, tuple[bytes, np.ndarray]] = {}  # the last x and value, per function

    def g(self, x: np.ndarray) -> np.ndarray:
        return self._at("g", x, self.nlp.g)

    def jac(self, x: np.ndarray) -> np.ndarray:
        return self._at("jac", x, self.nlp.jac_dense)

    def _at(self, what: str, x: np.ndarray, compute: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """The function at x, computed once for the x nlopt asks about several times in a row."""
        key = x.tobytes()
        last = self._last.get(what)
        if last is None or last[0] != key:
            self.counts[what] += 1
            last = self._last[what] = key, compute(x)
        return last[1]

    def objective(self, x: np.ndarray, grad: np.ndarray) -> float:
        if self.budget.spent():
            import nlopt

            raise nlopt.ForcedStop  # nlopt's way out of a callback: optimize() raises it
        self.counts["f"] += 1
        value = self.nlp.f(x)
        if grad.size:
            grad[:] = self.nlp.grad(x)
        g = self.g(x) if self.nlp.m else np.zeros(0)
        violation = float(np.max(np.maximum(self.nlp.lbg - g, g - self.nlp.ubg), initial=0.0))
        score = (max(violation, ROW_TOL), value)
        if np.isfinite(value) and (self.best is None or score < self.best[:2]):
            self.best = (*score, x.copy())
        return value

    def rows(self, mask: np.ndarray, sign: float, side: np.ndarray) -> Callable:
        """nlopt mconstraint for sign·(g − side) over the rows in mask."""

        def constraint(result: np.ndarray, x: np.ndarray, grad: np.ndarray) -> None:
            result[:] = sign * (self.g(x)[mask] - side[mask])
            if grad.size:
                grad[:] = sign * self.jac(x)[mask]

        return constraint


class NloptSolver(Solver):
    family = "nlopt"
    packages = ("nlopt",)
    status_map = STATUS

    def __init__(self, name: str, auglag: bool = False):
        self.name = name
        self.auglag = auglag
        self.table_order = 90 if auglag else 80
        self.options = OptionSpec.declare(*OPTIONS, *(LOCAL if auglag else ()), owner="nlopt")
        self.known_failures = {
            "log_is_not_empty": KnownFailure(
                f"{name} writes no output at all: the log file is created but stays 0 bytes", strict=True
            )
        }

    def available(self) -> tuple[bool, str]:
        return importable("nlopt")

    def version(self) -> str | None:
        return module_version("nlopt")

    def _optimizer(self, nlp: CompiledNLP, options: dict[str, Any]) -> Any:
        import nlopt

        opt = nlopt.opt(nlopt.AUGLAG if self.auglag else nlopt.LD_SLSQP, nlp.n)
        opt.set_lower_bounds(nlp.lbx)
        opt.set_upper_bounds(nlp.ubx)
        opt.set_ftol_rel(float(options["ftol_rel"]))
        opt.set_maxeval(int(options["maxeval"]))
        if "xtol_rel" in options:
            opt.set_xtol_rel(float(options["xtol_rel"]))
        if self.auglag:
            local = nlopt.opt(nlopt.LD_SLSQP, nlp.n)
            local.set_ftol_rel(float(options.get("local_ftol_rel", options["ftol_rel"])))
            if "local_maxeval" in options:
                local.set_maxeval(int(options["local_maxeval"]))
            opt.set_local_optimizer(local)
        return opt

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        import nlopt

        problem = _Problem(nlp, CpuBudget(limits.time_s))
        opt = self._optimizer(nlp, options)
        opt.set_min_objective(problem.objective)
        for mask, sign, side, add in (
            (problem.eq, 1.0, nlp.lbg, opt.add_equality_mconstraint),
            (problem.lower, -1.0, nlp.lbg, opt.add_inequality_mconstraint),
            (problem.upper, 1.0, nlp.ubg, opt.add_inequality_mconstraint),
        ):
            if mask.any():
                add(problem.rows(mask, sign, side), np.full(int(mask.sum()), ROW_TOL))
        x0 = np.clip(nlp.x0, nlp.lbx, nlp.ubx)
        message = ""
        with solver_output_to(limits.log_path):
            try:
                x = np.asarray(opt.optimize(x0), dtype=float)
            except failures(nlopt) as e:
                message = f"{type(e).__name__}: {str(e) or opt.get_errmsg() or 'no message'}"
                x = problem.best[2] if problem.best is not None else x0
        code = int(opt.last_optimize_result())
        status = NAMES.get(code, f"code {code}")
        claim = STATUS.claim(status)
        if problem.budget.ran_out:
            claim, message = Claim.TIME_LIMIT, f"stopped at the CPU time limit ({limits.time_s:g} s)"
        elif message:
            claim = Claim.FAILED
        return SolveResult(
            x=x,  # as nlopt returned it: the harness judges the solver's own point
            claim=claim,
            solver_status=status,
            message=message,
            iterations=None,
            evaluations=dict(problem.counts),
        )


def register_all(register: Callable[[str, Callable[[], Solver]], None]) -> None:
    register("nlopt-slsqp", lambda: NloptSolver("nlopt-slsqp"))
    register("nlopt-auglag", lambda: NloptSolver("nlopt-auglag", auglag=True))


__doc__ = module_doc(__doc__, NloptSolver("nlopt-slsqp"), NloptSolver("nlopt-auglag", auglag=True))
