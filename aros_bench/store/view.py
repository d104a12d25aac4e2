"""A record read once: `RecordView` types the keys every table, profile, statistic, compare and
regress reads, supplies the schema's defaults for older records (a record without `grid` is on a
fixed grid, one without `perturbation` an unperturbed start, a missing key null), and holds the
judgement they share (docs/harness.md §3):

- `instance`: (problem, Δ, grid), Δ None for Pa and rounded to 12 digits for Pb;
- `label`: the instance as text ("P1a", "P1b Δ=0.1", "P1b adaptive from Δ=0.1"), and `name` the
  record itself ("P1b Δ=0.1 ipopt start 0 repeat 0");
- `kind`: the cell kind the record makes in a table (optimal, optimal but colliding, feasible, #,
  †, ‡);
- `solved`: what the profiles, the SGM, compare and Table 4 count as a success (SOLVED_RULE).

Records stay dicts where they are written and re-serialised; a view is for reading.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from ..models.feasibility import FEAS_TOL
from .records import CLASS_OF, Status, StatusClass, number_or_none, resume_key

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
N_JOINTS = 11


def grid_label(dt: float, grid: str, sep: str = " ") -> str:
    """A Pb grid as text: Δ=0.1, or adaptive from Δ=0.1 (sep between the words)."""
    return f"Δ={dt:g}" if grid == "fixed" else f"{grid}{sep}from Δ={dt:g}"


def instance_label(instance: InstanceId, sep: str = " ") -> str:
    """The instance as text: P1a, P1b Δ=0.1, P1b adaptive from Δ=0.1 (sep between the parts)."""
    problem, dt, grid = instance
    return problem if dt is None else f"{problem}{sep}{grid_label(dt, grid, sep)}"


def _whole(value: object, default: int = 0) -> int:
    if isinstance(value, bool):
        return int(value)
    try:
        return int(value)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        return default


def _flag(value: object) -> bool | None:
    return value if isinstance(value, bool) else None


@dataclass(frozen=True)
class RecordView:
    """One record, typed; `raw` keeps the dict for the keys no table shares."""

    raw: dict[str, Any] = field(repr=False, compare=False)
    problem: str
    part: str
    dt: float | None  # Pb only; an adaptive record's starting grid
    n_steps: int | None
    grid: str
    solver: str
    start: int
    repeat: int
    perturbation: int | None
    status: str
    objective: float | None  # as recorded (see verifiable_objective)
    cpu_s: float | None
    time_limit_s: float | None
    max_violation: float | None
    feas_tol: float
    collision_free: bool | None
    certified: bool | None
    M: int | None
    jobs: int
    scene_sha256: str | None
    scene_file: str | None
    has_point: bool  # x holds the 11 joint angles the objective was computed at

    @classmethod
    def of(cls, record: dict[str, Any] | RecordView) -> RecordView:
        if isinstance(record, RecordView):
            return record
        part = str(record.get("part"))
        m = record.get("M")
        x = record.get("x")
        copy = record.get("perturbation")
        sha = record.get("scene_sha256")
        scene_file = record.get("scene_file")
        tol = number_or_none(record.get("feas_tol"))
        return cls(
            raw=record,
            problem=str(record.get("problem")),
            part=part,
            dt=number_or_none(record.get("dt")) if part == "b" else None,
            n_steps=record.get("N_T"),
            grid=str(record.get("grid") or "fixed"),  # the one default older records need
            solver=str(record.get("solver")),
            start=_whole(record.get("start")),
            repeat=_whole(record.get("repeat")),
            perturbation=None if copy is None else _whole(copy),
            status=str(record.get("status")),
            objective=number_or_none(record.get("objective")),
            cpu_s=number_or_none(record.get("cpu_s")),
            time_limit_s=number_or_none(record.get("time_limit_s")),
            max_violation=number_or_none(record.get("max_violation")),
            feas_tol=FEAS_TOL if tol is None else tol,
            collision_free=_flag(record.get("collision_free")),
            certified=_flag(record.get("certified")),
            M=m if isinstance(m, int) and not isinstance(m, bool) else None,
            jobs=_whole(record.get("jobs"), 1),
            scene_sha256=None if sha is None else str(sha),
            scene_file=None if scene_file is None else str(scene_file),
            has_point=isinstance(x, list) and len(x) == N_JOINTS,
        )

    def get(self, key: str, default: Any = None) -> Any:
        """A key no field types (rows_to_solver, check_s, the motion metrics, …), as recorded."""
        return self.raw.get(key, default)

    def with_problem(self, problem: str) -> RecordView:
        return replace(self, problem=problem)

    @property
    def fixed(self) -> bool:
        return self.grid == "fixed"

    @property
    def unperturbed(self) -> bool:
        return self.perturbation is None

    @property
    def instance(self) -> InstanceId:
        return (self.problem, None if self.dt is None else round(self.dt, 12), self.grid)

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


Records = Iterable[dict[str, Any] | RecordView]  # record dicts as read, or their views


def views(records: Records) -> list[RecordView]:
    return [RecordView.of(r) for r in records]


def record_key(record: dict[str, Any]) -> tuple:
    """A held record's resume key (records.resume_key), its missing keys read with the defaults."""
    view = RecordView.of(record)
    return resume_key(
        scene_sha256=record["scene_sha256"],
        part=record["part"],
        n_steps=view.n_steps,
        grid=view.grid,
        solver=record["solver"],
        options=record["options"],
        start=record["start"],
        perturbation=view.perturbation,
        repeat=record["repeat"],
    )
