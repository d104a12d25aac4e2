"""`aros-bench compare RUN_A RUN_B`: what changed between two runs, per (instance, solver).

- Rows are keyed on (instance, solver), instance = (problem, Δ, grid) as in report/pairs.py, at
  start 0 with perturbation null; a row's status and objective are those of the repeat the tables
  would show (the first of the best cell kind), its CPU the median over repeats.
- Per row: the status class in A and in B (solved, feasible, failed, absent: judge/status.py) with
  the tables' mark (° a Pb optimal on its grid that collides between grid points, * feasible, #
  local infeasibility, † failed, ‡ absent: the same class can change its cell), the
  objectives as the tables show them and B − A, the CPU ratio B / A, and the rows present in only
  one run. An objective *moved* when both runs have one and |f_B − f_A| > 1e−6 + 1e−4·|f_A|,
  regress's tolerance (report/regress.py). A CPU ratio needs both CPU times, A's above zero.
- Order: the tables' (Pa, then Pb; problems in natural order; fixed Δ descending, then adaptive),
  then the tables' solver order (cells.solver_order).
- It is a diff, not a gate: the command exits 0 whatever changed; `summary` is its one line.
- `COMPARE`, a spec of report/spec.py, writes it: its model is the rows with the two runs' names.
"""

from __future__ import annotations

import statistics
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from ..judge.record_view import InstanceId
from .cells import MARKS, solver_order
from .format import EMPTY, fixed
from .pairs import PairOutcome, instance_sort_key, outcomes
from .spec import Block, TableSpec
from .tolerance import ABS_TOL, REL_TOL

if TYPE_CHECKING:  # pandas loads for the CSV only: the other formats and the comparison go without it
    import pandas as pd

COLUMNS = (
    "Problem",
    "Δ",
    "Grid",
    "Solver",
    "Class A",
    "Class B",
    "Obj. A",
    "Obj. B",
    "B − A",
    "CPU A (s)",
    "CPU B (s)",
    "CPU B/A",
    "Change",
)
CSV_COLUMNS = (
    "problem",
    "dt",
    "grid",
    "solver",
    "status_a",
    "status_b",
    "class_a",
    "class_b",
    "objective_a",
    "objective_b",
    "objective_diff",
    "cpu_a",
    "cpu_b",
    "cpu_ratio",
    "class_changed",
    "objective_moved",
    "only_in",
    "mark_a",
    "mark_b",
    "mark_changed",
)


@dataclass
class CompareRow:
    problem: str
    dt: float | None
    grid: str
    solver: str
    status_a: str | None  # None: no row in that run
    status_b: str | None
    class_a: str | None
    class_b: str | None
    objective_a: float | None
    objective_b: float | None
    objective_diff: float | None  # B − A
    cpu_a: float | None
    cpu_b: float | None
    cpu_ratio: float | None  # B / A
    class_changed: bool
    objective_moved: bool
    only_in: str | None  # "A" or "B": the row is in one run only
    mark_a: str | None = None  # the tables' mark of the cell ("" for a plain optimal one)
    mark_b: str | None = None
    mark_changed: bool = False  # same class, another cell (e.g. optimal → optimal but colliding °)

    def changes(self) -> str:
        if self.only_in:
            return f"only in {self.only_in}"
        mark = self.mark_changed and not self.class_changed
        found = ["class"] * self.class_changed + ["mark"] * mark + ["objective"] * self.objective_moved
        return ", ".join(found)


def moved(f_a: float | None, f_b: float | None) -> bool:
    """Both objectives there and apart by more than regress's tolerance, 1e−6 + 1e−4·|f_A|."""
    return f_a is not None and f_b is not None and abs(f_b - f_a) > ABS_TOL + REL_TOL * abs(f_a)


def _row(instance: InstanceId, solver: str, a: PairOutcome | None, b: PairOutcome | None) -> CompareRow:
    def cls(o: PairOutcome | None) -> str | None:
        return None if o is None else str(o.status_class)

    f_a = None if a is None else a.objective
    f_b = None if b is None else b.objective
    cpu_a = None if a is None else a.cpu_s
    cpu_b = None if b is None else b.cpu_s
    both = a is not None and b is not None
    return CompareRow(
        problem=instance[0],
        dt=instance[1],
        grid=instance[2],
        solver=solver,
        status_a=None if a is None else a.status,
        status_b=None if b is None else b.status,
        class_a=cls(a),
        class_b=cls(b),
        objective_a=f_a,
        objective_b=f_b,
        objective_diff=f_b - f_a if f_a is not None and f_b is not None else None,
        cpu_a=cpu_a,
        cpu_b=cpu_b,
        cpu_ratio=cpu_b / cpu_a if cpu_a is not None and cpu_b is not None and cpu_a > 0 else None,
        class_changed=both and cls(a) != cls(b),
        mark_a=None if a is None else MARKS[a.kind],
        mark_b=None if b is None else MARKS[b.kind],
        mark_changed=a is not None and b is not None and a.kind != b.kind,
        objective_moved=both and moved(f_a, f_b),
        only_in=None if both else ("A" if b is None else "B"),
    )


def compare_runs(records_a: list[dict], records_b: list[dict]) -> list[CompareRow]:
    """One row per (instance, solver) of either run (start 0, unperturbed), in the tables' order."""
    a = {(pair[0], solver): o for (solver, pair), o in outcomes(records_a, start=0).items()}
    b = {(pair[0], solver): o for (solver, pair), o in outcomes(records_b, start=0).items()}
    keys = set(a) | set(b)
    rank = {s: i for i, s in enumerate(solver_order(solver for _, solver in keys))}
    ordered = sorted(keys, key=lambda key: (instance_sort_key(key[0]), rank[key[1]]))
    return [
        _row(instance, solver, a.get((instance, solver)), b.get((instance, solver)))
        for instance, solver in ordered
    ]


def summary(rows: list[CompareRow]) -> str:
    """The one line: 48 cells compared: 2 changed class, 3 objectives moved, median CPU ratio 0.93
    (and the rows in one run only)."""
    both = [r for r in rows if r.only_in is None]
    ratios = [r.cpu_ratio for r in both if r.cpu_ratio is not None]
    median = f"{statistics.median(ratios):.2f}" if ratios else EMPTY
    changed = sum(r.class_changed for r in both)
    marks = sum(r.mark_changed and not r.class_changed for r in both)
    objectives = sum(r.objective_moved for r in both)
    text = (
        f"{len(both)} cell{'s' * (len(both) != 1)} compared: {changed} changed class, {marks} changed "
        f"mark, {objectives} "
        f"objective{'s' * (objectives != 1)} moved, median CPU ratio {median}"
    )
    only = [sum(r.only_in == side for r in rows) for side in ("A", "B")]
    if any(only):
        text += f"; {only[0]} only in A, {only[1]} only in B"
    return text


# ------------------------------------------------------------------------------------------ rendering


def _difference(value: float | None) -> str:
    return EMPTY if value is None else f"{value:+.3g}"


def _texts(row: CompareRow) -> list[str]:
    return [
        row.problem,
        EMPTY if row.dt is None else f"{row.dt:g}",
        row.grid,
        row.solver,
        EMPTY if row.class_a is None else f"{row.class_a}{row.mark_a or ''} ({row.status_a})",
        EMPTY if row.class_b is None else f"{row.class_b}{row.mark_b or ''} ({row.status_b})",
        fixed(row.objective_a, 6),
        fixed(row.objective_b, 6),
        _difference(row.objective_diff),
        fixed(row.cpu_a, 3),
        fixed(row.cpu_b, 3),
        fixed(row.cpu_ratio, 2),
        row.changes(),
    ]


NOTE = (
    "Start 0, perturbation null; CPU = the median over repeats; Obj. as the tables show it (a † or "
    "‡ cell has none); marks as in Tables 1–2. Change: class = the status class differs; mark = the "
    "same class in another cell (° appears or goes); objective = |f_B − f_A| > "
    "1e−6 + 1e−4·|f_A| (regress's tolerance); only in A/B = the row is in one run only."
)


def as_dicts(rows: list[CompareRow]) -> list[dict]:
    return [asdict(r) for r in rows]


@dataclass(frozen=True)
class Comparison:
    """What the compare table is made of: its rows, and the names of run A and run B."""

    rows: list[CompareRow]
    names: tuple[str, str] = ("A", "B")


class CompareSpec(TableSpec[Comparison]):
    name = "Compare"
    label = "tab:aros-compare"
    columns = COLUMNS
    tabular = "lrllllrrrrrrl"

    def frame(self, model: Comparison) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame(as_dicts(model.rows), columns=list(CSV_COLUMNS))

    def caption(self, model: Comparison) -> str:
        return f"Compare: A = {model.names[0]}, B = {model.names[1]}"

    def title(self, model: Comparison) -> str:
        return f"**{self.name}.** A = {model.names[0]}, B = {model.names[1]}: {summary(model.rows)}."

    def notes(self, model: Comparison) -> list[str]:
        return [NOTE]

    def notes_tex(self, model: Comparison) -> str:
        return self.tex(f"{summary(model.rows)}. {NOTE}")

    def blocks(self, model: Comparison) -> list[Block]:
        return [Block(None, [_texts(row) for row in model.rows])]


COMPARE = CompareSpec()


def render(rows: list[CompareRow], fmt: str = "markdown", names: tuple[str, str] = ("A", "B")) -> str:
    """The comparison as markdown, csv or latex."""
    return COMPARE.render(fmt, Comparison(rows, names))
