"""The shifted geometric mean of CPU time per solver, over the common instance set.

SGM = exp(mean over pairs of ln(t + s)) − s, over the (instance, start) pairs of report/pairs.py:
- t = the median `cpu_s` over a pair's repeats when the pair is solved (judge/record_view.py SOLVED_RULE:
  optimal and, for Pb, collision-free: the profiles' rule); a failure — any other status, or a solved pair
  without a CPU time — is charged at the pair's time limit: the largest `time_limit_s` that the
  compared solvers ran that pair under. Per-solver limits differ (configs/paper.toml gives SCIP 1 s
  on a Pb, everyone else 60 s); charging each failure at its own limit would let a solver that gives
  up fast look fast (SCIP solved none of the suite's 150 pairs and came out sixth). When no record
  of the pair carries `time_limit_s` (written before records schema 5), the failure is charged at
  the largest `time_limit_s` of the run, or, when no record of the run carries one, at the
  harness's default limit of 60 s; the caption says how many and at what.
- The common set: the pairs on which every solver of the comparison has a record that is not absent
  (not_installed, skipped; no record at all is absent too). The comparison is every solver with at
  least one record that is not absent; a solver absent on every pair (not installed here) is left
  out of it and named, or it would empty the common set.
- The shift s = SHIFT_S = 0.1 s. Our CPU times run from about 0.01 s (SLSQP on a Pa) to 60 s (the
  time limit), the paper's instances mostly under a second. The shift decides below which time a
  difference stops counting: times much smaller than s count as ≈ s, times much larger by their
  ratio. Mittelmann's benchmarks use s = 10 s for MILP runs of up to two hours (1/720 of the
  limit); s = 0.1 s is 1/600 of our 60 s limit. It damps the fastest solves, tens of ms, where
  our Python callbacks' overhead and the CPU clock's noise on a shared machine are of the same size
  as the differences (0.025 s against 0.05 s counts as 1.2×, not 2×), while a 0.1 s against a 1 s
  solve still counts as 5.5×. s = 1 s would make that 1.8×, and 0.1 s against 0.5 s 1.4×: the
  sub-second instances, most of ours, would hardly be ranked, and the SGM would be little more
  than a count of failures.
- Per solver also: the pairs solved in the common set, the common set's size, and, over every pair
  the solver has a record of that is not absent, how many it solved. "× best" = SGM / the lowest SGM.
`SGM`, a spec of report/spec.py, writes it in Markdown, CSV and LaTeX; its model is the records
with their `sgm_table`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..judge.record_view import Records, views
from .cells import highest_jobs, solver_order
from .format import EMPTY, fixed
from .pairs import PairKey, PairOutcome, outcomes, pair_sort_key, pairs_summary
from .spec import Block, TableSpec

if TYPE_CHECKING:  # pandas loads for the CSV only
    import pandas as pd

SHIFT_S = 0.1
DEFAULT_TIME_LIMIT_S = 60.0  # the harness's default limit (configs' time_limit_s, run --time-limit)
COLUMNS = (
    "Solver",
    "SGM CPU (s)",
    "× best",
    "Solved (common)",
    "Common pairs",
    "Solved (all)",
    "Pairs run",
)
CSV_COLUMNS = (
    "solver",
    "sgm_s",
    "relative",
    "compared",
    "solved_common",
    "common",
    "solved",
    "pairs_run",
    "charged_at_fallback",
    "shift_s",
)


@dataclass
class SgmRow:
    solver: str
    sgm_s: float | None  # None: the solver is not in the comparison, or the common set is empty
    relative: float | None
    compared: bool  # in the comparison (not absent on every pair)
    solved_common: int
    common: int
    solved: int
    pairs_run: int
    charged_at_fallback: int  # failures in the common set charged at the fallback limit


@dataclass
class SgmTable:
    rows: list[SgmRow]
    shift_s: float
    common: list[PairKey]
    left_out: list[str]  # solvers absent on every pair: not in the comparison
    fallback_s: float  # what a failure without time_limit_s is charged
    fallback_from_run: bool  # the run's largest time_limit_s (else the harness's default)
    fallback_count: int
    jobs: int
    pairs: list[PairKey] = field(default_factory=list)


def shifted_geometric_mean(times: list[float], shift: float = SHIFT_S) -> float:
    """exp(mean(ln(t + shift))) − shift; times ≥ 0, shift > 0."""
    if not shift > 0:
        raise ValueError(f"the shift must be positive, got {shift!r}")
    if not times:
        raise ValueError("no times")
    return math.exp(sum(math.log(t + shift) for t in times) / len(times)) - shift


def _fallback(records: Records) -> tuple[float, bool]:
    limits = [r.time_limit_s for r in views(records) if r.time_limit_s is not None]
    return (max(limits), True) if limits else (DEFAULT_TIME_LIMIT_S, False)


def charged_time(outcome: PairOutcome, pair_limit_s: float | None, fallback_s: float) -> tuple[float, bool]:
    """(the time a pair counts for, whether it was charged at the fallback limit)."""
    if outcome.solved and outcome.cpu_s is not None:
        return max(outcome.cpu_s, 0.0), False
    if pair_limit_s is not None:
        return pair_limit_s, False
    return fallback_s, True


def pair_limits(found: dict, compared: list[str], pairs: list[PairKey]) -> dict[PairKey, float | None]:
    """The time limit of each pair: the largest any compared solver ran it under (None if unknown)."""
    limits: dict[PairKey, float | None] = {}
    for pair in pairs:
        known = [found[(s, pair)].time_limit_s for s in compared if (s, pair) in found]
        known = [t for t in known if t is not None]
        limits[pair] = max(known) if known else None
    return limits


def sgm_table(records: list[dict], shift_s: float = SHIFT_S) -> SgmTable:
    """The SGM of every solver of the records over their common set (module docstring)."""
    found = outcomes(records)
    solvers = solver_order(solver for solver, _ in found)
    pairs = sorted({pair for _, pair in found}, key=pair_sort_key)
    run = {s: [o for (solver, _), o in found.items() if solver == s and not o.absent] for s in solvers}
    compared = [s for s in solvers if run[s]]
    common = [p for p in pairs if all((s, p) in found and not found[(s, p)].absent for s in compared)]
    fallback_s, from_run = _fallback(records)
    limit = pair_limits(found, compared, common)
    rows = []
    for solver in solvers:
        mine = [found[(solver, p)] for p in common] if solver in compared else []
        charged = [charged_time(o, limit[o.pair], fallback_s) for o in mine]
        rows.append(
            SgmRow(
                solver=solver,
                sgm_s=shifted_geometric_mean([t for t, _ in charged], shift_s) if charged else None,
                relative=None,
                compared=solver in compared,
                solved_common=sum(o.solved for o in mine),
                common=len(mine),
                solved=sum(o.solved for o in run[solver]),
                pairs_run=len(run[solver]),
                charged_at_fallback=sum(at_fallback for _, at_fallback in charged),
            )
        )
    values = [r.sgm_s for r in rows if r.sgm_s is not None]
    low = min(values, default=None)
    for row in rows:
        if row.sgm_s is not None and low is not None:
            row.relative = row.sgm_s / low if low > 0 else None
    left_out = [s for s in solvers if s not in compared]
    jobs = highest_jobs(records)
    used = sum(row.charged_at_fallback for row in rows)
    return SgmTable(rows, shift_s, common, left_out, fallback_s, from_run, used, jobs, pairs)


# ------------------------------------------------------------------------------------------ caption


def caption(records: list[dict], table: SgmTable) -> str:
    """Plain text: what the numbers are, over which pairs, with which shift, charged how."""
    text = (
        f"Shifted geometric mean of CPU time per solver, SGM = exp(mean ln(t + s)) − s with "
        f"s = {table.shift_s:g} s, over the common set, the pairs on which every solver compared has a "
        f"record that is not absent (not_installed, skipped): {len(table.common)} of the "
        f"{pairs_summary(records, table.pairs)}."
    )
    if table.left_out:
        text += f" Not compared (absent on every pair): {', '.join(table.left_out)}."
    if not table.common:
        text += " No pair has a record of every solver compared: no SGM."
    text += (
        " t = the median CPU over repeats of a solved pair (solved as in the profiles: optimal and, "
        "for Pb, collision-free between grid points, so a ° run is a failure); a failure is charged at "
        "the pair's time limit, the largest any compared solver ran it under (time_limit_s), so that a "
        "solver with a shorter limit does not gain by giving up early."
    )
    if table.fallback_count:
        source = (
            "the largest time_limit_s of the run"
            if table.fallback_from_run
            else "the harness's default limit, no record of the run carrying one"
        )
        text += (
            f" {table.fallback_count} failure{'s' * (table.fallback_count != 1)} of the common set had "
            f"no time_limit_s in any record of its pair (records before schema 5) and "
            f"{'are' if table.fallback_count != 1 else 'is'} charged at {table.fallback_s:g} s, {source}."
        )
    text += (
        f" The shift s = {table.shift_s:g} s: our times run from 0.01 s to the 60 s limit, most under "
        "a second; times well under s count as about equal (the fastest solves differ by our "
        "callbacks' overhead and the clock's noise), longer ones by their ratio — as Mittelmann's "
        "s = 10 s does for two-hour MILP runs. × best = SGM / the lowest SGM; Solved (common) of "
        "Common pairs; Solved (all) of Pairs run = every pair the solver has a record of that is "
        "not absent."
    )
    if table.jobs > 1:
        text += f" Timings under -j N > 1 are not comparable (these records: -j {table.jobs})."
    return text


# ------------------------------------------------------------------------------------------ rendering


def _texts(row: SgmRow) -> list[str]:
    return [
        row.solver,
        fixed(row.sgm_s, 3),
        fixed(row.relative, 2),
        str(row.solved_common) if row.compared else EMPTY,
        str(row.common) if row.compared else EMPTY,
        str(row.solved),
        str(row.pairs_run),
    ]


@dataclass(frozen=True)
class SgmModel:
    """What the SGM table is made of: the records (the caption counts their pairs) and their SGM."""

    records: list[dict]
    table: SgmTable


class SgmSpec(TableSpec[SgmModel]):
    label = "tab:aros-sgm"
    columns = COLUMNS
    tabular = "lrrrrrr"
    empty = "No records."

    def frame(self, model: SgmModel) -> pd.DataFrame:
        import pandas as pd

        rows = [{**vars(row), "shift_s": model.table.shift_s} for row in model.table.rows]
        return pd.DataFrame(rows, columns=list(CSV_COLUMNS))

    def caption(self, model: SgmModel) -> str:
        return "Shifted geometric mean of CPU time"

    def title(self, model: SgmModel) -> str:
        table = model.table
        return (
            f"**Shifted geometric mean of CPU time** (s = {table.shift_s:g} s, {len(table.common)} "
            "common pairs)."
        )

    def caption_tex(self, model: SgmModel) -> str:
        return rf"Shifted geometric mean of CPU time ($s = {model.table.shift_s:g}$\,s)"

    def notes(self, model: SgmModel) -> list[str]:
        return [caption(model.records, model.table)]

    def blocks(self, model: SgmModel) -> list[Block]:
        return [Block(None, [_texts(row) for row in model.table.rows])]


SGM = SgmSpec()


def csv(records: list[dict], shift_s: float = SHIFT_S) -> str:
    return render(records, "csv", shift_s)


def render(records: list[dict], fmt: str = "markdown", shift_s: float = SHIFT_S) -> str:
    """The SGM table as markdown, csv or latex."""
    return SGM.render(fmt, SgmModel(records, sgm_table(records, shift_s)))
