"""SCIP on the poly form of Pa (docs/global.md): plugin `scip-global`.

The same SCIP as plugin `scip` (pyscipopt reading the .nl; its time limit, clock, log and the
mapping of its point back by name are that plugin's), handed the lifted QCQP instead of the trig
model: 55 variables for a paper Pa, every one of them bounded (joint limits, the ranges of sin and
cos over them, [−1, 1] for rotation entries, the chain's reach for points), so SCIP's spatial
branch-and-bound relaxes bilinear terms in boxes it knows. The harness lifts the start and reads
θ back from the answer; the point is judged in the trig form like every other.

- `incumbent = true` gives SCIP the scene's verified reference posture (the best of 16 IPOPT
  starts, problems/*.toml [reference]) as a first solution, lifted: SCIP then spends its time on
  the bound. SCIP checks it against its own tolerances and may reject it.
- `bound_trace`: plugin `scip`'s event handler, which stops SCIP at its CPU limit in user + system
  time, also records (CPU seconds of the solve, primal, dual bound) at every new incumbent and
  every solved node, thinned (base.BoundTrace), so the report can say how long SCIP took to each
  gap.
- A Pb is skipped (‡): the poly form is of Pa only.
"""

from __future__ import annotations

import time
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from .base import BoundTrace, Limits, Refused, SolveResult
from .describe import module_doc
from .options import Option, OptionSpec
from .scip import OPTIONS as SCIP_OPTIONS
from .scip import PARAMETERS, SET_HERE, Scip, finite_or_none, probe, watch

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

INCUMBENT = Option(
    "incumbent",
    default=False,
    doc="start SCIP from the scene's verified reference posture (lifted), when it has one",
)
OURS = {INCUMBENT.key}  # keys this plugin acts on itself: not SCIP parameters


class ScipGlobal(Scip):
    name = "scip-global"
    family = "scip"
    form = "poly"
    table_order = 121
    paper_row = "— (global, on the lifted form: primal, dual bound, gap)"
    options = OptionSpec.declare(
        *SCIP_OPTIONS,
        INCUMBENT,
        probe=lambda key, value: None if key in OURS else probe(key, value),
        refused=SET_HERE,
        others="any SCIP parameter by its own name, e.g. `--option scip-global.limits/solutions=1`",
        owner="SCIP",
    )

    known_failures = MappingProxyType({})  # `scip`'s is of a Pb, which this row never reads

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        if nlp.polynomial is None:  # the trig model would be plugin `scip`'s (and a Pb, hours of it)
            raise Refused("scip-global takes the poly form of a Pa only")
        return super().solve(nlp, options, limits)

    def configure(self, model: Any, nlp: CompiledNLP, options: dict[str, Any]) -> None:
        for key, value in options.items():
            if key not in OURS:
                model.setParam(PARAMETERS.get(key, key), value)
        if options.get(INCUMBENT.key) and nlp.incumbent is not None:
            _offer(model, nlp, nlp.incumbent)
        self._trace = BoundTrace()
        watch(model, self._budget, self.on_event)

    def on_event(self, model: Any, spent_s: float) -> None:
        self._trace.add(spent_s, finite_or_none(model.getPrimalbound()), finite_or_none(model.getDualbound()))

    def result(self, model: Any, nlp: CompiledNLP) -> SolveResult:
        result = super().result(model, nlp)
        self._trace.add(time.process_time() - self._budget.start, result.primal_bound, result.dual_bound)
        result.bound_trace = self._trace.close()
        return result


def _offer(model: Any, nlp: CompiledNLP, x: Any) -> None:
    """A known point as SCIP's first solution (by the .col names; SCIP's auxiliary objective
    variable gets the objective's value)."""
    values = dict(zip(nlp.var_names, (float(v) for v in x), strict=True))
    solution = model.createSol()
    for var in model.getVars():
        name = var.name
        model.setSolVal(solution, var, values[name] if name in values else float(nlp.f(x)))
    model.addSol(solution, free=True)


def register_all(register: Any) -> None:
    register("scip-global", ScipGlobal)


__doc__ = module_doc(__doc__, ScipGlobal())
