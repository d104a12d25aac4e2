"""`aros-bench regress`: re-run a config and compare with results/baseline.csv (docs/harness.md).

Rows are keyed on (problem, N_T, grid, solver); a baseline without `grid` is all fixed grids.
A worse status class, a changed M, or an objective that moved by more than 1e−6 + 1e−4·|f_ref|
(either way) fails; a better status class is an improvement; a baseline row that is now absent, or
a solver version that differs, is a warning.
Objectives are compared only where the baseline row and the run evaluated on the same engine
(`engine`, "c" or "sx"): the two round differently, and fragile solves reach other local optima
(issue 11); across engines a moved objective is a warning, a worse status class still fails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .. import packaged_or_given
from ..errors import UserError
from ..harness.status import CLASS_OF, CLASS_RANK
from ..store.files import write_text_atomic
from ..store.records import number_or_none

BASELINE_COLUMNS = [
    "problem",
    "dt",
    "N_T",
    "solver",
    "status_class",
    "status",
    "objective",
    "M",
    "solver_version",
    "engine",
    "grid",
]
OPTIONAL_COLUMNS = ("engine", "grid")  # baselines written before issues 11 and 12
ABS_TOL = 1e-6
REL_TOL = 1e-4


@dataclass
class Comparison:
    failures: list[dict] = field(default_factory=list)
    improvements: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    compared: int = 0


def baseline_rows(records: list[dict]) -> pd.DataFrame:
    """One row per (problem, N_T, grid, solver): start 0 (unperturbed), repeat 0."""
    rows = [
        {
            "problem": r["problem"],
            "dt": r["dt"],
            "N_T": r["N_T"],
            "solver": r["solver"],
            "status_class": CLASS_OF[r["status"]],
            "status": r["status"],
            "objective": r["objective"],
            "M": r["M"],
            "solver_version": r["solver_version"],
            "engine": r.get("engine"),
            "grid": r.get("grid") or "fixed",
        }
        for r in records
        if r["start"] == 0 and r["repeat"] == 0 and r.get("perturbation") is None
    ]
    frame = pd.DataFrame(rows, columns=BASELINE_COLUMNS)
    return frame.sort_values(["problem", "N_T", "grid", "solver"], na_position="first").reset_index(drop=True)


def write_baseline(frame: pd.DataFrame, path: Path) -> None:
    write_text_atomic(path, frame.to_csv(index=False))


def read_baseline(path: Path) -> pd.DataFrame:
    path = packaged_or_given(path)
    if not path.is_file():
        raise UserError(f"no baseline file {path} (make one with aros-bench regress --update)")
    try:
        frame = pd.read_csv(
            path,
            dtype={"solver_version": str, "status": str, "status_class": str, "engine": str, "grid": str},
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: not a baseline CSV: {exc}") from None
    missing = [c for c in BASELINE_COLUMNS if c not in frame.columns and c not in OPTIONAL_COLUMNS]
    if missing:
        raise UserError(f"{path}: missing column {missing[0]}")
    if frame.empty:
        raise UserError(f"{path}: no rows (make them with aros-bench regress --update)")
    if "grid" not in frame.columns:
        frame["grid"] = "fixed"
    frame["grid"] = frame["grid"].fillna("fixed")
    _check_rows(path, frame)
    return frame


def _check_rows(path: Path, frame: pd.DataFrame) -> None:
    """Every row must be comparable before anything is re-run: a bad one is named, line and column."""
    for line, row in zip(range(2, len(frame) + 2), frame.itertuples(index=False), strict=True):
        problems = []
        if row.status_class not in CLASS_RANK:
            problems.append(f"status_class {row.status_class!r}")
        if not _whole(row.M):
            problems.append(f"M {row.M!r}")
        if not (_whole(row.N_T) or _blank(row.N_T)):
            problems.append(f"N_T {row.N_T!r}")
        if not (_blank(row.objective) or number_or_none(row.objective) is not None):
            problems.append(f"objective {row.objective!r}")
        if problems:
            raise UserError(f"{path} line {line}: not a baseline row ({', '.join(problems)})")


def _blank(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _whole(value) -> bool:
    number = number_or_none(value) if not isinstance(value, str) else None
    return number is not None and number == int(number) and number >= 0


def _key(row) -> tuple:
    n = row["N_T"]
    grid = row.get("grid")
    return (
        row["problem"],
        None if number_or_none(n) is None else int(n),
        row["solver"],
        grid if isinstance(grid, str) and grid else "fixed",
    )


def _label(key: tuple) -> str:
    grid = " adaptive" if key[3] == "adaptive" else ""
    return f"{key[0]} N_T={key[1] if key[1] is not None else '-'}{grid} {key[2]}"


def _value(x):
    return None if isinstance(x, float) and number_or_none(x) is None else x


def compare(baseline: pd.DataFrame, current: pd.DataFrame) -> Comparison:
    result = Comparison()
    now = {_key(row): row for _, row in current.iterrows()}
    if len(now) < len(current):
        result.warnings.append(
            "several rows share a (problem, N_T, grid, solver) key — scene files with the same "
            "name? — and only the last of each is compared"
        )
    for _, ref in baseline.iterrows():
        key = _key(ref)
        label = _label(key)
        row = now.get(key)
        if row is None:
            result.warnings.append(f"{label}: in the baseline but not in this run")
            continue
        result.compared += 1
        if _value(ref["solver_version"]) != _value(row["solver_version"]):
            versions = f"{ref['solver_version']} → {row['solver_version']}"
            result.warnings.append(f"{label}: solver version {versions}")
        reasons = []
        if int(ref["M"]) != int(row["M"]):
            reasons.append(f"M {int(ref['M'])} → {int(row['M'])}")
        old_rank, new_rank = CLASS_RANK[ref["status_class"]], CLASS_RANK[row["status_class"]]
        if new_rank > old_rank:
            old = f"{ref['status']} ({ref['status_class']})"
            reasons.append(f"status {old} → {row['status']} ({row['status_class']})")
        elif new_rank < old_rank:
            result.improvements.append(f"{label}: {ref['status']} → {row['status']}")
        f_ref, f_new = _value(ref["objective"]), _value(row["objective"])
        engines = (_value(ref.get("engine")), _value(row.get("engine")))
        other_engine = None not in engines and engines[0] != engines[1]
        if new_rank == old_rank and f_ref is not None:
            moved = f_new is None or abs(f_new - f_ref) > ABS_TOL + REL_TOL * abs(f_ref)
            shown = "none" if f_new is None else f"{f_new:.9g}"
            if moved and other_engine:
                result.warnings.append(
                    f"{label}: objective {f_ref:.9g} → {shown} on another engine "
                    f"({engines[0]} → {engines[1]}): not compared"
                )
            elif moved:
                reasons.append(f"objective {f_ref:.9g} → {shown}")
        if reasons:
            result.failures.append(
                {
                    "row": label,
                    "baseline": ref["status"],
                    "now": row["status"],
                    "f_ref": f_ref,
                    "f_now": f_new,
                    "why": "; ".join(reasons),
                }
            )
    known = {_key(row) for _, row in baseline.iterrows()}
    for key in now:
        if key not in known:
            result.warnings.append(f"{_label(key)}: new, not in the baseline")
    return result


def failure_table(failures: list[dict]) -> str:
    lines = ["| row | baseline | now | f_ref | f_now | why |", "|---|---|---|---|---|---|"]
    for f in failures:
        f_ref = "" if f["f_ref"] is None else f"{f['f_ref']:.9g}"
        f_now = "" if f["f_now"] is None else f"{f['f_now']:.9g}"
        lines.append(f"| {f['row']} | {f['baseline']} | {f['now']} | {f_ref} | {f_now} | {f['why']} |")
    return "\n".join(lines)
