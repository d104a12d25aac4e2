"""IPOPT as shipped in the casadi wheel: `ipopt` (exact Hessian) and `ipopt-lbfgs` (the paper's
setting, limited-memory Hessian).

| option | default | note |
|---|---|---|
| tol | 1e-8 | IPOPT's own |
| max_iter | 3000 | |
| others | IPOPT's own | acceptable_tol, constr_viol_tol, mu_strategy, linear_solver, |
| | | nlp_scaling_method, bound_relax_factor, honor_original_bounds, print_level |

The time limit goes to IPOPT's max_wall_time. Status map (IPOPT return_status → claim):
Solve_Succeeded → converged; Solved_To_Acceptable_Level, Feasible_Point_Found → acceptable;
Infeasible_Problem_Detected → infeasible; Maximum_Iterations_Exceeded → iteration_limit;
Maximum_CpuTime_Exceeded, Maximum_WallTime_Exceeded → time_limit; anything else → failed.
"""

from __future__ import annotations

from importlib.metadata import version as dist_version
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ..nlp.compiled import CompiledNLP
from .base import Claim, Limits, OptionSpec, Solver, SolveResult, solver_output_to

STATUS = {
    "Solve_Succeeded": Claim.CONVERGED,
    "Solved_To_Acceptable_Level": Claim.ACCEPTABLE,
    "Feasible_Point_Found": Claim.ACCEPTABLE,
    "Infeasible_Problem_Detected": Claim.INFEASIBLE,
    "Maximum_Iterations_Exceeded": Claim.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": Claim.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Claim.TIME_LIMIT,
}
EXTRA = frozenset(
    {
        "acceptable_tol",
        "constr_viol_tol",
        "mu_strategy",
        "linear_solver",
        "nlp_scaling_method",
        "bound_relax_factor",
        "honor_original_bounds",
        "print_level",
    }
)


def ipopt_version() -> str:
    """IPOPT's version from the library file the casadi wheel ships (libipopt.so.3.14.19)."""
    libraries = sorted(Path(ca.__file__).parent.glob("libipopt.so.*.*"))
    found = libraries[-1].name.removeprefix("libipopt.so.") if libraries else "unknown"
    return f"{found} (casadi {dist_version('casadi')})"


class Ipopt(Solver):
    family = "ipopt"

    def __init__(self, name: str = "ipopt", limited_memory: bool = False):
        self.name = name
        self.limited_memory = limited_memory
        self.options = OptionSpec({"tol": 1e-8, "max_iter": 3000}, EXTRA)

    def available(self) -> tuple[bool, str]:
        return (True, "") if ca.has_nlpsol("ipopt") else (False, "casadi has no ipopt plugin")

    def version(self) -> str | None:
        return ipopt_version()

    def _build(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> ca.Function:
        settings = {f"ipopt.{k}": v for k, v in options.items()}
        settings.setdefault("ipopt.print_level", 5)
        settings["ipopt.max_wall_time"] = float(limits.time_s)
        if self.limited_memory:
            settings["ipopt.hessian_approximation"] = "limited-memory"
        settings["print_time"] = False
        with solver_output_to(limits.log_path):
            return ca.nlpsol("ipopt", "ipopt", nlp.symbolic, settings)

    def setup(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> None:
        """casadi generates IPOPT's derivative code when the solver object is built."""
        self._built = (nlp.symbolic["f"], self._build(nlp, options, limits))

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        built = getattr(self, "_built", None)
        solver = built[1] if built and built[0] is nlp.symbolic["f"] else self._build(nlp, options, limits)
        with solver_output_to(limits.log_path):
            solution = solver(x0=nlp.x0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        evaluations = {
            key: int(stats[f"n_call_nlp_{name}"])
            for key, name in (("f", "f"), ("g", "g"), ("jac", "jac_g"), ("hess", "hess_l"))
            if f"n_call_nlp_{name}" in stats
        }
        return SolveResult(
            x=np.asarray(solution["x"], dtype=float).ravel(),
            claim=STATUS.get(status, Claim.FAILED),
            solver_status=status,
            iterations=int(stats.get("iter_count", 0)),
            evaluations=evaluations,
        )
