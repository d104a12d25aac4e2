"""Gurobi through gurobipy on the poly form of Pa (docs/global.md): plugin `gurobi`, extra `[global]`.

The lifted QCQP is handed over as data (nlp.polynomial, nlp/polynomial.py): every row of degree ≤ 2
as a Gurobi quadratic constraint, and each trig link s = sin θ, c = cos θ as a nonlinear
constraint (`addNLConstr`: nlfunc.sin(θ) − s = 0), the only non-polynomial terms. Gurobi then solves
it as a nonconvex MINLP to a proven gap, and reports its point, its best objective

- Settings from the prototype of issue 25: FeasibilityTol 1e−9 (at Gurobi's default 1e−6 its points
  failed our 1e−6 position check by up to 6e−4 mm), a relative gap of 1e−4, and branching priority
  on θ (the sines, cosines and products follow from it), one thread (`threads`).
- CPU_LIMIT: Gurobi's TimeLimit is wall-clock time, which on a loaded machine ends a solve after a
  fraction of its CPU (measured: 26 s of CPU in 120 s of wall time beside four busy processes). So
  the callback checks the process's CPU time (base.CpuBudget) and ends the solve there
  (`terminate`: status INTERRUPTED, claim time_limit, with Gurobi's best point); TimeLimit is only
  the wall-clock backstop, 4 × the limit.
- `incumbent = true` hands Gurobi the scene's verified reference posture, lifted and moved onto its
  rows to 1e−11 (nlp/poly_form.py, inside_rows; as IPOPT left it, Gurobi refuses it), as its start.
  With `cutoff = true` as well, its objective (+1e−6 relative) is Gurobi's Cutoff instead, and the
  start is the run's. Measured on the paper Pa (docs/global.md): with the cutoff P1a is proven
  within 1e−4 in 38 s of CPU and P2a, P3a, P4a in 88, 33 and 120 s; from the start P1a takes 113 s
  (three more runs stopped at gaps of 1.25–1.34e−4 at 120 s) and the others 31, 15 and 14 s.
  CUTOFF (status 6, no point below it found) is a failure with no point.
- Gurobi stops at its own gap (MIPGap), also with the incumbent: at FeasibilityTol 1e−9 its
  points pass our check (every one of results/global and results/global-suite), so its own best
  point is the incumbent or a real, better one. scip-global needs a stop of its own for that.
- `ball = true` (with incumbent) searches the incumbent's ball only: each joint's box narrowed to
  the postures whose objective is at most the incumbent's (+1e−6 relative), as plugin
  scip-global does, and the dual bound capped at that objective (base.whole_bound). Measured on
  the paper Pa (docs/global.md): P1a proven within 1e−4 in 47.9 s of CPU against 105.1 s.
- `bound_trace`: a callback records (CPU seconds of the solve, best objective, best bound) in the
  MIP search, thinned (base.BoundTrace), and the state it ended in.
- **The license.** gurobipy from PyPI carries a size-limited license for trying Gurobi ("solve
  problems of limited size", its PyPI page); issue 25's prototype found it takes nonlinear models
  of up to 200 variables, which a lifted Pa (55) fits. Anything larger is refused by the license:
  the record is skipped (‡) with Gurobi's words as its message. Research at scale needs an academic
  or commercial license (GRB_LICENSE_FILE), which gurobipy picks up unchanged.
- The trig model (a Pb, or any NLP without polynomial rows) is refused: skipped (‡).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import (
    BALL,
    BoundTrace,
    Claim,
    CpuBudget,
    Limits,
    Refused,
    Solver,
    SolveResult,
    StatusMap,
    searched,
    solver_output_to,
    wall_backstop_s,
    whole_bound,
)
from .describe import module_doc
from .modules import importable
from .options import Option, OptionSpec

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP
    from ..nlp.polynomial import Polynomial

# gurobipy's GRB.Status codes (gurobipy.GRB.OPTIMAL = 2, …), by number so the table needs no import
STATUS = StatusMap.table(
    "Gurobi Status",
    [
        (2, Claim.CONVERGED, "OPTIMAL: within the gap limit, which is ours to set"),
        ((3, 4), Claim.INFEASIBLE, "INFEASIBLE, INF_OR_UNBD"),
        (9, Claim.TIME_LIMIT, "TIME_LIMIT"),
        ((7, 8, 10, 16), Claim.ITERATION_LIMIT, "ITERATION_LIMIT, NODE_LIMIT, SOLUTION_LIMIT, WORK_LIMIT"),
        (6, Claim.FAILED, "CUTOFF: no point below the cutoff (option cutoff) found"),
    ],
)
OPTIONS = (
    Option("gap", default=1e-4, native="MIPGap", doc="the relative gap Gurobi stops at"),
    Option("feastol", default=1e-9, native="FeasibilityTol", doc="Gurobi's feasibility tolerance"),
    Option("threads", default=1, native="Threads", bounds=(1, 1024), doc="Gurobi's threads"),
    Option("node_limit", float, native="NodeLimit", unset="Gurobi's own (unlimited)", doc="nodes"),
    Option("incumbent", default=False, doc="start from the scene's verified reference posture (lifted)"),
    Option("cutoff", default=False, doc="with incumbent: its objective as Gurobi's Cutoff, not its start"),
    BALL,
)
OURS = ("incumbent", "cutoff", BALL.key)  # keys this plugin acts on itself: not Gurobi parameters
PARAMETERS = {o.key: o.native for o in OPTIONS if o.native}
SET_HERE = {"TimeLimit": "set from the run's time limit (--time-limit)"}
LICENSE_ERRORS = (10009, 10010)  # "no license", "model too large for size-limited license"


def probe(key: str, value: Any) -> str | None:
    """Gurobi's own verdict on a parameter given by its own name."""
    if key in PARAMETERS or key in OURS:
        return None
    import gurobipy

    with gurobipy.Env(empty=True) as env:
        env.setParam("OutputFlag", 0)
        try:
            env.setParam(key, value)
        except gurobipy.GurobiError as error:
            return f"refused by Gurobi: {error}"
    return None


class Gurobi(Solver):
    name = "gurobi"
    family = "gurobi"
    form = "poly"
    table_order = 122
    paper_row = "— (global, on the lifted form: primal, dual bound, gap)"
    packages = ("gurobipy",)
    status_map = STATUS
    options = OptionSpec.declare(
        *OPTIONS,
        probe=probe,
        refused=SET_HERE,
        others="any Gurobi parameter by its own name, e.g. `--option gurobi.Presolve=2`",
        owner="Gurobi",
    )

    def available(self) -> tuple[bool, str]:
        return importable("gurobipy")

    def version(self) -> str | None:
        import gurobipy

        return ".".join(str(part) for part in gurobipy.gurobi.version())

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        import gurobipy as gp

        if nlp.polynomial is None:
            raise Refused("gurobi takes the poly form of a Pa only")
        nlp = searched(nlp, options)
        trace = BoundTrace()
        with solver_output_to(limits.log_path):
            try:
                with gp.Env(empty=True) as env:
                    env.setParam("OutputFlag", 1 if limits.log_path is not None else 0)
                    if limits.log_path is not None:
                        env.setParam("LogFile", str(limits.log_path))
                    env.start()
                    with gp.Model(env=env) as model:
                        x = _build(model, nlp)
                        for key, value in options.items():
                            if key not in OURS:
                                model.setParam(PARAMETERS.get(key, key), value)
                        model.setParam("TimeLimit", wall_backstop_s(limits.time_s))  # wall: see CPU_LIMIT
                        x.Start = _start(model, nlp, options)
                        budget = CpuBudget(float(limits.time_s))
                        model.optimize(_tracer(trace, budget))
                        return _result(model, nlp, x, trace, budget)
            except gp.GurobiError as error:
                if error.errno in LICENSE_ERRORS:
                    raise Refused(f"Gurobi's license: {error}") from None
                raise


def _start(model: Any, nlp: CompiledNLP, options: dict[str, Any]) -> np.ndarray:
    """Gurobi's start: the incumbent (option incumbent), or the run's start with the incumbent's
    objective as the Cutoff (options incumbent and cutoff: the incumbent ball's cut, which lets
    Gurobi's own point at the incumbent's objective in), or the run's start."""
    if not options.get("incumbent") or nlp.incumbent is None or nlp.incumbent_ball is None:
        return nlp.x0
    if options.get("cutoff"):
        model.setParam("Cutoff", nlp.incumbent_ball.cut)
        return nlp.x0
    return nlp.incumbent


def _build(model: Any, nlp: CompiledNLP) -> Any:
    """The poly NLP as a Gurobi model: bounded variables, quadratic rows, sin/cos links."""
    import gurobipy as gp
    from gurobipy import GRB, nlfunc

    from ..nlp.polynomial import TrigLink

    assert nlp.polynomial is not None
    big = GRB.INFINITY
    x = model.addMVar(nlp.n, lb=np.maximum(nlp.lbx, -big), ub=np.minimum(nlp.ubx, big), name="x")
    xs = x.tolist()

    def expression(p: Polynomial) -> Any:
        e = gp.QuadExpr(p.constant)
        e.addTerms(p.linear.tolist(), [xs[i] for i in p.columns])
        e.addTerms(p.quadratic.tolist(), [xs[i] for i in p.rows], [xs[j] for j in p.cols])
        return e

    for k, row in enumerate(nlp.polynomial.rows):
        if isinstance(row, TrigLink):
            function = nlfunc.sin if row.function == "sin" else nlfunc.cos
            model.addNLConstr(function(xs[row.angle]) - xs[row.value], GRB.EQUAL, 0.0)
            continue
        low, high = float(nlp.lbg[k]), float(nlp.ubg[k])
        if low == high:
            model.addQConstr(expression(row) == low)
            continue
        if math.isfinite(low):
            model.addQConstr(expression(row) >= low)
        if math.isfinite(high):
            model.addQConstr(expression(row) <= high)
    model.setObjective(expression(nlp.polynomial.objective), GRB.MINIMIZE)
    for column in nlp.polynomial.branch_first:
        xs[column].BranchPriority = 1
    return x


def _tracer(trace: BoundTrace, budget: CpuBudget) -> Any:
    """The callback: the bound trace in the MIP search, and the CPU limit (CPU_LIMIT)."""
    from gurobipy import GRB

    def callback(model: Any, where: int) -> None:
        if where == GRB.Callback.MIP:
            best = model.cbGet(GRB.Callback.MIP_OBJBST)
            bound = model.cbGet(GRB.Callback.MIP_OBJBND)
            trace.add(time.process_time() - budget.start, _finite(best), _finite(bound))
        if budget.spent():
            model.terminate()

    return callback


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) and abs(value) < 1e100 else None


def _result(model: Any, nlp: CompiledNLP, x: Any, trace: BoundTrace, budget: CpuBudget) -> SolveResult:
    status = int(model.Status)
    found = model.SolCount > 0
    primal = _finite(model.ObjVal) if found else None
    trace.add(time.process_time() - budget.start, primal, _finite(model.ObjBound))  # where it ended
    claim = Claim.TIME_LIMIT if budget.ran_out else STATUS.claim(status)
    return SolveResult(
        x=np.array(x.X, dtype=float) if found else None,
        claim=claim,
        solver_status=str(status),
        iterations=int(model.NodeCount),
        primal_bound=primal,
        dual_bound=whole_bound(nlp, _finite(model.ObjBound)),
        gap=_finite(model.MIPGap) if found else None,
        bound_trace=trace.close(),
    )


def register_all(register: Any) -> None:
    register("gurobi", Gurobi)


__doc__ = module_doc(__doc__, Gurobi())
