"""Verdict statistics per solver × instance (issue 13; `aros-bench table RUN --table stats`, Table 4).

An instance is (problem, Δ, grid); Pa has Δ None. From its records:
- **Starts.** The K unperturbed starts (`perturbation` null), each judged as Tables 1–2 judge a
  cell: by its first repeat of the best cell kind; its CPU is the median over its repeats. A start
  *succeeds* when its status is `optimal` with a verifiable point and, for Pb, it is collision-free
  on the dense check (the tables' bold rule).
- **Success rate** k/K with the Wilson score interval at 95 % (z = 1.959964): for a share of few
  trials it neither collapses to a point at 0 or 1 nor leaves [0, 1], as the normal one does.
- **At best**: how many of the K starts succeed within 1e−6 + 1e−6·|f*| of f*, the best known
  objective: the lowest of any successful unperturbed record of that instance, over every solver,
  start and repeat (the tolerance and the f* of `table --starts best`).
- **CPU**: median and interquartile range (numpy's linear percentiles) over the successful starts.
- **Stability** = the share of the P perturbed copies of start 0 (±1e−7 rad of seeded noise) whose
  status class and objective (same tolerance; both without a number counts as equal) equal start
  0's. A verdict is *stable* when stability ≥ 7/8, else a *coin-flip*; with P = 0 there is none.
A cell whose starts are all absent (not installed, skipped) has no rates: its status says why.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict

import numpy as np
import pandas as pd

from ..harness.status import CLASS_OF
from ..store.records import number_or_none
from .cells import (
    ABSENT,
    FAILED,
    MARKS,
    OPTIMAL,
    TIE_ABS,
    TIE_REL,
    record_kind,
    solver_order,
    verifiable_objective,
)

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile
STABLE_SHARE = 7 / 8
STABLE, COIN_FLIP = "stable", "coin-flip"
InstanceKey = tuple[str, float | None, str]  # (problem, Δ or None, grid)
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


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial share (successes of trials > 0)."""
    share = successes / trials
    denominator = 1 + z * z / trials
    centre = (share + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(share * (1 - share) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact at the ends, not 1e-17 off
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def succeeded(record: dict) -> bool:
    """Optimal with a verifiable point and, for a Pb, collision-free."""
    return record_kind(record) == OPTIMAL


def same_objective(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= TIE_ABS + TIE_REL * abs(b)


def instance_key(record: dict) -> InstanceKey:
    dt = number_or_none(record.get("dt")) if record.get("part") == "b" else None
    return str(record.get("problem")), None if dt is None else round(dt, 12), record.get("grid") or "fixed"


def _first_repeats(records: list[dict]) -> dict[tuple[int, int | None], list[dict]]:
    """(start, perturbation) → its records, the one a table shows first (best kind, then repeat)."""
    by_start: dict[tuple[int, int | None], list[dict]] = defaultdict(list)
    for record in records:
        by_start[(int(record.get("start") or 0), record.get("perturbation"))].append(record)
    return {
        k: sorted(v, key=lambda r: (record_kind(r), int(r.get("repeat") or 0))) for k, v in by_start.items()
    }


def best_known(records: list[dict]) -> dict[InstanceKey, float]:
    """f* per instance: the lowest objective of a successful unperturbed record."""
    best: dict[InstanceKey, float] = {}
    for record in records:
        if record.get("perturbation") is None and succeeded(record):
            f = float(record["objective"])
            key = instance_key(record)
            best[key] = min(f, best.get(key, math.inf))
    return best


def _median_cpu(repeats: list[dict]) -> float | None:
    cpus = [c for c in (number_or_none(r.get("cpu_s")) for r in repeats) if c is not None]
    return statistics.median(cpus) if cpus else None


def _cell(key: InstanceKey, solver: str, records: list[dict], best: float | None) -> dict:
    by_start = _first_repeats(records)
    starts = sorted(s for s, copy in by_start if copy is None)
    judged = [by_start[(s, None)][0] for s in starts]
    start0 = by_start.get((0, None), [None])[0]
    row: dict = dict.fromkeys((*COLUMNS, "_start0_mark"))
    row.update(problem=key[0], dt=key[1], grid=key[2], solver=solver, starts=len(starts))
    if start0 is not None:
        row["start0_status"] = start0.get("status")
        row["start0_objective"] = verifiable_objective(start0)
        row["_start0_mark"] = MARKS[record_kind(start0)]
    row["best_objective"] = best
    present = [r for r in judged if CLASS_OF.get(str(r.get("status"))) != "absent"]
    if not present:
        return row
    wins = [s for s, r in zip(starts, judged, strict=True) if succeeded(r)]
    row["successes"] = len(wins)
    row["success_rate"] = len(wins) / len(starts)
    row["success_low"], row["success_high"] = wilson_interval(len(wins), len(starts))
    objectives = {s: float(by_start[(s, None)][0]["objective"]) for s in wins}
    row["at_best"] = sum(
        best is not None and f <= best + TIE_ABS + TIE_REL * abs(best) for f in objectives.values()
    )
    if wins:
        own = min(wins, key=lambda s: (objectives[s], s))
        row["own_best_objective"], row["own_best_start"] = objectives[own], own
    cpus = [c for c in (_median_cpu(by_start[(s, None)]) for s in wins) if c is not None]
    if cpus:
        row["cpu_median_s"] = statistics.median(cpus)
        row["cpu_iqr_s"] = float(np.percentile(cpus, 75) - np.percentile(cpus, 25))
    copies = [by_start[(0, copy)][0] for copy in sorted(c for _, c in by_start if c is not None)]
    row["perturbed"] = len(copies)
    if copies and start0 is not None:
        row["agreeing"] = sum(agrees(copy, start0) for copy in copies)
        row["stability"] = row["agreeing"] / len(copies)
        row["verdict"] = STABLE if row["stability"] >= STABLE_SHARE else COIN_FLIP
    return row


def agrees(copy: dict, start0: dict) -> bool:
    """A perturbed copy's verdict equals start 0's: the same status class and objective."""
    same_class = CLASS_OF.get(str(copy.get("status"))) == CLASS_OF.get(str(start0.get("status")))
    return same_class and same_objective(verifiable_objective(copy), verifiable_objective(start0))


def _order(key: InstanceKey) -> tuple:
    problem, dt, grid = key
    digits = "".join(ch for ch in problem if ch.isdigit())
    return (dt is not None, problem[-1], int(digits or 0), problem, grid == "adaptive", -(dt or 0.0))


def stats_rows(records: list[dict]) -> pd.DataFrame:
    """One row per solver × instance, in the tables' order (columns: COLUMNS)."""
    groups: dict[InstanceKey, dict[str, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for record in records:
        groups[instance_key(record)][str(record.get("solver"))].append(record)
    best = best_known(records)
    found = [
        _cell(key, solver, groups[key][solver], best.get(key))
        for key in sorted(groups, key=_order)
        for solver in solver_order(groups[key])
    ]
    frame = pd.DataFrame(found, columns=[*COLUMNS, "_start0_mark"])
    for column in ("starts", "successes", "at_best", "own_best_start", "perturbed", "agreeing"):
        frame[column] = frame[column].astype("Int64")
    return frame


def instance_label(problem: str, dt: float | None, grid: str) -> str:
    if dt is None:
        return problem
    return f"{problem} Δ={dt:g}" + (" adaptive" if grid == "adaptive" else "")


def start0_text(row: pd.Series) -> str:
    """Start 0 as Tables 1–2 show it: its objective with the tables' mark (° collides, * feasible,
    # local infeasibility), or the mark alone (†, ‡)."""
    status = row["start0_status"]
    if status is None or pd.isna(status):
        return "–"
    f, mark = row["start0_objective"], str(row["_start0_mark"] or "")
    if f is None or pd.isna(f) or mark in (MARKS[FAILED], MARKS[ABSENT]):
        return mark or str(status)
    return f"{f:.6f}{mark}"


def _share(part, whole) -> str:
    return "" if pd.isna(part) or pd.isna(whole) else f"{int(part)}/{int(whole)}"


def texts(row: pd.Series) -> list[str]:
    """The printed cells of one row: solver, start 0, success, at best, CPU, stability, verdict."""
    if pd.isna(row["successes"]):
        success = MARKS[ABSENT]
    else:
        success = (
            f"{_share(row['successes'], row['starts'])} [{row['success_low']:.2f}, {row['success_high']:.2f}]"
        )
    cpu = "" if pd.isna(row["cpu_median_s"]) else f"{row['cpu_median_s']:.3f} ({row['cpu_iqr_s']:.3f})"
    stability = _share(row["agreeing"], row["perturbed"])
    verdict = "" if row["verdict"] is None or pd.isna(row["verdict"]) else str(row["verdict"])
    return [
        str(row["solver"]),
        start0_text(row),
        success,
        _share(row["at_best"], row["starts"]),
        cpu,
        stability,
        verdict,
    ]
