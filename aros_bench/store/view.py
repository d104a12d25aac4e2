"""A record read once, typed: `StoredRecord` reads the keys every reader shares with the schema's
defaults for older records (a record without `grid` is on a fixed grid, one without `perturbation`
an unperturbed start, a missing key null), and `record_key` is a held record's resume key under
the same defaults. What a record *means* (its instance, label, cell kind, solved) is the
judgement's: judge/record_view.py builds on this.

Records stay dicts where they are written and re-serialised; a view is for reading.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Self

from ..models.feasibility import FEAS_TOL
from .records import joint_count, number_or_none, resume_key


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
class StoredRecord:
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
    plan_s: float | None  # older records: cpu_s on a fixed grid (the definition), else unknown
    judge_s: float | None  # older records: check_s on a fixed grid (all of it was judgement), else unknown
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
    def of(cls, record: dict[str, Any] | StoredRecord) -> Self:
        if isinstance(record, cls):
            return record
        if isinstance(record, StoredRecord):
            record = record.raw
        part = str(record.get("part"))
        m = record.get("M")
        x = record.get("x")
        copy = record.get("perturbation")
        sha = record.get("scene_sha256")
        scene_file = record.get("scene_file")
        tol = number_or_none(record.get("feas_tol"))
        grid = str(record.get("grid") or "fixed")  # the one default older records need
        cpu_s, plan_s, judge_s = (number_or_none(record.get(k)) for k in ("cpu_s", "plan_s", "judge_s"))
        if "plan_s" not in record and grid == "fixed":  # schema < 7: the split follows from the grid
            plan_s, judge_s = cpu_s, number_or_none(record.get("check_s"))
        return cls(
            raw=record,
            problem=str(record.get("problem")),
            part=part,
            dt=number_or_none(record.get("dt")) if part == "b" else None,
            n_steps=record.get("N_T"),
            grid=grid,
            solver=str(record.get("solver")),
            start=_whole(record.get("start")),
            repeat=_whole(record.get("repeat")),
            perturbation=None if copy is None else _whole(copy),
            status=str(record.get("status")),
            objective=number_or_none(record.get("objective")),
            cpu_s=cpu_s,
            plan_s=plan_s,
            judge_s=judge_s,
            time_limit_s=number_or_none(record.get("time_limit_s")),
            max_violation=number_or_none(record.get("max_violation")),
            feas_tol=FEAS_TOL if tol is None else tol,
            collision_free=_flag(record.get("collision_free")),
            certified=_flag(record.get("certified")),
            M=m if isinstance(m, int) and not isinstance(m, bool) else None,
            jobs=_whole(record.get("jobs"), 1),
            scene_sha256=None if sha is None else str(sha),
            scene_file=None if scene_file is None else str(scene_file),
            has_point=isinstance(x, list) and len(x) == joint_count(record),
        )

    def get(self, key: str, default: Any = None) -> Any:
        """A key no field types (rows_to_solver, check_s, the motion metrics, …), as recorded."""
        return self.raw.get(key, default)

    def with_problem(self, problem: str) -> Self:
        return replace(self, problem=problem)

    @property
    def fixed(self) -> bool:
        return self.grid == "fixed"

    @property
    def unperturbed(self) -> bool:
        return self.perturbation is None


def record_key(record: dict[str, Any]) -> tuple:
    """A held record's resume key (records.resume_key), its missing keys read with the defaults."""
    view = StoredRecord.of(record)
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
