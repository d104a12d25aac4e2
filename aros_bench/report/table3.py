"""Table 3: the continuous-time view of Pb (docs/continuous.md §4), beside the paper's two.

For every Pb problem and solver, one row per grid the records hold: each fixed Δ (coarsest first)
and the adaptive loop. Columns: objective (marked as in Table 2), the solver's CPU, what planning
costs (plan_s: the solver and the method's own scans and certificates) and what our independent
judgement costs (judge_s), the rows the solver saw, collision-free on the dense check
(clearance 0) and certified (the model's clearances, proven on all of [0, 1]); format.EMPTY
(—) where not asked or not recorded.
Start 0 only; CPU is the median over repeats. Problems that share a name but not a scene file
get rows of their own (`cells.distinguish_scenes`). Markdown and LaTeX print one block per problem;
CSV is the long table itself (`TABLE3`, a spec of report/spec.py).
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from typing import TYPE_CHECKING

from ..judge.record_view import WITH_NUMBER, Records, RecordView, grid_label
from ..store.records import number_or_none
from .cells import MARKS, distinguish_scenes, solver_order
from .format import EMPTY, fixed, latex_mark, latex_symbol, missing, yes_no
from .spec import Block, RecordTable

if TYPE_CHECKING:  # pandas loads when the table is built, not with the registry of tables
    import pandas as pd

CAPTION = "Pb in continuous time: fixed grids and the adaptive exchange method (start 0)"
COLUMNS: tuple[str, ...] = ("Solver", "Grid", "Obj.", "CPU (s)", "Plan (s)", "Judge (s)", "Rows")
COLUMNS += ("Collision-free", "Certified")
CSV_COLUMNS = (
    "problem",
    "solver",
    "grid",
    "dt",
    "N_T",
    "status",
    "objective",
    "cpu_s",
    "check_s",
    "plan_s",
    "judge_s",
    "rows",
    "collision_free",
    "certified",
    "certified_min_margin",
    "rounds",
)
NOTES = (
    "Grid: fixed Δ imposes the rows at the grid's instants; adaptive starts from the Δ shown and adds "
    "rows wherever the exchange method finds them needed (k rounds). CPU - the solver's calls "
    "(summed over rounds); Plan - what a planner pays: CPU and the exchange method's own scans (and "
    "its certificates, in records made before it stopped on a clean scan; = CPU on a fixed grid); "
    "Judge - our independent judgement of the answer: every "
    "row re-checked, the dense check and the certificate (not part of planning). "
    "Collision-free - no sphere inside an object at τ = j/1000 (clearance 0); Certified - every row "
    "with the model's clearances proven ≥ 1 − 1e−6 on all of [0, 1]; "
    f"{EMPTY} not asked or not recorded. "
    "Marks as in Table 2: ° optimal on its grid but colliding between grid points (dense check); "
    "* feasible, not converged (a point that meets every row without a claim of convergence, e.g. an "
    "adaptive loop that ran out of rounds or a solver that ended FAILURE); # local infeasibility; "
    "† no feasible solution; ‡ not available here (adaptive: also a scene whose continuous problem "
    "has no solution, the record says why)."
)


def _median(records: list[RecordView], key: str) -> float | None:
    """The median over repeats of a typed field of the view if it has one, else of the raw key."""
    typed = key in RecordView.__dataclass_fields__
    values = [number_or_none(getattr(r, key) if typed else r.get(key)) for r in records]
    found = [v for v in values if v is not None]
    return statistics.median(found) if found else None


def _grid_key(record: RecordView) -> tuple:
    return (record.grid == "adaptive", -(record.dt or 0.0))


def rows(records: Records) -> pd.DataFrame:
    """One row per (problem, solver, grid) of the Pb records, start 0; a problem name that two scene
    files share is told apart by its scene, as in Tables 1, 2 and 4."""
    groups: dict[tuple, list[RecordView]] = defaultdict(list)
    for record in distinguish_scenes(records):
        if record.part == "b" and record.start == 0 and record.unperturbed:
            groups[(record.problem, record.solver, record.grid, record.n_steps)].append(record)
    import pandas as pd

    problems = sorted({k[0] for k in groups})
    solvers = solver_order({k[1] for k in groups})
    found = []
    for problem in problems:
        for solver in solvers:
            mine = [(key, group) for key, group in groups.items() if key[:2] == (problem, solver)]
            for (_, _, grid, n_steps), group in sorted(mine, key=lambda item: _grid_key(item[1][0])):
                first = min(group, key=lambda r: r.repeat)
                found.append(
                    {
                        "problem": problem,
                        "solver": solver,
                        "grid": grid,
                        "dt": first.get("dt"),
                        "N_T": n_steps,
                        "status": first.status,
                        "objective": first.verifiable_objective if first.kind in WITH_NUMBER else None,
                        "cpu_s": _median(group, "cpu_s"),
                        "check_s": _median(group, "check_s"),
                        "plan_s": _median(group, "plan_s"),
                        "judge_s": _median(group, "judge_s"),
                        "rows": first.get("rows_to_solver"),
                        "collision_free": first.get("collision_free"),
                        "certified": first.get("certified"),
                        "certified_min_margin": first.get("certified_min_margin"),
                        "rounds": first.get("rounds"),
                        "_kind": first.kind,
                    }
                )
    return pd.DataFrame(found, columns=[*CSV_COLUMNS, "_kind"])


def _texts(row: pd.Series) -> list[str]:
    grid = grid_label(row["dt"], row["grid"])
    if row["grid"] == "adaptive" and not missing(row["rounds"]):
        grid += f" ({int(row['rounds'])} rounds)"
    mark = MARKS[int(row["_kind"])]
    obj = mark if missing(row["objective"]) else fixed(row["objective"], 6) + mark
    return [
        str(row["solver"]),
        grid,
        obj or EMPTY,
        fixed(row["cpu_s"], 3),
        fixed(row["plan_s"], 3),
        fixed(row["judge_s"], 3),
        EMPTY if missing(row["rows"]) else str(int(row["rows"])),
        yes_no(row["collision_free"]),
        yes_no(row["certified"]),
    ]


OBJECTIVE = COLUMNS.index("Obj.")
MARKED = {mark for mark in MARKS.values() if mark}


class Table3Spec(RecordTable["pd.DataFrame"]):
    """The model is `rows(records)`."""

    key = "3"
    name = "Table 3"
    label = "tab:aros-table3"
    columns = COLUMNS
    tabular = "llrrrrrcc"
    empty = "No Pb records."
    starts_refusal = "shows start 0 only"

    def build(self, records: list[RecordView], starts: str) -> pd.DataFrame:
        return rows(records)

    def frame(self, model: pd.DataFrame) -> pd.DataFrame:
        return model.drop(columns="_kind")

    def caption(self, model: pd.DataFrame) -> str:
        return CAPTION

    def notes(self, model: pd.DataFrame) -> list[str]:
        return [NOTES]

    def blocks(self, model: pd.DataFrame) -> list[Block]:
        return [
            Block(str(problem), [_texts(row) for _, row in block.iterrows()])
            for problem, block in model.groupby("problem", sort=False)
        ]

    def latex_cells(self, texts: list[str]) -> list[str]:
        """The objective's mark as Tables 1–2 write it: raised after a number, a symbol alone."""
        cells = super().latex_cells(texts)
        shown = texts[OBJECTIVE]
        if shown[-1:] in MARKED:
            plain, mark = shown[:-1], shown[-1]
            cells[OBJECTIVE] = plain + (latex_mark(mark) if plain else latex_symbol(mark))
        return cells


TABLE3 = Table3Spec()
