"""Table 3: the continuous-time view of Pb (docs/continuous.md §4), beside the paper's two.

For every Pb problem and solver, one row per grid the records hold: each fixed Δ (coarsest first)
and the adaptive loop. Columns: objective (marked as in Table 2), the solver's CPU, the checks'
CPU (dense check, scans, certificate), the rows the solver saw, collision-free on the dense check
(clearance 0) and certified (the model's clearances, proven on all of [0, 1]; "–" where not asked).
Start 0 only; CPU is the median over repeats. Problems that share a name but not a scene file
get rows of their own (`cells.distinguish_scenes`). Markdown and LaTeX print one block per problem;
CSV is the long table itself.
"""

from __future__ import annotations

import statistics
from collections import defaultdict

import pandas as pd

from ..judge.record_view import WITH_NUMBER, Records, RecordView, grid_label
from ..store.records import number_or_none
from .cells import MARKS, distinguish_scenes, solver_order
from .format import float_foot, float_head, latex_text

COLUMNS = ("Solver", "Grid", "Obj.", "CPU (s)", "Check (s)", "Rows", "Collision-free", "Certified")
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
    "rows",
    "collision_free",
    "certified",
    "certified_min_margin",
    "rounds",
)
NOTES = (
    "Grid: fixed Δ imposes the rows at the grid's instants; adaptive starts from the Δ shown and adds "
    "rows wherever the exchange method finds them needed (k rounds). CPU - the solver's calls "
    "(summed over rounds); Check - the dense check, the loop's scans and the certificate. "
    "Collision-free - no sphere inside an object at τ = j/1000 (clearance 0); Certified - every row "
    "with the model's clearances proven ≥ 1 − 1e−6 on all of [0, 1]; – not asked. "
    "Marks as in Table 2: ° optimal on its grid but colliding between grid points (dense check); "
    "* feasible, not converged (an adaptive loop that ran out of rounds); # local infeasibility; "
    "† no feasible solution; ‡ not available here (adaptive: also a scene whose continuous problem "
    "has no solution, the record says why)."
)


def _median(records: list[RecordView], key: str) -> float | None:
    values = [v for v in (number_or_none(r.get(key)) for r in records) if v is not None]
    return statistics.median(values) if values else None


def _grid_key(record: RecordView) -> tuple:
    return (record.grid == "adaptive", -(record.dt or 0.0))


def rows(records: Records) -> pd.DataFrame:
    """One row per (problem, solver, grid) of the Pb records, start 0; a problem name that two scene
    files share is told apart by its scene, as in Tables 1, 2 and 4."""
    groups: dict[tuple, list[RecordView]] = defaultdict(list)
    for record in distinguish_scenes(records):
        if record.part == "b" and record.start == 0 and record.unperturbed:
            groups[(record.problem, record.solver, record.grid, record.n_steps)].append(record)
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
                        "rows": first.get("rows_to_solver"),
                        "collision_free": first.get("collision_free"),
                        "certified": first.get("certified"),
                        "certified_min_margin": first.get("certified_min_margin"),
                        "rounds": first.get("rounds"),
                        "_kind": first.kind,
                    }
                )
    return pd.DataFrame(found, columns=[*CSV_COLUMNS, "_kind"])


def _yes_no(value) -> str:
    return "–" if value is None or pd.isna(value) else ("yes" if value else "no")


def _number(value, digits: int) -> str:
    return "" if value is None or pd.isna(value) else f"{value:.{digits}f}"


def _texts(row: pd.Series) -> list[str]:
    grid = grid_label(row["dt"], row["grid"])
    if row["grid"] == "adaptive" and not pd.isna(row["rounds"]):
        grid += f" ({int(row['rounds'])} rounds)"
    mark = MARKS[int(row["_kind"])]
    objective = _number(row["objective"], 6)
    obj = objective + mark if objective else mark
    return [
        str(row["solver"]),
        grid,
        obj,
        _number(row["cpu_s"], 3),
        _number(row["check_s"], 3),
        "" if pd.isna(row["rows"]) else str(int(row["rows"])),
        _yes_no(row["collision_free"]),
        _yes_no(row["certified"]),
    ]


def markdown(records: Records) -> str:
    from .tables import markdown_blocks

    table = rows(records)
    blocks = [
        (str(problem), [_texts(row) for _, row in block.iterrows()])
        for problem, block in table.groupby("problem", sort=False)
    ]
    title = "**Table 3.** Pb in continuous time: fixed grids and the adaptive exchange method (start 0)."
    return markdown_blocks(title, blocks, list(COLUMNS), NOTES, "No Pb records.")


def latex(records: Records) -> str:
    from .tables import LATEX  # the marks of Tables 1–2

    table = rows(records)
    out = [
        *float_head(
            "Pb in continuous time: fixed grids and the adaptive exchange method (start 0)", "tab:aros-table3"
        ),
        r"\begin{tabular}{llrrrrcc}",
        r"\toprule",
        " & ".join(latex_text(c) for c in COLUMNS) + r" \\",
    ]
    for problem, block in table.groupby("problem", sort=False):
        out += [r"\midrule", rf"\multicolumn{{8}}{{l}}{{\textit{{{latex_text(str(problem))}}}}} \\"]
        for _, row in block.iterrows():
            texts = [latex_text(t) for t in _texts(row)]
            mark = MARKS[int(row["_kind"])]
            if mark:
                plain = _texts(row)[2][: -len(mark)]
                texts[2] = plain + (LATEX.mark(mark) if plain else LATEX.symbol(mark))
            out.append(" & ".join(texts) + r" \\")
    out += float_foot(latex_text(NOTES))
    return "\n".join(out) + "\n"


def csv(records: Records) -> str:
    return rows(records).drop(columns="_kind").to_csv(index=False, lineterminator="\n")
