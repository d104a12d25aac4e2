"""Bonmin as shipped in the casadi wheel (all variables continuous): plugin `bonmin`.

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then shown to Bonmin as the ipopt plugin shows IPOPT (ipopt.casadi_probe with casadi's `bonmin.`
prefix): casadi reports the option's type, or "No such BONMIN option", when the solver is first
called with the value `{}`; then a one-variable problem is solved with the option (output to a
scratch log that is deleted), where Bonmin refuses a bad setting ("Invalid options were detected
by BONMIN", its reason in the log) or fails ("Uncaught error in Bonmin", e.g. linear_solver ma27).

The run's time limit (CPU seconds) goes to bonmin.time_limit and to the inner Ipopt's max_cpu_time,
both on CPU clocks: Bonmin's is CoinCpuTime (Cbc's seconds limit, which Bonmin never switches to
elapsed time; src/CbcBonmin/BonCbc.cpp), checked between branch-and-bound nodes only, so on these
continuous problems (one node) it is the inner Ipopt's max_cpu_time, checked every iteration, that
stops a solve (measured: with a sleeping objective, time_limit = 0.5 let the root solve run 65 s of
wall time to SUCCESS; max_cpu_time = 0.5 stopped it at 1.3 s of CPU, after 79 s of wall time).
Bonmin reports no iteration count (casadi says 0), so iterations stay unknown. Only SUCCESS and
LIMIT_EXCEEDED come with a point; on other statuses casadi returns zeros, so x is None.
"""

from __future__ import annotations

import time
from importlib.metadata import version as dist_version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .ipopt import PROBE_TIME_S, casadi_eval_s, casadi_probe
from .options import Option, OptionSpec

if TYPE_CHECKING:  # casadi loads when a solve or a probe needs it, not to read this plugin's facts
    import casadi as ca

    from ..nlp.compiled import CompiledNLP

INNER = "as Bonmin sets its inner Ipopt"
OPTIONS = (
    Option("algorithm", str, unset="Bonmin's own (B-BB)", doc="B-BB, B-OA, B-QG, B-Hyb, B-Ecp, B-iFP"),
    Option(
        "time_limit",
        float,
        unset="the run's time limit",
        doc="CPU seconds (Bonmin's clock), checked between nodes; the smaller wins",
    ),
    Option("node_limit", int, doc="Bonmin's limit on branch-and-bound nodes"),
    Option("max_iter", int, unset=INNER, doc="an option of the inner Ipopt"),
    Option("tol", float, unset=INNER, doc="an option of the inner Ipopt"),
    Option("allowable_gap", float, doc="≥ 0 here (Bonmin itself takes a negative allowable_gap)"),
    Option(
        "num_resolve_at_root",
        int,
        unset="Bonmin's own (0)",
        doc="extra root solves from random starts (5 gets P1a solved)",
    ),
)
REFUSED = {"max_cpu_time": "set from the run's time limit (--time-limit)"}
WITH_POINT = ("SUCCESS", "LIMIT_EXCEEDED")  # otherwise casadi hands back zeros, not a point
STATUS = StatusMap.table(
    "Bonmin return_status",
    [
        ("SUCCESS", Claim.CONVERGED),
        ("INFEASIBLE", Claim.INFEASIBLE),
        ("LIMIT_EXCEEDED", Claim.ITERATION_LIMIT, "time_limit once the limit's CPU time is spent"),
    ],
    notes=[
        "any status but SUCCESS and INFEASIBLE is time_limit once the limit's CPU time is spent "
        "(an exhausted inner Ipopt shows up as MINLP_ERROR)"
    ],
)


def bonmin_version() -> str:
    """Bonmin's version from the pkg-config file in the casadi wheel, e.g. "1.8.9 (casadi 3.8.2)"."""
    import casadi as ca

    found = "unknown"
    pc = Path(ca.__file__).parent / "pkgconfig" / "bonmin.pc"
    if pc.exists():
        for line in pc.read_text(errors="replace").splitlines():
            if line.startswith("Version:"):
                found = line.split(":", 1)[1].strip()
    return f"{found} (casadi {dist_version('casadi')})"


def probe(key: str, value: Any) -> str | None:
    """Bonmin's own verdict on one option (OptionSpec rule 6)."""
    import casadi as ca

    if not ca.has_nlpsol("bonmin"):
        raise ImportError("casadi has no bonmin plugin")
    settings = {"bonmin.bb_log_level": 0, "bonmin.nlp_log_level": 0, "bonmin.time_limit": PROBE_TIME_S}
    return casadi_probe("bonmin", "Bonmin", key, value, settings)


class Bonmin(Solver):
    name = "bonmin"
    family = "bonmin"
    table_order = 50
    paper_row = "Bonmin"
    packages = ("casadi",)
    status_map = STATUS
    options = OptionSpec.declare(
        *OPTIONS,
        probe=probe,
        refused=REFUSED,
        others="any option Bonmin has, its inner Ipopt's included (e.g. bb_log_level)",
        owner="Bonmin",
    )

    def available(self) -> tuple[bool, str]:
        import casadi as ca

        return (True, "") if ca.has_nlpsol("bonmin") else (False, "casadi has no bonmin plugin")

    def version(self) -> str | None:
        return bonmin_version()

    def _build(self, nlp: CompiledNLP, options: dict[str, Any], budget: float, limits: Limits) -> ca.Function:
        import casadi as ca

        settings = {f"bonmin.{key}": value for key, value in options.items()}
        if np.isfinite(budget):
            settings["bonmin.time_limit"] = settings["bonmin.max_cpu_time"] = budget
        settings["print_time"] = False
        with solver_output_to(limits.log_path):
            problem, derivatives = nlp.casadi_problem()
            return ca.nlpsol("bonmin", "bonmin", problem, {**settings, **derivatives})

    def setup(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> None:
        """Build the solver object once; it takes our derivatives (CompiledNLP.casadi_problem)."""
        budget = float(min(options.get("time_limit", np.inf), limits.time_s))
        self._built = (nlp.callbacks, self._build(nlp, options, budget, limits))

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        budget = float(min(options.get("time_limit", np.inf), limits.time_s))
        built = getattr(self, "_built", None)
        if built and built[0] is nlp.callbacks:
            solver = built[1]
        else:
            solver = self._build(nlp, options, budget, limits)
        cpu = time.process_time()
        with solver_output_to(limits.log_path):
            solution = solver(x0=nlp.x0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
        elapsed = time.process_time() - cpu
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        claim = STATUS.claim(status)
        if claim != Claim.CONVERGED and claim != Claim.INFEASIBLE and elapsed >= budget:
            claim = Claim.TIME_LIMIT
        evaluations = {
            key: int(stats[f"n_call_nlp_{name}"])
            for key, name in (
                ("f", "f"),
                ("g", "g"),
                ("grad", "grad_f"),
                ("jac", "jac_g"),
                ("hess", "hess_l"),
            )
            if f"n_call_nlp_{name}" in stats
        }
        return SolveResult(
            x=np.asarray(solution["x"], dtype=float).ravel() if status in WITH_POINT else None,
            claim=claim,
            solver_status=status,
            iterations=None,
            evaluations=evaluations,
            eval_s=casadi_eval_s(stats),
        )


def register_all(register: Any) -> None:
    register("bonmin", Bonmin)


__doc__ = module_doc(__doc__, Bonmin())
