"""What a stored record means, decided once (docs/harness.md §3). `RecordView` is a record read
with the schema's defaults (store/view.py `StoredRecord`) plus the judgement every table, profile,
statistic, compare and regress shares:

- `instance`: (problem, Δ, grid), Δ None for Pa and rounded to 12 digits for Pb;
- `label`: the instance as text ("P1a", "P1b Δ=0.1", "P1b adaptive from Δ=0.1"), and `name` the
  record itself ("P1b Δ=0.1 ipopt start 0 repeat 0");
- `kind`: the cell kind the record makes in a table (optimal, optimal but colliding, feasible, #,
  †, ‡);
- `solved`: what the profiles, the SGM, compare and Table 4 count as a success (SOLVED_RULE).
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from ..store.records import CLASS_OF, Status, StatusClass
from ..store.view import StoredRecord

InstanceId = tuple[str, float | None, str]  # (problem, Δ or None for Pa, grid)

# Cell kinds, best first.
OPTIMAL, COLLIDES, FEASIBLE, LOCAL_INFEASIBLE, FAILED, ABSENT = range(6)
WITH_NUMBER = (OPTIMAL, COLLIDES, FEASIBLE, LOCAL_INFEASIBLE)  # kinds that show an objective

SOLVED_RULE = (
    "solved = status optimal (converged, and feasible on the model's rows by our own check) and, for "
    "every Pb, collision-free on the dense check between grid points: a run optimal on its grid that "
    "collides (the tables' °) is a failure, and adaptive records (certified in continuous time) must "
    "be collision-free too; every other status is a failure"
)


def grid_label(dt: float, grid: str, sep: str = " ") -> str:
    """A Pb grid as text: Δ=0.1, or adaptive from Δ=0.1 (sep between the words)."""
    return f"Δ={dt:g}" if grid == "fixed" else f"{grid}{sep}from Δ={dt:g}"


def instance_label(instance: InstanceId, sep: str = " ") -> str:
    """The instance as text: P1a, P1b Δ=0.1, P1b adaptive from Δ=0.1 (sep between the parts)."""
    problem, dt, grid = instance
    return problem if dt is None else f"{problem}{sep}{grid_label(dt, grid, sep)}"


@dataclass(frozen=True)
class RecordView(StoredRecord):
    """One record, typed and judged."""

    @property
    def instance(self) -> InstanceId:
        return (self.problem, None if self.dt is None else round(self.dt, 12), self.grid)

    @property
    def robot_name(self) -> str:
        """The robot file's name; a record before schema 9 (without `robot`) is ARoS's."""
        return str(self.get("robot") or "aros")

    @property
    def label(self) -> str:
        return instance_label(self.instance)

    @property
    def name(self) -> str:
        """The record in a message: instance, solver, start (and copy), repeat."""
        copy = f" perturbation {self.perturbation}" if self.perturbation is not None else ""
        return f"{self.label} {self.solver} start {self.start}{copy} repeat {self.repeat}"

    @property
    def verifiable_objective(self) -> float | None:
        """The objective, only when the record holds the point it was computed at: a table never
        shows a number that cannot be re-checked."""
        return self.objective if self.has_point else None

    @property
    def feasible_point(self) -> bool:
        violation = self.max_violation
        return self.verifiable_objective is not None and violation is not None and violation <= self.feas_tol

    @property
    def kind(self) -> int:
        """The cell kind this record makes (docs/harness.md §3)."""
        has_objective = self.verifiable_objective is not None
        if self.status == Status.OPTIMAL and has_objective:
            return OPTIMAL if self.part != "b" or self.collision_free is True else COLLIDES
        if (self.status == Status.FEASIBLE and has_objective) or (
            self.status == Status.TIME_LIMIT and self.feasible_point
        ):
            return FEASIBLE
        if self.status == Status.LOCAL_INFEASIBILITY:
            return LOCAL_INFEASIBLE
        if CLASS_OF.get(self.status) == StatusClass.ABSENT:
            return ABSENT
        return FAILED

    @property
    def solved(self) -> bool:
        """SOLVED_RULE."""
        return self.kind == OPTIMAL


Records = Iterable[dict[str, Any] | StoredRecord]  # record dicts as read, or their views


def views(records: Records) -> list[RecordView]:
    return [RecordView.of(r) for r in records]


def shown_repeat(repeats: list[RecordView]) -> tuple[RecordView, float | None]:
    """What a table shows for one start's repeats: the first repeat of the best cell kind, and the
    median CPU of the repeats that have one (None when none has)."""
    chosen = min(repeats, key=lambda r: (r.kind, r.repeat))  # min is stable
    cpus = [r.cpu_s for r in repeats if r.cpu_s is not None]
    return chosen, statistics.median(cpus) if cpus else None
