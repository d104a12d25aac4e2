"""IPOPT through cyipopt, fed the NLP's numeric callbacks: plugin `cyipopt`.

cyipopt is compiled against an installed Ipopt; `make cyipopt` (scripts/build_cyipopt.sh) builds
it against the Ipopt inside the casadi wheel.

| option | default | note |
|---|---|---|
| tol | 1e-8 | IPOPT's own |
| max_iter | 3000 | |
| others | IPOPT's own | the extra keys of the ipopt plugin (acceptable_tol, constr_viol_tol, …) |

The time limit goes to IPOPT's max_wall_time. Status map (IPOPT ApplicationReturnStatus → claim):
0 Solve_Succeeded → converged; 1 Solved_To_Acceptable_Level, 6 Feasible_Point_Found → acceptable;
2 Infeasible_Problem_Detected → infeasible; −1 Maximum_Iterations_Exceeded → iteration_limit;
−4 Maximum_CpuTime_Exceeded, −5 Maximum_WallTime_Exceeded → time_limit; anything else → failed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..nlp.compiled import CompiledNLP
from .base import Claim, Limits, OptionSpec, Solver, SolveResult, finite_bounds, importable, solver_output_to
from .ipopt import EXTRA
from .uno import nonzero_order

NAMES = {
    0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
    3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates", 5: "User_Requested_Stop",
    6: "Feasible_Point_Found", -1: "Maximum_Iterations_Exceeded", -2: "Restoration_Failed",
    -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded", -5: "Maximum_WallTime_Exceeded",
    -10: "Not_Enough_Degrees_Of_Freedom", -11: "Invalid_Problem_Definition", -12: "Invalid_Option",
    -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception", -101: "NonIpopt_Exception_Thrown",
    -102: "Insufficient_Memory", -199: "Internal_Error",
}  # fmt: skip
STATUS = {
    0: Claim.CONVERGED, 1: Claim.ACCEPTABLE, 6: Claim.ACCEPTABLE, 2: Claim.INFEASIBLE,
    -1: Claim.ITERATION_LIMIT, -4: Claim.TIME_LIMIT, -5: Claim.TIME_LIMIT,
}  # fmt: skip


class _Callbacks:
    """The problem object cyipopt calls; counts evaluations and keeps the last iteration number."""

    def __init__(self, nlp: CompiledNLP):
        self.nlp = nlp
        self.counts = dict.fromkeys(("f", "grad", "g", "jac", "hess"), 0)
        self.iterations = 0
        self.jac_rows, self.jac_cols = nlp.jac_structure
        self.hess_rows, self.hess_cols = nlp.hess_structure
        self.jac_order = nonzero_order(nlp.jac(nlp.x0), self.jac_rows, self.jac_cols)
        zeros = np.zeros(nlp.m)
        self.hess_order = nonzero_order(nlp.hess(nlp.x0, 1.0, zeros), self.hess_rows, self.hess_cols)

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
        return self.nlp.jac(x).data[self.jac_order]

    def hessianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.hess_rows, self.hess_cols

    def hessian(self, x: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        self.counts["hess"] += 1
        return self.nlp.hess(x, obj_factor, np.asarray(lagrange)).data[self.hess_order]

    def intermediate(self, alg_mod: int, iter_count: int, *args: Any) -> bool:
        self.iterations = iter_count
        return True


class Cyipopt(Solver):
    name = "cyipopt"
    family = "ipopt"
    options = OptionSpec({"tol": 1e-8, "max_iter": 3000}, EXTRA)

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
        settings = {"print_level": 5, **options, "max_wall_time": float(limits.time_s)}
        for key, value in settings.items():
            problem.add_option(key, value)
        with solver_output_to(limits.log_path):
            x, info = problem.solve(nlp.x0.copy())
        status = int(info["status"])
        return SolveResult(
            x=np.asarray(x, dtype=float).ravel(),
            claim=STATUS.get(status, Claim.FAILED),
            solver_status=NAMES.get(status, f"status {status}"),
            iterations=callbacks.iterations,
            evaluations=callbacks.counts,
        )


def register_all(register: Any) -> None:
    register("cyipopt", Cyipopt)
