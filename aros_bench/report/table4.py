"""Table 4: how far the verdicts of Tables 1–2 can be trusted (`table --table stats`, the report).

One block per instance (problem, Δ, grid), one row per solver: start 0 as Tables 1–2 show it, the
success rate over the K starts with its Wilson 95 % interval, how many starts reach the best known
objective, the median (IQR) CPU of the successful starts, and how many of the P perturbed copies of
start 0 agree with it — stable (≥ 7/8) or a coin-flip. The numbers are report/stats.py's; CSV is
its long table, with the columns docs/harness.md names (`TABLE4`, a spec of report/spec.py).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from ..judge.record_view import ABSENT, COLLIDES, FAILED, Records, RecordView, instance_label, views
from .cells import MARKS, CellId
from .format import EMPTY, fixed, missing, share, text_or_empty
from .spec import Block, RecordTable
from .stats import COIN_FLIP, COLUMNS, stats_rows

if TYPE_CHECKING:  # pandas loads with the statistics, not with the registry of tables
    import pandas as pd

HEADER = (
    "Solver",
    "Start 0",
    "Success [95 % CI]",
    "At best",
    "CPU median (IQR) s",
    "Perturbed agree",
    "Verdict",
)
TITLE = "Verdicts over K starts and P perturbed copies of start 0"
NOTES = (
    "Start 0 - the cell of Tables 1–2 (marks as there). Success - starts that are optimal (Pb: also "
    "collision-free) of the K starts, with the Wilson score interval at 95 %. At best - starts within "
    "1e−6 + 1e−6·|f*| of the best known objective f* of the instance (printed with it). CPU - median "
    "(interquartile range) over the successful starts. Perturbed agree - copies of start 0 moved by "
    "±1e−7 rad whose verdict equals start 0's (status class, cell mark and the objective a cell shows); "
    "stable when at least 7/8 agree, else a coin-flip. ‡ - every start absent (not installed, skipped)."
)


def _instance(row: pd.Series) -> str:
    dt = None if missing(row["dt"]) else float(row["dt"])
    return instance_label((str(row["problem"]), dt, str(row["grid"])))


def _blocks(frame: pd.DataFrame) -> Iterator[tuple[str, pd.DataFrame]]:
    for _, block in frame.groupby(["problem", "dt", "grid"], sort=False, dropna=False):
        best = block["best_objective"].iloc[0]
        shown = "none" if missing(best) else f"{best:.6f}"
        yield f"{_instance(block.iloc[0])} (f* = {shown})", block


def start0_text(row: pd.Series) -> str:
    """Start 0 as Tables 1–2 show it: its objective with the tables' mark (° collides, * feasible,
    # local infeasibility), or the mark alone (†, ‡)."""
    if missing(row["_start0_kind"]):
        return EMPTY
    kind, f = int(row["_start0_kind"]), row["start0_objective"]
    if kind in (FAILED, ABSENT) or missing(f):
        return MARKS[kind] or str(row["start0_status"])
    return f"{f:.6f}{MARKS[kind]}"


def texts(row: pd.Series) -> list[str]:
    """The printed cells of one row: solver, start 0, success, at best, CPU, stability, verdict."""
    if missing(row["successes"]):
        success = MARKS[ABSENT]
    else:
        low, high = row["success_low"], row["success_high"]
        success = f"{share(row['successes'], row['starts'])} [{low:.2f}, {high:.2f}]"
    cpu = fixed(row["cpu_median_s"], 3)
    cpu += "" if missing(row["cpu_iqr_s"]) else f" ({row['cpu_iqr_s']:.3f})"
    return [
        str(row["solver"]),
        start0_text(row),
        success,
        share(row["at_best"], row["starts"]),
        cpu,
        share(row["agreeing"], row["perturbed"]),
        text_or_empty(row["verdict"]),
    ]


class Table4Spec(RecordTable["pd.DataFrame"]):
    """The model is the records' `stats_rows`."""

    key = "stats"
    name = "Table 4"
    label = "tab:aros-table4"
    columns = HEADER
    tabular = "llllrll"
    empty = "No records."
    starts_refusal = "has every start already"

    def build(self, records: list[RecordView], starts: str) -> pd.DataFrame:
        return stats_rows(records)

    def frame(self, model: pd.DataFrame) -> pd.DataFrame:
        return model[list(COLUMNS)]

    def caption(self, model: pd.DataFrame) -> str:
        return TITLE

    def notes(self, model: pd.DataFrame) -> list[str]:
        return [NOTES]

    def blocks(self, model: pd.DataFrame) -> list[Block]:
        return [Block(title, [texts(row) for _, row in block.iterrows()]) for title, block in _blocks(model)]


TABLE4 = Table4Spec()


def coin_flips(records: Records, frame: pd.DataFrame | None = None) -> list[str]:
    """One line per verdict that is a coin-flip: instance, solver, start 0's status, agreement."""
    frame = stats_rows(records) if frame is None else frame
    lines = []
    for _, row in frame[frame["verdict"] == COIN_FLIP].iterrows():
        lines.append(
            f"{_instance(row)} {row['solver']}: start 0 {start0_text(row)} ({row['start0_status']}), "
            f"{int(row['agreeing'])}/{int(row['perturbed'])} perturbed copies agree"
        )
    return lines


def start0_status(row: pd.Series) -> str:
    """Start 0's status, with ° for a Pb that collides between grid points (EMPTY: no start 0)."""
    if missing(row["_start0_kind"]):
        return EMPTY
    return f"{row['start0_status']}{'°' if int(row['_start0_kind']) == COLLIDES else ''}"


def coin_flip_cells(records: Records) -> frozenset[CellId]:
    """(solver, problem, Δ) of the fixed-grid cells whose start-0 verdict is a coin-flip (the ?
    of Tables 1–2)."""
    records = views(records)
    if all(r.unperturbed for r in records):
        return frozenset()
    rows = stats_rows(records)
    flips = rows[(rows["verdict"] == COIN_FLIP) & (rows["grid"] == "fixed")]
    return frozenset(
        (row.solver, row.problem, None if row.dt is None or row.dt != row.dt else row.dt)
        for row in flips.itertuples(index=False)
    )


SUMMARY_COLUMNS = ["problem", "dt", "grid", "solver", "start 0", "success", "best", "at best", "stability"]


def run_summary(records: Records) -> list[dict]:
    """One line per solver × instance for `aros-bench run --starts K [--perturbed P]`: start 0's
    status, the successful starts, the solver's best objective (and which start found it), the
    starts at the best known objective and the perturbed copies agreeing (with the verdict)."""
    lines = []
    for _, row in stats_rows(records).iterrows():
        best = "" if missing(row["own_best_objective"]) else f"{row['own_best_objective']:.6f}"
        best += "" if missing(row["own_best_start"]) else f" (start {int(row['own_best_start'])})"
        stability = (
            ""
            if missing(row["agreeing"])
            else f"{int(row['agreeing'])}/{int(row['perturbed'])} {row['verdict']}"
        )
        success = "‡" if missing(row["successes"]) else f"{int(row['successes'])}/{int(row['starts'])}"
        at_best = "" if missing(row["at_best"]) else f"{int(row['at_best'])}/{int(row['starts'])}"
        lines.append(
            {
                "problem": row["problem"],
                "dt": None if missing(row["dt"]) else f"{row['dt']:g}",
                "grid": row["grid"],
                "solver": row["solver"],
                "start 0": start0_status(row),
                "success": success,
                "best": best or None,
                "at best": at_best or None,
                "stability": stability or None,
            }
        )
    return lines
