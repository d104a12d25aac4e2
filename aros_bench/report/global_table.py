"""How good the best known Pa is (docs/global.md): `aros-bench table RUN --table global`, and the
proofs Table 1's notes give.

Per Pa instance (problem and scene contents):
- the best verified objective (lowest objective at a point our own check found feasible) and the
  solver that found it;
- the best dual bound that no verified point of the run contradicts (judge/bound_claims.py: a
  contradicted bound is never shown as proven) and the solver that proved it;
- the gap (best objective − best bound) / |best objective|; the instance is *proven* when the gap
  is at most PROVEN_GAP (1e−4);
- for each global solver (a row that reports a dual bound), the time to a gap of 1e−2, 1e−3 and
  1e−4 by its own progress (`bound_trace`: CPU seconds of the solve), start 0 and repeat 0: until
  its dual bound was that close to the best verified objective (to its own best point where no
  point is verified: a solver's own best point may be one our checks refuse, just below the
  optimum, which would flatter its gap); — when it never got there, and the whole trace is left
  out when its final bound is contradicted.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..judge.bound_claims import best_verified, contradictions
from ..judge.record_view import RecordView
from ..solvers.base import relative_gap
from ..store.records import number_or_none
from .cells import distinguish_scenes, solver_order
from .format import EMPTY
from .spec import Block, RecordTable

if TYPE_CHECKING:
    import pandas as pd

PROVEN_GAP = 1e-4
GAP_TARGETS = (1e-2, 1e-3, 1e-4)
InstanceKey = tuple[str, str | None]  # (problem label, scene contents)


@dataclass(frozen=True)
class Proof:
    """What a run knows of one Pa's global optimum."""

    problem: str
    objective: float | None
    found_by: str | None
    bound: float | None
    proven_by: str | None

    @property
    def gap(self) -> float | None:
        return relative_gap(self.objective, self.bound)

    @property
    def proven(self) -> bool:
        return self.gap is not None and self.gap <= PROVEN_GAP


def _key(view: RecordView) -> InstanceKey:
    return (view.problem, view.scene_sha256)


def judged_pa(records: list[RecordView]) -> tuple[list[RecordView], set[int]]:
    """The Pa records (scenes told apart) and the ids of those whose dual bound is contradicted."""
    pa = [r for r in distinguish_scenes(records) if r.part == "a"]
    return pa, {id(c.record.raw) for c in contradictions(pa, pa)}


def proofs(records: list[RecordView]) -> dict[InstanceKey, Proof]:
    """Every Pa instance of the records with a verified point or a dual bound, in record order."""
    return _proofs(*judged_pa(records))


def _proofs(pa: list[RecordView], refuted: set[int]) -> dict[InstanceKey, Proof]:
    best = {(k[0][0], k[1]): v for k, v in best_verified(pa).items()}
    bounds: dict[InstanceKey, tuple[float, str]] = {}
    for view in pa:
        bound = number_or_none(view.get("dual_bound"))
        if bound is None or id(view.raw) in refuted:
            continue
        if _key(view) not in bounds or bound > bounds[_key(view)][0]:
            bounds[_key(view)] = (bound, view.solver)
    found = {}
    for key in dict.fromkeys(_key(v) for v in pa):
        objective, point = best.get(key, (None, None))
        bound, prover = bounds.get(key, (None, None))
        if objective is None and bound is None:
            continue
        found[key] = Proof(key[0], objective, point.solver if point else None, bound, prover)
    return found


def time_to_gap(trace: list | None, target: float, objective: float | None = None) -> float | None:
    """The first time (s) of a bound trace at which the dual bound is within `target` of
    `objective` (relative), or of the solver's own best point at that time without one."""
    for point in trace or []:
        t, primal, dual = (number_or_none(v) for v in point)
        gap = relative_gap(primal if objective is None else objective, dual)
        if t is not None and gap is not None and gap <= target:
            return t
    return None


def proof_note(found: dict[InstanceKey, Proof]) -> str | None:
    """Table 1's line on the Pa proven globally optimal within PROVEN_GAP (None when none is: the
    bounds that prove less are in `--table global`)."""
    parts = [
        f"{p.problem} (bound {p.bound:.6f} by {p.proven_by}, gap {p.gap:.1e})"
        for p in found.values()
        if p.proven and p.bound is not None and p.gap is not None
    ]
    if not parts:
        return None
    return (
        f"proven globally optimal within a gap of {PROVEN_GAP:g}: "
        + "; ".join(parts)
        + " (aros-bench table RUN --table global)"
    )


TARGETS_TEXT = " / ".join(f"{t:g}" for t in GAP_TARGETS)
COLUMNS = (
    "Problem",
    "Best objective",
    "Found by",
    "Best bound",
    "Proven by",
    "Gap",
    "Proven",
    f"s to gap {TARGETS_TEXT}",
)


@dataclass(frozen=True)
class GlobalModel:
    frame: pd.DataFrame  # one row per Pa instance; a column per (global solver, gap target)
    solvers: list[str]  # the global solvers with a trace, in the tables' order


class GlobalTableSpec(RecordTable[GlobalModel]):
    """One row per Pa instance, its best point, its best bound, and the solvers' times to each gap."""

    key = "global"
    name = "Global optima of Pa"
    label = "tab:aros-global"
    columns = COLUMNS
    tabular = "lrlrlrll"
    empty = "No Pa records with a verified point or a dual bound."
    empty_in_latex = True
    starts_refusal = "has every start already"

    def build(self, records: list[RecordView], starts: str) -> GlobalModel:
        import pandas as pd

        pa, refuted = judged_pa(records)  # once, for the proofs and the traces
        traced = [r for r in pa if r.get("bound_trace") is not None and r.start == 0 and r.repeat == 0]
        solvers = solver_order(dict.fromkeys(r.solver for r in traced))
        rows = []
        for key, proof in _proofs(pa, refuted).items():
            row: dict[str, object] = {
                "problem": proof.problem,
                "objective": proof.objective,
                "found_by": proof.found_by,
                "bound": proof.bound,
                "proven_by": proof.proven_by,
                "gap": proof.gap,
                "proven": proof.proven,
            }
            for solver in solvers:
                run = next((r for r in traced if _key(r) == key and r.solver == solver), None)
                trace = None if run is None or id(run.raw) in refuted else run.get("bound_trace")
                for target in GAP_TARGETS:
                    row[_time_column(solver, target)] = time_to_gap(trace, target, proof.objective)
            rows.append(row)
        return GlobalModel(pd.DataFrame(rows), solvers)

    def frame(self, model: GlobalModel) -> pd.DataFrame:
        return model.frame

    def caption(self, model: GlobalModel) -> str:
        return "Global optima of Pa: the best verified objective, the best uncontradicted bound, the gap"

    def title(self, model: GlobalModel) -> str:
        return f"**{self.name}.** {self.caption(model)} (docs/global.md)."

    def notes(self, model: GlobalModel) -> list[str]:
        return [
            "Best objective - lowest objective at a point our own check found feasible; Best bound - "
            "highest dual bound that no verified point of the run contradicts; Gap - (objective − "
            f"bound) / |objective|; Proven - gap ≤ {PROVEN_GAP:g}; s to gap - each global solver's "
            "own progress (start 0): CPU seconds of the solve until its dual bound was within each "
            f"target of the best objective (of its own best point where none is verified); {EMPTY} "
            "never reached"
        ]

    def blocks(self, model: GlobalModel) -> list[Block]:
        lines = []
        for _, row in model.frame.iterrows():
            times = [
                f"{solver} "
                + " / ".join(_number(row[_time_column(solver, t)], "{:.1f}") for t in GAP_TARGETS)
                for solver in model.solvers
            ]
            lines.append(
                [
                    str(row["problem"]),
                    _number(row["objective"], "{:.6f}"),
                    str(row["found_by"] or EMPTY),
                    _number(row["bound"], "{:.6f}"),
                    str(row["proven_by"] or EMPTY),
                    _number(row["gap"], "{:.1e}"),
                    "yes" if row["proven"] else "no",
                    "; ".join(times) or EMPTY,
                ]
            )
        return [Block(None, lines)]


def _times(row: pd.Series, solver: str) -> str:
    return " / ".join(_number(row[_time_column(solver, t)], "{:.1f}") for t in GAP_TARGETS)


def _time_column(solver: str, target: float) -> str:
    return f"{solver}_s_to_{target:g}"


def _number(value: object, pattern: str) -> str:
    found = number_or_none(value)
    return EMPTY if found is None else pattern.format(found)


GLOBAL = GlobalTableSpec()
