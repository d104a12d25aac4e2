"""Where each solver's CPU goes: inside our callbacks (`eval_s`) or inside the solver (`solver_s`),
summed over a run's records, for the report page (docs/harness.md, issue 11)."""

from __future__ import annotations

from collections import defaultdict

from ..judge.record_view import Records, RecordView, views
from .cells import solver_order
from .format import EMPTY, fixed


def cpu_split(records: Records) -> list[dict]:
    """Per solver, over the records that have the split: solves, CPU in all, in our callbacks, in the
    solver, and the engines seen; a solver with no split (a .nl reader) gets None for the split."""
    groups: dict[str, list[RecordView]] = defaultdict(list)
    for record in views(records):
        if record.cpu_s is not None:
            groups[record.solver].append(record)
    rows = []
    for solver in solver_order(groups):
        group = groups[solver]
        split = [r for r in group if isinstance(r.get("eval_s"), int | float)]
        cpu = sum(r.cpu_s or 0.0 for r in group)
        evaluation = inside = share = None
        if split:
            evaluation = sum(float(r.get("eval_s")) for r in split)
            inside = sum(float(r.get("solver_s") or 0.0) for r in split)
            split_cpu = sum(r.cpu_s or 0.0 for r in split)
            share = evaluation / split_cpu if split_cpu > 0 else None
        rows.append(
            {
                "solver": solver,
                "solves": len(group),
                "cpu_s": cpu,
                "eval_s": evaluation,
                "solver_s": inside,
                "callback_share": share,
                "engines": sorted({str(r.get("engine")) for r in split if r.get("engine")}),
            }
        )
    return rows


def cpu_split_markdown(records: Records) -> str:
    lines = [
        "| Solver | solves | CPU (s) | in our callbacks (s) | inside the solver (s) | callbacks' share"
        " | engine |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for row in cpu_split(records):
        share = EMPTY if row["callback_share"] is None else f"{100 * row['callback_share']:.0f} %"
        engines = ", ".join(row["engines"]) or f"{EMPTY} (reads a .nl)"
        lines.append(
            f"| {row['solver']} | {row['solves']} | {row['cpu_s']:.3f} | {fixed(row['eval_s'], 3)} | "
            f"{fixed(row['solver_s'], 3)} | {share} | {engines} |"
        )
    return "\n".join(lines)
