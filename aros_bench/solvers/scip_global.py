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
- With the incumbent, the gap is the incumbent's (`incumbent_stop`): the event handler stops SCIP
  (claim converged) once its dual bound is within `gap` of the incumbent's objective while its
  own best point is no worse than the incumbent (+1e−6 relative), and SCIP's own limits/gap is a
  tenth of `gap`. SCIP's own best point can lie just outside our rows' tolerance and below the
  incumbent: on P1a in the ball, at SCIP's default feasibility tolerance, 1.0250467, 4e−5
  relative below it and 1.5e−3 mm off its position row. Its own gap of `gap` to that point ended
  the solve at a bound that left the verified 1.0250870 unproven (1.4e−4); the tenth still ends a
  solve whose better point is a real one.
- `ball = true` (with incumbent) hands SCIP the poly form inside the incumbent's ball: each
  joint's box narrowed to the postures whose objective is at most the incumbent's (+1e−6
  relative), and the sines' and cosines' bounds with it (nlp/poly_form.py, ball_at). No better
  posture lies outside, so SCIP's dual bound there, capped at that objective (base.whole_bound),
  bounds the whole Pa. Measured on P1a (docs/global.md): a proof within 1e−4 in 45.9 s of CPU
  against 85.3 s on the whole box.
- `bound_trace`: plugin `scip`'s event handler, which stops SCIP at its CPU limit in user + system
  time, also records (CPU seconds of the solve, primal, dual bound) at every new incumbent and
  every solved node, thinned (base.BoundTrace), so the report can say how long SCIP took to each
  gap.
- A Pb is skipped (‡): the poly form is of Pa only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from .base import (
    BALL,
    BoundTrace,
    Claim,
    Limits,
    Refused,
    SolveResult,
    searched,
    whole_bound,
)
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
OURS = {INCUMBENT.key, BALL.key}  # keys this plugin acts on itself: not SCIP parameters
GAP = "gap"  # plugin scip's option: SCIP's limits/gap
GAP_DEFAULT = next(option.default for option in SCIP_OPTIONS if option.key == GAP)
GAP_PARAMETER = PARAMETERS[GAP]
OWN_GAP_SHARE = 0.1  # with the incumbent, SCIP's own gap stops it at this share of the gap


@dataclass(frozen=True)
class IncumbentStop:
    """Stop once the dual bound reaches `bound` while the primal bound is at most `primal`."""

    bound: float
    primal: float

    def reached(self, primal: float | None, dual: float | None) -> bool:
        return primal is not None and dual is not None and primal <= self.primal and dual >= self.bound


def incumbent_stop(nlp: CompiledNLP, options: dict[str, Any]) -> tuple[IncumbentStop | None, float]:
    """(where the event handler stops SCIP, SCIP's own limits/gap): with the incumbent, its gap
    (module docstring); without it, no stop of ours and the gap as given."""
    gap = float(options.get(GAP, GAP_DEFAULT))
    ball = nlp.incumbent_ball
    if not options.get(INCUMBENT.key) or nlp.incumbent is None or ball is None:
        return None, gap
    # its own best point counts as the incumbent's up to the ball's cut (+1e−6 relative)
    return IncumbentStop(ball.objective - gap * abs(ball.objective), ball.cut), gap * OWN_GAP_SHARE


class ScipGlobal(Scip):
    name = "scip-global"
    family = "scip"
    form = "poly"
    table_order = 121
    paper_row = "— (global, on the lifted form: primal, dual bound, gap)"
    options = OptionSpec.declare(
        *SCIP_OPTIONS,
        INCUMBENT,
        BALL,
        probe=lambda key, value: None if key in OURS else probe(key, value),
        refused=SET_HERE,
        others="any SCIP parameter by its own name, e.g. `--option scip-global.limits/solutions=1`",
        owner="SCIP",
    )

    known_failures = MappingProxyType({})  # `scip`'s is of a Pb, which this row never reads

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        if nlp.polynomial is None:  # the trig model would be plugin `scip`'s (and a Pb, hours of it)
            raise Refused("scip-global takes the poly form of a Pa only")
        return super().solve(searched(nlp, options), options, limits)

    def configure(self, model: Any, nlp: CompiledNLP, options: dict[str, Any]) -> None:
        for key, value in options.items():
            if key not in OURS:
                model.setParam(PARAMETERS.get(key, key), value)
        self._stop, own_gap = incumbent_stop(nlp, options)
        self._proved = False
        if self._stop is not None and nlp.incumbent is not None:
            _offer(model, nlp, nlp.incumbent)
            model.setParam(GAP_PARAMETER, own_gap)
        self._trace = BoundTrace()
        watch(model, self._budget, self.on_event)

    def on_event(self, model: Any, spent_s: float) -> None:
        primal, dual = finite_or_none(model.getPrimalbound()), finite_or_none(model.getDualbound())
        self._trace.add(spent_s, primal, dual)
        if self._stop is not None and self._stop.reached(primal, dual):
            self._proved = True  # the incumbent is within the gap: see the module docstring
            model.interruptSolve()

    def result(self, model: Any, nlp: CompiledNLP) -> SolveResult:
        result = super().result(model, nlp)
        result.dual_bound = whole_bound(nlp, result.dual_bound)
        if self._proved and not self._budget.ran_out:
            result.claim = Claim.CONVERGED
            result.message = "stopped by the plugin: its bound is within the gap of the incumbent's objective"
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
