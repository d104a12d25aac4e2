"""Verdict statistics per solver × instance (issue 13; `aros-bench table RUN --table stats`, Table 4).

An instance is (problem, Δ, grid); Pa has Δ None. Each start, and each perturbed copy of start 0,
is one outcome of report/pairs.py: its repeats taken together as Tables 1–2 take a cell's (the
first repeat of the best cell kind, the median CPU). From them:
- **Success** over the K unperturbed starts: an outcome is a success when it is optimal with a
  verifiable point and, for a Pb, collision-free on the dense check (the tables' bold rule). The
  rate k/K comes with the Wilson score interval at 95 % (z = 1.959964): for a share of few trials
  it neither collapses to a point at 0 or 1 nor leaves [0, 1], as the normal one does.
- **At best**: how many of the K starts succeed within 1e−6 + 1e−6·|f*| of f*, the best known
  objective: the lowest of any successful unperturbed record of that instance, over every solver,
  start and repeat (the tolerance and the f* of `table --starts best`).
- **CPU**: median and interquartile range (numpy's linear percentiles) over the successful starts;
  no IQR from a single one.
- **Stability** = the share of the P perturbed copies of start 0 (±1e−7 rad of seeded noise) whose
  verdict equals start 0's: the same status class, the same cell of Tables 1–2 (kind: optimal,
  optimal but colliding °, feasible *, local infeasibility #, failed †, absent ‡) and, where the
  cell shows an objective, the same objective within the tolerance above. A verdict is *stable*
  when stability ≥ 7/8, else a *coin-flip*; with P = 0 there is none.
A cell whose starts are all absent (not installed, skipped) has no rates: its status says why.
"""

from __future__ import annotations

import math
import statistics
from typing import TYPE_CHECKING

import numpy as np

from ..judge.record_view import InstanceId, Records, views
from .cells import distinguish_scenes, tie_tolerance, within_tie
from .pairs import PairOutcome, every_outcome, unperturbed

if TYPE_CHECKING:  # pandas loads when the statistics are asked for, not for Tables 1–2
    import pandas as pd

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile
STABLE_SHARE = 7 / 8
STABLE, COIN_FLIP = "stable", "coin-flip"
COLUMNS = (
    "problem",
    "dt",
    "grid",
    "solver",
    "starts",
    "successes",
    "success_rate",
    "success_low",
    "success_high",
    "at_best",
    "best_objective",
    "own_best_objective",
    "own_best_start",
    "cpu_median_s",
    "cpu_iqr_s",
    "perturbed",
    "agreeing",
    "stability",
    "verdict",
    "start0_status",
    "start0_objective",
)
HIDDEN = ("_start0_kind",)  # for the printed tables: start 0's cell kind


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial share (successes of trials > 0)."""
    share = successes / trials
    denominator = 1 + z * z / trials
    centre = (share + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(share * (1 - share) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact at the ends, not 1e-17 off
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def same_objective(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= tie_tolerance(b)


def agrees(copy: PairOutcome, start0: PairOutcome) -> bool:
    """A perturbed copy's verdict equals start 0's (see the module docstring)."""
    return (
        copy.status_class == start0.status_class
        and copy.kind == start0.kind
        and same_objective(copy.objective, start0.objective)
    )


def best_known(records: Records) -> dict[InstanceId, float]:
    """f* per instance: the lowest objective of any successful unperturbed record, over every
    solver, start and repeat (as `table --starts best` takes it)."""
    best: dict[InstanceId, float] = {}
    for record in distinguish_scenes(unperturbed(records)):
        f = record.verifiable_objective
        if record.solved and f is not None:
            best[record.instance] = min(f, best.get(record.instance, math.inf))
    return best


def _successes(row: dict, starts: list[PairOutcome], best: float | None) -> None:
    wins = [o for o in starts if o.solved and o.objective is not None]
    row["successes"] = len(wins)
    row["success_rate"] = len(wins) / len(starts)
    row["success_low"], row["success_high"] = wilson_interval(len(wins), len(starts))
    row["at_best"] = 0 if best is None else sum(within_tie(o.objective, best) for o in wins)
    if wins:
        own = min(wins, key=lambda o: (o.objective, o.start))
        row["own_best_objective"], row["own_best_start"] = own.objective, own.start
    cpus = [o.cpu_s for o in wins if o.cpu_s is not None]
    if cpus:
        row["cpu_median_s"] = statistics.median(cpus)
        if len(cpus) > 1:
            row["cpu_iqr_s"] = float(np.percentile(cpus, 75) - np.percentile(cpus, 25))


def _cell(solver: str, instance: InstanceId, mine: dict[tuple[int, int | None], PairOutcome], best) -> dict:
    starts = [o for (_, copy), o in sorted(mine.items(), key=lambda item: item[0][0]) if copy is None]
    copies = [o for (_, copy), o in sorted(mine.items(), key=lambda i: i[0][1] or 0) if copy is not None]
    start0 = mine.get((0, None))
    row: dict = dict.fromkeys((*COLUMNS, *HIDDEN))
    row.update(problem=instance[0], dt=instance[1], grid=instance[2], solver=solver, starts=len(starts))
    row.update(best_objective=best, perturbed=len(copies))
    if start0 is not None:
        row.update(start0_status=start0.status, start0_objective=start0.objective, _start0_kind=start0.kind)
    if starts and not all(o.absent for o in starts):
        _successes(row, starts, best)
    if copies and start0 is not None:
        row["agreeing"] = sum(agrees(copy, start0) for copy in copies)
        row["stability"] = row["agreeing"] / len(copies)
        row["verdict"] = STABLE if row["stability"] >= STABLE_SHARE else COIN_FLIP
    return row


def stats_rows(records: Records) -> pd.DataFrame:
    """One row per solver × instance, in the tables' order (columns: COLUMNS, then HIDDEN)."""
    import pandas as pd

    records = views(records)
    found = every_outcome(records)
    best = best_known(records)
    rows = [_cell(solver, instance, mine, best.get(instance)) for (solver, instance), mine in found.items()]
    frame = pd.DataFrame(rows, columns=[*COLUMNS, *HIDDEN])
    for column in ("starts", "successes", "at_best", "own_best_start", "perturbed", "agreeing", *HIDDEN):
        frame[column] = frame[column].astype("Int64")
    return frame
