"""SNOPT through Drake's `SnoptSolver` (SNOPT ships inside the drake wheel): plugin `snopt`.

The NLP goes into a MathematicalProgram as one cost (f, ∇f), one vector constraint
lbg ≤ g(x) ≤ ubg whose sparse Jacobian pattern is declared, and bounding boxes; our own
derivatives are handed over through AutoDiffXd, Drake never differentiates anything.

Only the declared keys, no probe: Drake hands options to SNOPT without a word on a bad one — measured
with drake 1.51.1 (SNOPT 7.4): an unknown keyword ("No such option"), a string for an integer
option and an out-of-range value (Major optimality tolerance −1) are all dropped in silence, with
nothing in the print file. So OptionSpec's checks are all there is (rules in base.py): the limits
and scale_option are integers, the tolerances and time_limit numbers, all ≥ 0, and scale_option
in [0, 2] (SNOPT ignores other values unannounced).

The time limit (CPU seconds) is handed to SNOPT's `Time limit`, which SNOPT 7.4 echoes in its print
file ("Time limit (secs)") but does not act on (measured with drake 1.51.1: on HS071 with an
objective that burns 0.1 s of CPU per call, 1.9 s of CPU to INFO 1 under a 0.5 s limit; on P4b
Δ = 0.025 it was still running after 3.9 s of CPU under a 0.5 s limit). Drake offers no way to
stop SNOPT from a callback, so the limit that holds is the worker's RLIMIT_CPU
(judge/cpu_limit.py): the solve is ended at the limit plus its allowance, a `time_limit` record
without a point. Outside a worker SNOPT runs unlimited.

The SNOPT print file is the run's log.
"""

from __future__ import annotations

import functools
import re
import tempfile
from importlib.metadata import version as dist_version
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, KnownFailure, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .options import Option, OptionSpec

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

# `type: ignore[arg-type]` below: pydrake's stubs type arrays as ndarray[float64, …], which no numpy
# array's static type matches.
OPTIONS = (
    Option("major_iterations_limit", int, native="Major iterations limit", doc="SNOPT's major iterations"),
    Option(
        "major_optimality_tolerance",
        float,
        native="Major optimality tolerance",
        doc="SNOPT's tolerance on optimality",
    ),
    Option(
        "major_feasibility_tolerance",
        float,
        native="Major feasibility tolerance",
        doc="SNOPT's tolerance on the rows' violation",
    ),
    Option("iterations_limit", int, native="Iterations limit", doc="SNOPT's minor iterations"),
    Option(
        "time_limit",
        float,
        native="Time limit",
        unset="the run's time limit",
        doc="the smaller one wins; SNOPT 7.4 does not act on it",
    ),
    Option(
        "scale_option",
        int,
        native="Scale option",
        bounds=(0, 2),
        unset="SNOPT's own (0)",
        doc="2 scales the nonlinear rows too; P1a needs it",
    ),
)
NAMES = {option.key: option.native for option in OPTIONS}  # our key → SNOPT's keyword
STATUS = StatusMap.table(
    "SNOPT INFO (else Drake's SolutionResult)",
    [
        (1, Claim.CONVERGED),
        ((2, 3), Claim.ACCEPTABLE),
        (range(11, 17), Claim.INFEASIBLE),
        ((31, 32, 33), Claim.ITERATION_LIMIT),
        (34, Claim.TIME_LIMIT),
        ("kSolutionFound", Claim.CONVERGED, "Drake's SolutionResult: no INFO was reported"),
        ("kInfeasibleConstraints", Claim.INFEASIBLE, "Drake's SolutionResult: no INFO was reported"),
        ("kIterationLimit", Claim.ITERATION_LIMIT, "Drake's SolutionResult: no INFO was reported"),
    ],
)
INFO_TEXT = {
    1: "optimality conditions satisfied",
    2: "feasible point found",
    3: "requested accuracy could not be achieved",
    5: "elastic objective minimized",
    6: "elastic infeasibilities minimized",
    11: "infeasible linear constraints",
    12: "infeasible linear equalities",
    13: "nonlinear infeasibilities minimized",
    14: "linear infeasibilities minimized",
    15: "infeasible linear constraints in QP subproblem",
    16: "infeasible nonelastic constraints",
    21: "unbounded objective",
    22: "constraint violation limit reached",
    31: "iteration limit reached",
    32: "major iteration limit reached",
    33: "the superbasics limit is too small",
    34: "time limit reached",
    41: "current point cannot be improved",
    42: "singular basis",
    43: "cannot satisfy the general constraints",
    44: "ill-conditioned null-space basis",
    45: "unable to compute acceptable LU factors",
    51: "incorrect objective derivatives",
    52: "incorrect constraint derivatives",
    56: "irregular or badly scaled problem functions",
    61: "undefined function at the first feasible point",
    62: "undefined function at the initial point",
    63: "unable to proceed into undefined region",
    71: "terminated during function evaluation",
    74: "terminated from monitor routine",
    81: "work arrays must have at least 500 elements",
    82: "not enough character storage",
    83: "not enough integer storage",
    84: "not enough real storage",
    91: "invalid input argument",
}


def _drake_version() -> str:
    try:
        return dist_version("drake")
    except Exception:
        return "unknown"


def _solve_program(prog: Any, x0: np.ndarray, settings: dict[str, Any], print_file: Path) -> Any:
    from pydrake.solvers import CommonSolverOption, SnoptSolver, SolverOptions

    options = SolverOptions()
    options.SetOption(CommonSolverOption.kPrintFileName, str(print_file))
    for key, value in settings.items():
        options.SetOption(SnoptSolver.id(), key, value)
    return SnoptSolver().Solve(prog, x0, options)  # type: ignore[arg-type]


@functools.cache
def snopt_version() -> str:
    """SNOPT's version from the print-file banner of one tiny solve, e.g. "7.4-1.2 (drake 1.51.1)"."""
    drake = _drake_version()
    try:
        from pydrake.solvers import MathematicalProgram

        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(1, "x")
        prog.AddBoundingBoxConstraint(-1.0, 1.0, x)
        with np.errstate(invalid="ignore"):  # numpy's dot over Drake's symbolic variables
            prog.AddQuadraticCost(x.dot(x))
        with tempfile.TemporaryDirectory() as tmp:
            banner = Path(tmp, "snopt.out")
            with solver_output_to(None):
                _solve_program(prog, np.ones(1), {}, banner)
            found = re.search(r"S N O P T\s+(\S+)", banner.read_text(errors="replace"))
        if found:
            return f"{found.group(1)} (drake {drake})"
    except Exception:
        pass
    return f"SNOPT (drake {drake})"


def _with_gradient(value: Any, jacobian: Any, counts: dict[str, int], key: str) -> Any:
    """A Drake-callable function: floats in → value; AutoDiffXd in → value with our Jacobian."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    def fn(z: np.ndarray) -> np.ndarray:
        counts[key] += 1
        if z.dtype != object:
            return np.atleast_1d(value(z))
        counts[f"{key}_grad"] += 1
        zv = ExtractValue(z).ravel()
        seed = ExtractGradient(z)
        derivative = jacobian(zv)
        if seed.shape != (zv.size, zv.size) or not np.array_equal(seed, np.eye(zv.size)):
            derivative = derivative @ seed  # SNOPT's seeds are the identity; anything else is honoured
        return InitializeAutoDiff(np.atleast_1d(value(zv)), derivative).ravel()  # type: ignore[arg-type]

    return fn


class Snopt(Solver):
    name = "snopt"
    family = "snopt"
    table_order = 40
    paper_row = "SNOPT"
    packages = ("drake",)
    status_map = STATUS
    options = OptionSpec.declare(*OPTIONS, owner="SNOPT")
    known_failures = MappingProxyType(
        {
            "time_limit_honoured": KnownFailure(
                "SNOPT 7.4 (drake 1.51.1) does not act on 'Time limit' = 0.2: on P4b Δ=0.025 it runs "
                "on to INFO 1 (about 7 s on the compiled engine, 12–30 s before issue 11)",
                strict=False,  # a fast idle machine may finish inside the slack
            )
        }
    )

    def available(self) -> tuple[bool, str]:
        try:
            from pydrake.solvers import SnoptSolver
        except Exception as error:
            return False, f"pydrake is not importable: {error}"
        solver = SnoptSolver()
        if not solver.available():
            return False, "this drake build has no SNOPT"
        if not solver.enabled():
            return False, "Drake's SnoptSolver is not enabled"
        return True, ""

    def version(self) -> str | None:
        return snopt_version()

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        from pydrake.solvers import MathematicalProgram

        counts = dict.fromkeys(("f", "f_grad", "g", "g_grad"), 0)
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(nlp.n, "x")
        bounded = np.isfinite(nlp.lbx) | np.isfinite(nlp.ubx)
        if bounded.any():
            prog.AddBoundingBoxConstraint(nlp.lbx[bounded], nlp.ubx[bounded], x[bounded])
        cost = _with_gradient(nlp.f, lambda z: nlp.grad(z)[None, :], counts, "f")
        prog.AddCost(lambda z: cost(z)[0], vars=x)
        if nlp.m:
            constraint = _with_gradient(nlp.g, nlp.jac_dense, counts, "g")  # Drake has no sparse gradient
            binding = prog.AddConstraint(constraint, lb=nlp.lbg, ub=nlp.ubg, vars=x)  # type: ignore[arg-type]
            pattern = list(zip(*(index.tolist() for index in nlp.jac_structure), strict=True))
            binding.evaluator().SetGradientSparsityPattern(pattern)

        settings = {NAMES[key]: value for key, value in options.items()}
        budget = min(options.get("time_limit", np.inf), limits.time_s)
        if np.isfinite(budget):
            settings["Time limit"] = budget
        settings = {
            k: float(v) if k == "Time limit" or "tolerance" in k else int(v) for k, v in settings.items()
        }

        with tempfile.TemporaryDirectory() as tmp:
            print_file = limits.log_path or Path(tmp, "snopt.out")
            start = print_file.stat().st_size if print_file.exists() else 0
            with solver_output_to(limits.log_path):
                result = _solve_program(prog, nlp.x0, settings, print_file)
            with open(print_file, "rb") as log:
                log.seek(start)
                text = log.read().decode(errors="replace")

        info = getattr(result.get_solver_details(), "info", None)
        found = re.search(r"SNOPT\w? INFO\s+(\d+)\s+--\s*(.*)", text)
        if info is None and found:
            info = int(found.group(1))
        if info is not None:
            claim = STATUS.claim(int(info))
            meaning = INFO_TEXT.get(int(info)) or (found.group(2).strip() if found else "unknown")
            status = f"INFO {info}: {meaning}"
        else:
            outcome = result.get_solution_result()
            claim = STATUS.claim(outcome.name)
            status = str(outcome)
        majors = re.search(r"No\. of major iterations\s+(\d+)", text)
        return SolveResult(
            x=np.asarray(result.GetSolution(x), dtype=float).ravel(),
            claim=claim,
            solver_status=status,
            iterations=int(majors.group(1)) if majors else None,
            evaluations={
                "f": counts["f"],
                "grad": counts["f_grad"],
                "g": counts["g"],
                "jac": counts["g_grad"],
            },
        )


def register_all(register: Any) -> None:
    register("snopt", Snopt)


__doc__ = module_doc(__doc__, Snopt())
