"""SCIP through pyscipopt, reading the reduced problem as an AMPL .nl: plugin `scip`.

SCIP is a global solver: besides the point it reports a primal bound (best objective found), a
dual bound (proven bound) and their relative gap, all in the objective's own sense as the .nl
states it; ±1e20 and infinities are recorded as None. The .nl comes with its .col/.row files, so
SCIP's variables carry the Pyomo names; the point is mapped back to the NLP's variable order by
name (SCIP's auxiliary objective variable `nlobjvar` is ignored, a variable the .nl does not
contain keeps its start, clipped into its bounds).

| option | default | SCIP parameter |
|---|---|---|
| gap | 1e-4 | limits/gap (relative) |
| feastol | SCIP's own (1e-6) | numerics/feastol |
| node_limit | SCIP's own (unlimited) | limits/nodes |

The run's time limit goes to limits/time (wall clock, SCIP's default clock). SCIP's log goes to
the run's log file (setLogfile, with hideOutput). `iterations` is the number of branch-and-bound
nodes (over all restarts), not an iteration count. Status map (SCIP status → claim): optimal,
gaplimit → converged (the gap limit is ours to set); infeasible → infeasible; timelimit →
time_limit; nodelimit, totalnodelimit, stallnodelimit → iteration_limit; anything else → failed.
Without a solution, x is None.
"""

from __future__ import annotations

import math
from typing import Any

from ..nlp.compiled import CompiledNLP
from .ampl import StagedNL, to_nlp_order
from .base import Claim, Limits, OptionSpec, Solver, SolveResult, importable, solver_output_to

STATUS = {
    "optimal": Claim.CONVERGED,
    "gaplimit": Claim.CONVERGED,
    "infeasible": Claim.INFEASIBLE,
    "timelimit": Claim.TIME_LIMIT,
    "nodelimit": Claim.ITERATION_LIMIT,
    "totalnodelimit": Claim.ITERATION_LIMIT,
    "stallnodelimit": Claim.ITERATION_LIMIT,
}
PARAMETERS = {"gap": "limits/gap", "feastol": "numerics/feastol", "node_limit": "limits/nodes"}
INTEGER = frozenset({"node_limit"})
INFINITY = 1e20


def finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) and abs(value) < INFINITY else None


class Scip(StagedNL, Solver):
    name = "scip"
    family = "scip"
    options = OptionSpec({"gap": 1e-4}, frozenset({"feastol", "node_limit"}))

    def available(self) -> tuple[bool, str]:
        return importable("pyscipopt")

    def version(self) -> str | None:
        import pyscipopt

        model = pyscipopt.Model()
        found = f"{model.getMajorVersion()}.{model.getMinorVersion()}.{model.getTechVersion()}"
        return f"{found} (pyscipopt {pyscipopt.__version__})"

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        import pyscipopt

        with self.staged_nl(nlp) as folder:
            path = folder / "problem.nl"
            model = pyscipopt.Model()
            with solver_output_to(limits.log_path):  # anything SCIP prints past its message handler
                if limits.log_path is not None:
                    model.setLogfile(str(limits.log_path))
                model.hideOutput(True)
                model.readProblem(str(path))
                for key, value in options.items():
                    model.setParam(PARAMETERS[key], int(value) if key in INTEGER else float(value))
                model.setParam("limits/time", float(limits.time_s))
                model.optimize()
        status = model.getStatus()
        x = None
        if model.getNSols() > 0:
            best = model.getBestSol()
            values = {var.name: model.getSolVal(best, var) for var in model.getVars()}
            x = to_nlp_order(nlp, values)
        return SolveResult(
            x=x,
            claim=STATUS.get(status, Claim.FAILED),
            solver_status=status,
            iterations=int(model.getNTotalNodes()),
            primal_bound=finite_or_none(model.getPrimalbound()),
            dual_bound=finite_or_none(model.getDualbound()),
            gap=finite_or_none(model.getGap()),
        )


def register_all(register: Any) -> None:
    register("scip", Scip)
