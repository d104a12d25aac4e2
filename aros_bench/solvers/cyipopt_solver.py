"""IPOPT through cyipopt, fed the NLP's numeric callbacks: plugin `cyipopt`.

cyipopt is compiled against an installed Ipopt; `make cyipopt` (scripts/build_cyipopt.sh) builds
it against the Ipopt inside the casadi wheel. Its options are the ipopt plugin's (ipopt.OPTIONS).

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then shown to IPOPT itself (`probe`): a one-variable problem gets the option through
Problem.add_option, which raises TypeError when IPOPT refuses it — an unknown key ("It is not a
valid option"), a value of the wrong type or out of range (IPOPT's reason in the scratch log is
quoted) — and is then solved (print_level 1, well under a second, output to a scratch log that is
deleted), which catches a linear solver it cannot load (status −12, Invalid_Option). cyipopt picks
IPOPT's setter by the Python type, so an integer for a Number option (tol = 1) is retried as a
float (`add_option`), in the probe and in the solve alike.

The time limit (CPU seconds) goes to IPOPT's max_cpu_time, IPOPT's own CPU clock (user CPU since
the solve began, checked once per iteration; our callbacks' time counts, our sleeps do not).
IPOPT's ApplicationReturnStatus is recorded by its name (NAMES), which the ipopt plugin's status
map turns into a claim.
"""

from __future__ import annotations

import contextlib
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Limits, Solver, SolveResult, finite_bounds, solver_output_to
from .describe import module_doc
from .ipopt import OPTIONS, OTHERS, PROBE_TIME_S, REFUSED, STATUS, complaint
from .modules import importable
from .options import OptionSpec

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

NAMES = {
    0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
    3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates", 5: "User_Requested_Stop",
    6: "Feasible_Point_Found", -1: "Maximum_Iterations_Exceeded", -2: "Restoration_Failed",
    -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded", -5: "Maximum_WallTime_Exceeded",
    -10: "Not_Enough_Degrees_Of_Freedom", -11: "Invalid_Problem_Definition", -12: "Invalid_Option",
    -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception", -101: "NonIpopt_Exception_Thrown",
    -102: "Insufficient_Memory", -199: "Internal_Error",
}  # fmt: skip


class _Callbacks:
    """The problem object cyipopt calls; counts evaluations and keeps the last iteration number."""

    def __init__(self, nlp: CompiledNLP):
        self.nlp = nlp
        self.counts = dict.fromkeys(("f", "grad", "g", "jac", "hess"), 0)
        self.iterations = 0
        self.jac_rows, self.jac_cols = nlp.jac_structure
        self.hess_rows, self.hess_cols = nlp.hess_structure

    def objective(self, x: np.ndarray) -> float:
        self.counts["f"] += 1
        return self.nlp.f(x)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        self.counts["grad"] += 1
        return self.nlp.grad(x)

    def constraints(self, x: np.ndarray) -> np.ndarray:
        self.counts["g"] += 1
        return self.nlp.g(x)

    def jacobianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.jac_rows, self.jac_cols

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        self.counts["jac"] += 1
        return self.nlp.jac_values(x)

    def hessianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.hess_rows, self.hess_cols

    def hessian(self, x: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        self.counts["hess"] += 1
        return self.nlp.hess_values(x, obj_factor, lagrange)

    def intermediate(self, alg_mod: int, iter_count: int, *args: Any) -> bool:
        self.iterations = iter_count
        return True


def add_option(problem: Any, key: str, value: Any, log_first: bool = False) -> None:
    """Problem.add_option, with an integer for an IPOPT Number option retried as a float (cyipopt
    chooses IPOPT's setter by the Python type); IPOPT's words on the refused first try are dropped
    unless `log_first`."""
    if isinstance(value, int) and not isinstance(value, bool):
        with contextlib.nullcontext() if log_first else solver_output_to(None):
            try:
                problem.add_option(key, value)
                return
            except TypeError:
                pass
        value = float(value)
    problem.add_option(key, value)


class _Tiny:
    """min (x − 1)², the problem a probe solves."""

    def objective(self, x: np.ndarray) -> float:
        return float((x[0] - 1.0) ** 2)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return np.array([2.0 * (x[0] - 1.0)])

    def constraints(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def hessianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0]), np.array([0])

    def hessian(self, x: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        return np.array([2.0 * obj_factor])


def probe(key: str, value: Any) -> str | None:
    """IPOPT's own verdict on one option through cyipopt (OptionSpec rule 6)."""
    import cyipopt  # ImportError: not installed, so nothing to ask

    error, status = "", 0
    with tempfile.TemporaryDirectory(prefix="aros-probe-") as folder:
        log = Path(folder) / "probe.log"
        with solver_output_to(log):
            problem = cyipopt.Problem(n=1, m=0, problem_obj=_Tiny(), lb=[-10.0], ub=[10.0], cl=[], cu=[])
            for name, setting in (("print_level", 1), ("sb", "yes"), ("max_wall_time", PROBE_TIME_S)):
                problem.add_option(name, setting)
            try:
                add_option(problem, key, value, log_first=True)
                status = int(problem.solve(np.zeros(1))[1]["status"])
            except (TypeError, ValueError, OverflowError) as exc:
                error = f"{type(exc).__name__}: {exc}"
        text = log.read_text(errors="replace")
    if "It is not a valid option" in text:
        return f"unknown option: IPOPT has no option {key!r}"
    if error or status == -12:
        return f"refused by IPOPT: {complaint(text) or error or NAMES[status]}"
    return None


class Cyipopt(Solver):
    name = "cyipopt"
    family = "ipopt"
    table_order = 30
    packages = ("cyipopt",)
    status_map = STATUS  # by IPOPT's name of the status (NAMES)
    options = OptionSpec.declare(
        *OPTIONS, probe=probe, refused=REFUSED, others=OTHERS.replace("IPOPT", "this Ipopt"), owner="IPOPT"
    )

    def available(self) -> tuple[bool, str]:
        return importable("cyipopt", "; run `make cyipopt`")

    def version(self) -> str | None:
        import cyipopt

        return f"{'.'.join(map(str, cyipopt.IPOPT_VERSION))} (cyipopt {cyipopt.__version__})"

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        import cyipopt

        callbacks = _Callbacks(nlp)
        problem = cyipopt.Problem(
            n=nlp.n,
            m=nlp.m,
            problem_obj=callbacks,
            lb=finite_bounds(nlp.lbx),
            ub=finite_bounds(nlp.ubx),
            cl=finite_bounds(nlp.lbg),
            cu=finite_bounds(nlp.ubg),
        )
        settings = {"print_level": 5, **options, "max_cpu_time": float(limits.time_s)}
        with solver_output_to(limits.log_path):
            for key, value in settings.items():
                add_option(problem, key, value)
            x, info = problem.solve(nlp.x0.copy())
        status = int(info["status"])
        return SolveResult(
            x=np.asarray(x, dtype=float).ravel(),
            claim=STATUS.claim(NAMES.get(status)),
            solver_status=NAMES.get(status, f"status {status}"),
            iterations=callbacks.iterations,
            evaluations=callbacks.counts,
        )


def register_all(register: Any) -> None:
    register("cyipopt", Cyipopt)


__doc__ = module_doc(__doc__, Cyipopt())
