"""The table model behind Tables 1 and 2 (Costa e Silva et al. 2011): records → cells.

Table 1 is Pa (part "a"): one row per solver, one column per Pa problem (natural order: P1a, P2a,
…), with M in its header. Table 2 is Pb: one column per (problem, Δ), problems in natural order and
Δ descending (0.1, 0.05, 0.025). How cells read is report/paper_tables.py's job; what they hold is here:
- Kinds follow docs/harness.md: optimal → a number; a Pb optimal on its grid whose dense check is not
  collision-free (or missing) → a number marked °; feasible, or time_limit with a feasible point
  (max_violation ≤ feas_tol, objective not null) → *; local_infeasibility → # (with the objective
  when there is one); every other failed status → †; absent (not_installed, skipped) or no record → ‡.
- Repeats: the cell takes the status and objective of the first repeat (by `repeat`) with the best
  cell kind (optimal, optimal-but-colliding, feasible, #, †, ‡ — best first) and the median CPU over
  all repeats that report one.
- Bold: per column, the lowest objective among optimal cells (Pb: also collision-free); every cell
  within 1e-6 + 1e-6·|f| of it is bold too (the paper calls 4.579811 and 4.579814 "the same solution").
- starts="first" uses start 0 only. starts="best" shows each solver's best verified start per
  instance — best cell kind first, then lowest objective, then lowest start index — with the count
  k/n: k of the solver's n starts (each start judged as above) are optimal (Pb: collision-free)
  within 1e-6 + 1e-6·|f*| of the best known f*, the lowest objective of any optimal (Pb: also
  collision-free) record of that instance, over all solvers, starts and repeats.
- Coin-flips: given the (solver, problem, Δ) whose start-0 verdict is not stable over its perturbed
  copies (report/stats.py, Table 4's rule), a cell that shows start 0 of one of them is marked `?`
  after its other marks (`coin_flip`), so that a reader never takes a coin-flip for a fact.
- `cells()` is the tidy form: one row per (table, solver, problem, dt) cell with the columns
  CSV_COLUMNS — the shown objective at full precision, the median CPU, the mark, whether it is bold,
  the start shown, the repeats behind it and (starts="best") the start counts.
"""

from __future__ import annotations

import math
import re
from collections import Counter, defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..judge.record_view import (
    ABSENT,
    COLLIDES,
    FAILED,
    FEASIBLE,
    LOCAL_INFEASIBLE,
    OPTIMAL,
    WITH_NUMBER,
    Records,
    RecordView,
    shown_repeat,
    views,
)
from ..solvers.registry import table_order

if TYPE_CHECKING:  # pandas loads for the tidy CSV form only, not for every table
    import pandas as pd


def __getattr__(name: str) -> tuple[str, ...]:
    """SOLVER_ORDER: the rows with a declared place, in the order the plugins declare
    (Solver.table_order, read through the registry when asked: a plugin registered later has its
    place too)."""
    if name == "SOLVER_ORDER":
        return table_order()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


STARTS = ("first", "best")
TABLES = (1, 2)
CSV_COLUMNS = (
    "table",
    "solver",
    "problem",
    "dt",
    "M",
    "status",
    "objective",
    "cpu_s",
    "mark",
    "best",
    "start",
    "repeats",
    "starts_run",
    "starts_at_best",
    "coin_flip",
)
COIN_FLIP_MARK = "?"
TIE_ABS = 1e-6
TIE_REL = 1e-6

# The cell kinds (judge/record_view.py, best first) as a table marks them.
MARKS = {OPTIMAL: "", COLLIDES: "°", FEASIBLE: "*", LOCAL_INFEASIBLE: "#", FAILED: "†", ABSENT: "‡"}


# --------------------------------------------------------------------------------------------- model


@dataclass(frozen=True)
class Column:
    table: int
    problem: str
    dt: float | None
    M: int | None

    def header(self, delta: str = "Δ") -> str:
        parts = [self.problem]
        if self.dt is not None:
            parts.append(f"{delta}={self.dt:g}")
        if self.M is not None:
            parts.append(f"(M={self.M})")
        return " ".join(parts)


@dataclass
class Cell:
    solver: str
    column: Column
    kind: int
    status: str | None  # of the repeat shown; None when there is no record
    objective: float | None  # the objective shown (None for †, ‡ and a bare #)
    cpu_s: float | None  # median over repeats
    start: int | None
    repeats: int
    starts_run: int | None = None
    starts_at_best: int | None = None
    best: bool = False
    coin_flip: bool = False  # shows start 0, whose verdict its perturbed copies do not share

    @property
    def mark(self) -> str:
        return MARKS[self.kind]

    @property
    def has_number(self) -> bool:
        return self.kind in WITH_NUMBER and self.objective is not None

    @property
    def eligible(self) -> bool:
        """May be bold: optimal (Pb: collision-free) with an objective."""
        return self.kind == OPTIMAL and self.objective is not None

    @property
    def shown_if_eligible(self) -> float | None:
        """The objective when the cell may be bold, else None."""
        return self.objective if self.eligible else None


@dataclass
class CellGrid:
    """Table 1 or Table 2 as cells: a row per solver, a column per problem (and Δ)."""

    number: int
    starts: str
    solvers: list[str]
    columns: list[Column]
    cells: dict[tuple[str, Column], Cell]
    jobs: int  # the largest `jobs` among the records behind the table
    robots: tuple[str, ...] = ("aros",)  # the robots of its records (a record before schema 8: ARoS)

    def cell(self, solver: str, column: Column) -> Cell:
        return self.cells[(solver, column)]


# ------------------------------------------------------------------------------------------- helpers


def highest_jobs(records: Records) -> int:
    """The largest -j among the records (1 when none says): timings under -j > 1 are flagged."""
    return max((r.jobs for r in views(records)), default=1)


def tie_tolerance(f: float) -> float:
    """How far from f another objective is still the same solution: 1e-6 + 1e-6·|f|."""
    return TIE_ABS + TIE_REL * abs(f)


def within_tie(value: float | None, best: float) -> bool:
    """Is value (None: no eligible value) the same solution as the best, within the tie tolerance?"""
    return value is not None and value <= best + tie_tolerance(best)


def _natural(text: str) -> list:
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", text)]


def solver_order(solvers: Iterable[str]) -> list[str]:
    """The paper's row order for the solvers whose plugins declare a place, then the others
    alphabetically."""
    rank = {name: i for i, name in enumerate(table_order())}
    return sorted(set(solvers), key=lambda s: (rank.get(s, len(rank)), s))


def _aggregate(solver: str, column: Column, repeats: list[RecordView]) -> Cell:
    """One start's repeats → one cell: the first repeat of the best kind, the median CPU."""
    chosen, cpu_s = shown_repeat(repeats)
    kind = chosen.kind
    return Cell(
        solver=solver,
        column=column,
        kind=kind,
        status=chosen.status,
        objective=chosen.verifiable_objective if kind in WITH_NUMBER else None,
        cpu_s=cpu_s,
        start=chosen.start,
        repeats=len(repeats),
    )


def check_request(table: int | str | None, starts: str) -> int | None:
    """The table number asked for (None = both); ValueError for anything else."""
    if table is not None:
        try:
            table = int(table)
        except (TypeError, ValueError):
            table = 0
        if table not in TABLES:
            raise ValueError("table must be 1, 2, 3 or None (1 and 2)")
    if starts not in STARTS:
        raise ValueError(f"unknown starts {starts!r}: use first or best")
    return table


# ------------------------------------------------------------------------------------------ building


def distinguish_scenes(records: Records) -> list[RecordView]:
    """Records whose problem name is shared by different scene files (e.g. a packaged P1 and a
    variant of it that keeps the name) get the file's name in their problem label, so they are
    never merged into one column."""
    records = views(records)
    files: dict[str, set] = defaultdict(set)
    for record in records:
        files[record.problem].add(record.scene_sha256)
    shared = {name for name, digests in files.items() if len(digests) > 1}
    if not shared:
        return records
    relabelled = []
    for record in records:
        if record.problem in shared:
            stem = Path(str(record.scene_file)).name
            digest = str(record.scene_sha256)[:8]
            record = record.with_problem(f"{record.problem} ({stem} {digest})")
        relabelled.append(record)
    return relabelled


def paper_records(records: Records) -> list[RecordView]:
    """What Tables 1–2 are made of: fixed grids (a record without `grid` is fixed) and unperturbed
    starts (perturbed copies of start 0 feed the stability statistic only)."""
    return [r for r in views(records) if r.fixed and r.unperturbed]


CellId = tuple[str, str, float | None]  # (solver, problem, Δ): a column's cell of one solver


def build_tables(
    records: Records, starts: str = "first", coin_flips: frozenset[CellId] = frozenset()
) -> dict[int, CellGrid]:
    """Tables 1 and 2 as cells (see the module docstring for the rules)."""
    check_request(None, starts)
    records = distinguish_scenes(paper_records(records))
    parts = {1: "a", 2: "b"}
    tables = {}
    for number, part in parts.items():
        chosen = [r for r in records if r.part == part]
        if starts == "first":
            chosen = [r for r in chosen if r.start == 0]
        tables[number] = _build(number, chosen, starts)
        for (solver, column), cell in tables[number].cells.items():
            cell.coin_flip = cell.start == 0 and (solver, column.problem, column.dt) in coin_flips
    return tables


def _build(number: int, records: list[RecordView], starts: str) -> CellGrid:
    groups: dict[tuple, dict[int, list[RecordView]]] = defaultdict(lambda: defaultdict(list))
    ms: dict[tuple, Counter] = defaultdict(Counter)
    best_known: dict[tuple, float] = {}
    for record in records:
        problem, dt, _ = record.instance  # Tables 1–2 hold fixed grids only
        instance = (record.part, problem, dt)
        groups[(record.solver, instance)][record.start].append(record)
        if record.M is not None:
            ms[instance][record.M] += 1
        else:
            ms[instance].update(())
        f = record.verifiable_objective
        if record.kind == OPTIMAL and f is not None:  # an OPTIMAL kind has an objective
            best_known[instance] = min(f, best_known.get(instance, math.inf))

    def column_order(instance: tuple) -> tuple:
        _, problem, dt = instance
        return (_natural(problem), -(math.inf if dt is None else dt))

    instances = sorted(ms, key=column_order)
    columns = {
        inst: Column(number, inst[1], inst[2], ms[inst].most_common(1)[0][0] if ms[inst] else None)
        for inst in instances
    }
    solvers = solver_order(solver for solver, _ in groups)

    cells = {}
    for solver in solvers:
        for instance in instances:
            column = columns[instance]
            by_start = groups.get((solver, instance))
            if not by_start:
                cells[(solver, column)] = Cell(solver, column, ABSENT, None, None, None, None, 0)
                continue
            per_start = [_aggregate(solver, column, by_start[s]) for s in sorted(by_start)]
            cell = min(
                per_start,
                key=lambda c: (c.kind, math.inf if c.objective is None else c.objective, c.start),
            )
            if starts == "best":
                f_star = best_known.get(instance)
                cell.starts_run = len(per_start)
                cell.starts_at_best = sum(
                    f_star is not None and within_tie(c.shown_if_eligible, f_star) for c in per_start
                )
            cells[(solver, column)] = cell

    for column in columns.values():
        mine = [c for (_, col), c in cells.items() if col == column]
        values = [c.shown_if_eligible for c in mine if c.shown_if_eligible is not None]
        if values:
            low = min(values)
            for c in mine:
                c.best = within_tie(c.shown_if_eligible, low)

    jobs = highest_jobs(records)
    robots = tuple(sorted({r.robot_name for r in records})) or ("aros",)
    return CellGrid(number, starts, solvers, list(columns.values()), cells, jobs, robots)


def cells(
    records: Records,
    starts: str = "first",
    table: int | None = None,
    coin_flips: frozenset[CellId] = frozenset(),
) -> pd.DataFrame:
    """The tidy form: one row per (table, solver, problem, dt) cell, columns CSV_COLUMNS."""
    table = check_request(table, starts)
    rows = [
        {
            "table": number,
            "solver": solver,
            "problem": column.problem,
            "dt": column.dt,
            "M": column.M,
            **{key: getattr(built.cell(solver, column), key) for key in CSV_COLUMNS[5:]},
        }
        for number, built in build_tables(records, starts, coin_flips).items()
        if table is None or number == table
        for solver in built.solvers
        for column in built.columns
    ]
    import pandas as pd

    frame = pd.DataFrame(rows, columns=list(CSV_COLUMNS))
    ints = {k: "Int64" for k in ("table", "M", "start", "repeats", "starts_run", "starts_at_best")}
    floats = dict.fromkeys(("dt", "objective", "cpu_s"), "float64")
    return frame.astype({**ints, **floats, "best": bool, "coin_flip": bool})
