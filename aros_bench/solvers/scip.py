"""SCIP through pyscipopt, reading the reduced problem as an AMPL .nl: plugin `scip`.

SCIP is a global solver: besides the point it reports a primal bound (best objective found), a
dual bound (proven bound) and their relative gap, all in the objective's own sense as the .nl
states it; ±1e20 and infinities are recorded as None. The .nl comes with its .col/.row files, so
SCIP's variables carry the Pyomo names; the point is mapped back to the NLP's variable order by
name (SCIP's auxiliary objective variable `nlobjvar` is ignored, a variable the .nl does not
contain keeps its start, clipped into its bounds).

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then shown to SCIP (`probe`): the parameter must be one of Model().getParams(), its value of the
type of that parameter's current value there (bool, int, float — any number —, str), and a
probe Model's setParam must take it: pyscipopt raises KeyError for an unknown name and ValueError
for a value outside SCIP's range (SCIP's "Invalid value … Must be in range […]" line, from a
scratch log, is quoted). No probe solve: setParam judges every value.

The run's time limit goes to limits/time on SCIP's CPU clock (timing/clocktype = 1, "CPU user
seconds"; SCIP's default, 2, is the wall clock), with the time spent reading the .nl counted in it
(timing/reading; reading a Pb at Δ = 0.025 takes about 6 s, which SCIP's default leaves outside its
limit). SCIP's clock counts user time only, and RLIMIT_CPU counts user + system time: on the
lifted form of plugin scip-global SCIP spent a fifth of its time in the kernel, and RLIMIT_CPU
ended a 60 s solve, and its point, at 66 s; on the trig P1a at the 60 s default it is 4 s of 68 s
(one run each way, 2026-12-21: time_limit either way). So an event handler also
stops SCIP (interruptSolve) once the process has spent the limit in user + system time since the
.nl began to be read, at every solved node and new incumbent: claim time_limit, with SCIP's best
point. SCIP checks both between its steps, not inside one (its root multistart heuristic has
overrun the limit by seconds); the worker's RLIMIT_CPU ends any solve that overruns by more than
its allowance. SCIP's log goes to the run's log file (setLogfile, with hideOutput). `iterations`
is the number of branch-and-bound nodes (over all restarts), not an iteration count. Without a
solution, x is None.
"""

from __future__ import annotations

import functools
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from .ampl import StagedNL, to_nlp_order
from .base import (
    Claim,
    CpuBudget,
    KnownFailure,
    Limits,
    Solver,
    SolveResult,
    StatusMap,
    in_worker,
    solver_output_to,
)
from .describe import module_doc
from .modules import importable
from .options import KIND_NAMES, Option, OptionSpec, fits

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

STATUS = StatusMap.table(
    "SCIP status",
    [
        (("optimal", "gaplimit"), Claim.CONVERGED, "the gap limit is ours to set"),
        ("infeasible", Claim.INFEASIBLE),
        ("timelimit", Claim.TIME_LIMIT),
        (("nodelimit", "totalnodelimit", "stallnodelimit"), Claim.ITERATION_LIMIT),
    ],
)
OPTIONS = (
    Option("gap", default=1e-4, native="limits/gap", doc="the relative gap SCIP stops at"),
    Option(
        "feastol",
        float,
        native="numerics/feastol",
        unset="SCIP's own (1e-6)",
        doc="SCIP's feasibility tolerance",
    ),
    Option(
        "node_limit",
        int,
        native="limits/nodes",
        bounds=(-1, math.inf),
        unset="SCIP's own (unlimited)",
        doc="branch-and-bound nodes (SCIP's −1 is no limit)",
    ),
)
PARAMETERS = {option.key: option.native for option in OPTIONS}  # our key → SCIP's parameter
SET_HERE = {
    "limits/time": "set from the run's time limit (--time-limit)",
    "timing/clocktype": "set by the plugin: the run's time limit is CPU seconds (clocktype 1)",
}
CPU_CLOCK = 1  # timing/clocktype: 1 = CPU user seconds, 2 = wall clock (SCIP's default)
INFINITY = 1e20


@functools.cache
def _probe_model() -> tuple[Any, dict[str, Any]]:
    """A Model to try parameters on, and every parameter's value at SCIP's defaults."""
    import pyscipopt

    model = pyscipopt.Model()
    model.hideOutput(True)
    return model, model.getParams()


def probe(key: str, value: Any) -> str | None:
    """SCIP's own verdict on one parameter (OptionSpec rule 6); see the docstring."""
    name = PARAMETERS.get(key, key)
    model, defaults = _probe_model()  # ImportError: not installed, so nothing to ask
    if name not in defaults:
        return f"unknown option: SCIP has no parameter {name!r}"
    kind = type(defaults[name])
    if not fits(kind, value):
        return f"takes {KIND_NAMES[kind]} (SCIP's type for {name})"
    with tempfile.TemporaryDirectory(prefix="aros-probe-") as folder:
        log = Path(folder) / "probe.log"
        with solver_output_to(log):
            try:
                model.setParam(name, value)
                return None
            except (KeyError, ValueError, TypeError, OverflowError) as error:
                reason = f"{type(error).__name__}: {error}"
        said = [line.split("ERROR: ", 1)[-1] for line in log.read_text(errors="replace").splitlines()]
    return f"refused by SCIP: {next((line for line in said if 'Invalid value' in line), reason)}"


def finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) and abs(value) < INFINITY else None


# Freeing a SCIP model of a Pb takes minutes of CPU (measured: over 55 s for P1b at Δ = 0.1, after a
# 1.6 s solve), so a worker that let its model go would be killed at the wall-clock limit after SCIP had
# long stopped. In a worker, models are kept until it exits (without freeing anything); elsewhere they
# are freed as usual, slow or not.
_KEPT: list[Any] = []


class Scip(StagedNL, Solver):
    name = "scip"
    family = "scip"
    table_order = 120
    paper_row = "— (global: primal, dual bound, gap)"
    packages = ("pyscipopt",)
    status_map = STATUS
    options = OptionSpec.declare(
        *OPTIONS,
        probe=probe,
        refused=SET_HERE,  # SCIP's own names: no key of ours maps onto them
        others="any SCIP parameter by its own name, e.g. `--option scip.limits/solutions=1`",
        owner="SCIP",
    )
    known_failures = MappingProxyType(
        {
            "time_limit_honoured": KnownFailure(
                "SCIP 10.0.2 on P4b Δ=0.025 with limits/time = 0.2: readProblem alone takes ~6 s "
                "outside the limit, optimize() returned after 16 s in one run and in two others grew "
                "past 24 GB RSS and was OOM-killed after ~3 min; not run, it would take the test "
                "process (and the shared machine) down",
                run=False,
            )
        }
    )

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
            self._budget = CpuBudget(float(limits.time_s))  # reading the .nl counts, as in SCIP's
            with solver_output_to(limits.log_path):  # anything SCIP prints past its message handler
                if limits.log_path is not None:
                    model.setLogfile(str(limits.log_path))
                model.hideOutput(True)
                model.setParam("timing/reading", True)  # reading a Pb .nl takes seconds: it counts
                model.setParam("timing/clocktype", CPU_CLOCK)
                model.setParam("limits/time", float(limits.time_s))
                model.readProblem(str(path))
                self.configure(model, nlp, options)
                model.optimize()
        if in_worker():
            _KEPT.append(model)  # never freed: see _KEPT
        return self.result(model, nlp)

    def configure(self, model: Any, nlp: CompiledNLP, options: dict[str, Any]) -> None:
        """SCIP's parameters from the options, once the problem is read, and the CPU watch."""
        for key, value in options.items():
            model.setParam(PARAMETERS.get(key, key), value)
        watch(model, self._budget, self.on_event)

    def on_event(self, model: Any, spent_s: float) -> None:
        """What a plugin records at each watched event (CPU s of the solve so far): nothing here."""

    def result(self, model: Any, nlp: CompiledNLP) -> SolveResult:
        """The answer of a finished solve, in the NLP's variable order."""
        status = model.getStatus()
        x = None
        if model.getNSols() > 0:
            best = model.getBestSol()
            values = {var.name: model.getSolVal(best, var) for var in model.getVars()}
            x = to_nlp_order(nlp, values)
        return SolveResult(
            x=x,
            claim=Claim.TIME_LIMIT if self._budget.ran_out else STATUS.claim(status),
            solver_status=status,
            iterations=int(model.getNTotalNodes()),
            primal_bound=finite_or_none(model.getPrimalbound()),
            dual_bound=finite_or_none(model.getDualbound()),
            gap=finite_or_none(model.getGap()),
        )


def watch(model: Any, budget: CpuBudget, each: Callable[[Any, float], None]) -> None:
    """At every solved node and new incumbent: `each(model, CPU s spent)`, then stop SCIP once the
    budget is spent (user + system time; see the module docstring)."""
    import pyscipopt

    events = pyscipopt.SCIP_EVENTTYPE.BESTSOLFOUND | pyscipopt.SCIP_EVENTTYPE.NODESOLVED

    class Watch(pyscipopt.Eventhdlr):
        def eventinit(self) -> None:
            self.model.catchEvent(events, self)

        def eventexit(self) -> None:
            self.model.dropEvent(events, self)

        def eventexec(self, event: Any) -> None:
            each(self.model, time.process_time() - budget.start)
            if budget.spent():
                self.model.interruptSolve()

    model.includeEventhdlr(Watch(), "aros-cpu-watch", "the run's CPU limit in user + system time")


def register_all(register: Any) -> None:
    register("scip", Scip)


__doc__ = module_doc(__doc__, Scip())
