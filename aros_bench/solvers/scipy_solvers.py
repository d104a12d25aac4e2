"""scipy.optimize.minimize: `scipy-slsqp` (SLSQP) and `scipy-trust-constr` (trust-constr with
exact sparse Jacobian and Hessians).

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then shown to scipy (`probe`): min (x − 1)² with one bound and one NonlinearConstraint is solved
with the option (output to os.devnull, stopped after PROBE_TIME_S): an unknown key makes SLSQP warn
OptimizeWarning "Unknown solver options" and trust-constr raise TypeError "unexpected keyword
argument"; any other exception refuses the value with scipy's words. The type of an undeclared
option is scipy's to judge (it converts where it can: SLSQP runs with maxiter = 2.5, so the
declared maxiter is checked to be an integer here).

Rows go in as NonlinearConstraint(g, lbg, ubg) (for SLSQP one for the equality rows, one for the
rest), bounds as Bounds(lbx, ubx). scipy has no time limit: a callback, called once per iteration,
raises StopIteration once this process's CPU time (time.process_time, base.CpuBudget) since the
solve began passes limits.time_s, CPU seconds (SLSQP then reports status 99; measured: with a
sleeping objective both methods converge, whatever the wall time). Evaluations: f, grad, hess as
scipy counts them, g and jac counted here. With the default gtol trust-constr stops on HS071 at
f = 17.014034 (barrier parameter still 6e-6); gtol 1e-12, xtol 1e-16, barrier_tol 1e-12 reach
f* = 17.0140173 (HS071_SETTINGS: the conformance check runs with them).
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, CpuBudget, KnownFailure, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .modules import importable, module_version
from .options import Option, OptionSpec

if TYPE_CHECKING:  # scipy loads when a solve or a probe needs it, not to read this plugin's facts
    from scipy import sparse
    from scipy.optimize import OptimizeResult

    from ..nlp.compiled import CompiledNLP

SET_HERE = {
    "callback": "set by the plugin (its time limit)",
    "workers": "not used: the plugin gives exact derivatives (and workers would start processes)",
}
PROBE_TIME_S = 1.0


def probe(method: str, key: str, value: Any) -> str | None:
    """scipy's own verdict on one option of `method` (OptionSpec rule 6): a tiny solve."""
    from scipy import sparse
    from scipy.optimize import Bounds, NonlinearConstraint, OptimizeWarning, minimize

    unknown = f"unknown option: scipy's {method} has no option {key!r}"
    trust = method == "trust-constr"
    one = sparse.csc_matrix(np.eye(1)) if trust else np.eye(1)
    row = NonlinearConstraint(lambda x: x, -5.0, 5.0, jac=lambda x: one)
    extra: dict[str, Any] = {"hess": lambda x: 2.0 * one} if trust else {}
    start = time.monotonic()  # wall time: a probe in the parent must end promptly; it is no verdict

    def stop(intermediate_result: OptimizeResult) -> None:
        if time.monotonic() - start > PROBE_TIME_S:
            raise StopIteration

    with warnings.catch_warnings(record=True) as caught, solver_output_to(None):
        warnings.simplefilter("always")
        try:
            minimize(
                lambda x: float((x[0] - 1.0) ** 2),
                np.zeros(1),
                jac=lambda x: np.array([2.0 * (x[0] - 1.0)]),
                method=method,
                bounds=Bounds([-10.0], [10.0]),
                constraints=[row],
                options={key: value},
                callback=stop,
                **extra,
            )
        except Exception as error:
            if isinstance(error, TypeError) and "unexpected keyword argument" in str(error):
                return unknown
            return f"refused by scipy: {type(error).__name__}: {error}"
    said = (str(w.message) for w in caught if issubclass(w.category, OptimizeWarning))
    return unknown if any("Unknown solver options" in text for text in said) else None


def spec(method: str, *options: Option) -> OptionSpec:
    return OptionSpec.declare(
        *options,
        probe=functools.partial(probe, method),
        refused=SET_HERE,
        others="any option minimize takes for the method (show_options), e.g. disp",
        owner="scipy",
    )


ITERATIONS = Option("maxiter", default=3000, doc="scipy's iteration limit")
TIMED = "stopped by the plugin's time callback → time_limit"
METHODS = {  # plugin → (scipy's method, options, status map)
    "scipy-slsqp": (
        "SLSQP",
        spec("SLSQP", Option("ftol", default=1e-10, doc="SLSQP's tolerance on f"), ITERATIONS),
        StatusMap.table(
            "SLSQP status",
            [(0, Claim.CONVERGED), (9, Claim.ITERATION_LIMIT, "iteration limit")],
            notes=[TIMED, "4 (inequality constraints incompatible) is failed: scipy proves no infeasibility"],
        ),
    ),
    "scipy-trust-constr": (
        "trust-constr",
        spec(
            "trust-constr",
            Option("gtol", default=1e-8, doc="stops early on HS071 at 17.014034 (see above)"),
            ITERATIONS,
            Option("xtol", float, doc="trust-constr's tolerance on the step"),
            Option("barrier_tol", float, doc="trust-constr's tolerance on the barrier parameter"),
            Option("initial_tr_radius", float, doc="trust-constr's first trust radius"),
        ),
        StatusMap.table(
            "trust-constr status",
            [
                (1, Claim.CONVERGED, "gtol"),
                (2, Claim.ACCEPTABLE, "xtol: the trust region collapsed, no KKT test passed"),
                (0, Claim.ITERATION_LIMIT),
                (3, Claim.TIME_LIMIT, "the time callback"),
            ],
            notes=[TIMED, "4 (constraint violation exceeds gtol) is failed"],
        ),
    ),
}
HS071_SETTINGS = {"gtol": 1e-12, "xtol": 1e-16, "barrier_tol": 1e-12}  # reach f* (see above)


def symmetric(lower: sparse.spmatrix) -> sparse.csr_matrix:
    """The full symmetric matrix from its lower triangle."""
    from scipy import sparse

    return sparse.csr_matrix(lower + lower.T - sparse.diags(lower.diagonal()))


class _Counted:
    """g and its Jacobian, cached at the last point (SLSQP asks for the equality and inequality
    parts separately) and counted."""

    def __init__(self, nlp: CompiledNLP, dense: bool):
        self.nlp = nlp
        self.jacobian = nlp.jac_dense if dense else nlp.jac  # SLSQP takes arrays, trust-constr sparse
        self.counts = {"g": 0, "jac": 0}
        self._last: dict[str, tuple[bytes, Any]] = {}

    def _cached(self, key: str, x: np.ndarray, evaluate: Callable[[np.ndarray], Any]) -> Any:
        point = np.asarray(x, dtype=float).tobytes()
        if key not in self._last or self._last[key][0] != point:
            self.counts[key] += 1
            self._last[key] = point, evaluate(x)
        return self._last[key][1]

    def g(self, x: np.ndarray) -> np.ndarray:
        return self._cached("g", x, self.nlp.g)

    def jac(self, x: np.ndarray) -> sparse.csc_matrix | np.ndarray:
        return self._cached("jac", x, self.jacobian)


class ScipySolver(Solver):
    family = "scipy"
    packages = ("scipy",)

    def __init__(self, name: str):
        self.name = name
        self.method, self.options, self.status_map = METHODS[name]
        self.table_order = 100 + 10 * list(METHODS).index(name)
        self.known_failures = {
            "log_is_not_empty": KnownFailure(
                f"{name} writes no output at all: the log file is created but stays 0 bytes (scipy "
                "prints only with disp or verbose, which the checks do not set)",
                strict=True,
            )
        }
        if self.method == "trust-constr":
            self.check_options = {"hs071_solved_and_verified": HS071_SETTINGS}

    def available(self) -> tuple[bool, str]:
        return importable("scipy.optimize")

    def version(self) -> str | None:
        return module_version("scipy")

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        from scipy.optimize import Bounds, NonlinearConstraint, minimize

        trust = self.method == "trust-constr"
        rows = _Counted(nlp, dense=not trust)
        constraints = []
        if trust and nlp.m:
            constraints.append(
                NonlinearConstraint(
                    rows.g, nlp.lbg, nlp.ubg, jac=rows.jac, hess=lambda x, v: symmetric(nlp.hess(x, 0.0, v))
                )
            )
        elif nlp.m:  # SLSQP wants equality and inequality rows apart
            for mask in (nlp.equality, ~nlp.equality):
                if mask.any():
                    constraints.append(
                        NonlinearConstraint(
                            lambda x, mask=mask: rows.g(x)[mask],
                            nlp.lbg[mask],
                            nlp.ubg[mask],
                            jac=lambda x, mask=mask: rows.jac(x)[mask],
                        )
                    )
        extra: dict[str, Any] = {}
        if trust:
            zeros = np.zeros(nlp.m)
            extra["hess"] = lambda x: symmetric(nlp.hess(x, 1.0, zeros))

        budget = CpuBudget(limits.time_s)

        def stop_at_time_limit(intermediate_result: OptimizeResult) -> None:
            if budget.spent():
                raise StopIteration

        with solver_output_to(limits.log_path):
            result = minimize(
                nlp.f,
                np.clip(nlp.x0, nlp.lbx, nlp.ubx),
                jac=nlp.grad,
                method=self.method,
                bounds=Bounds(nlp.lbx, nlp.ubx),
                constraints=constraints,
                options=dict(options),
                callback=stop_at_time_limit,
                **extra,
            )
        status = int(result.status)
        claim = METHODS[self.name][2].claim(status)
        if budget.ran_out:
            claim = Claim.TIME_LIMIT
        evaluations = {
            key: int(result[name])
            for key, name in (("f", "nfev"), ("grad", "njev"), ("hess", "nhev"))
            if name in result
        }
        return SolveResult(
            x=np.asarray(result.x, dtype=float),
            claim=claim,
            solver_status=f"{status}: {result.message}",
            iterations=int(result.nit) if "nit" in result else None,
            evaluations={**evaluations, **rows.counts},
        )


def register_all(register: Callable[[str, Callable[[], Solver]], None]) -> None:
    for name in METHODS:
        register(name, functools.partial(ScipySolver, name))


__doc__ = module_doc(__doc__, *(ScipySolver(name) for name in METHODS))
