"""`aros-bench regress`: re-run a config and compare with results/baseline.csv (docs/harness.md).

Rows are keyed on (problem, N_T, grid, solver); a baseline without `grid` is all fixed grids.
What is exact on any machine is compared always: M, rows_to_solver and n_vars. A row is `pinned`
when its solve was shown stable (report/pinning.py: the same class and objective under perturbed
copies of its start and under other OpenBLAS kernels): then a worse status class or an objective
that moved by more than 1e−6 + 1e−4·|f_ref| (either way) fails. An unpinned row (a coin-flip) keeps
only the set of status classes it was seen in (`status_class` "solved|failed"): it fails when its
class is worse than every class of the set, and its objective is not compared; `why` says why.
A better status class is an improvement; a baseline row that is now absent, or a solver version
that differs, is a warning. Objectives are compared only where the baseline row and the run
evaluated on the same engine (`engine`, "c" or "sx"): the two round differently, and fragile solves
reach other local optima (issue 11); across engines a moved objective is a warning, a worse status
class still fails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .. import packaged_or_given
from ..errors import UserError
from ..judge.record_view import RecordView, views
from ..judge.status import CLASS_OF, CLASS_RANK, StatusClass
from ..store.files import write_text_atomic
from ..store.records import number_or_none
from .format import EMPTY
from .tolerance import ABS_TOL, REL_TOL

BASELINE_COLUMNS = [
    "problem",
    "dt",
    "N_T",
    "solver",
    "status_class",
    "status",
    "objective",
    "M",
    "rows_to_solver",
    "n_vars",
    "solver_version",
    "engine",
    "grid",
    "pinned",
    "why",
]
# absent from baselines written before issues 11, 12 and 21 (read as: unknown, fixed, pinned)
OPTIONAL_COLUMNS = ("engine", "grid", "rows_to_solver", "n_vars", "pinned", "why")
EXACT_COLUMNS = ("M", "rows_to_solver", "n_vars")  # the same on every machine
CLASS_SEPARATOR = "|"


@dataclass
class Comparison:
    failures: list[dict] = field(default_factory=list)
    improvements: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    compared: int = 0


def baseline_rows(records: Iterable[dict | RecordView]) -> pd.DataFrame:
    """One row per (problem, N_T, grid, solver): start 0 (unperturbed), repeat 0; `pinned` and
    `why` blank (report/pinning.py fills them)."""
    rows = [
        {
            "problem": r.problem,
            "dt": r.get("dt"),
            "N_T": r.n_steps,
            "solver": r.solver,
            "status_class": CLASS_OF[r.status],
            "status": r.status,
            "objective": r.get("objective"),
            "M": r.get("M"),
            "rows_to_solver": r.get("rows_to_solver"),
            "n_vars": r.get("n_vars"),
            "solver_version": r.get("solver_version"),
            "engine": r.get("engine"),
            "grid": r.grid,
            "pinned": None,
            "why": None,
        }
        for r in views(records)
        if r.start == 0 and r.repeat == 0 and r.unperturbed
    ]
    frame = pd.DataFrame(rows, columns=BASELINE_COLUMNS)
    return frame.sort_values(["problem", "N_T", "grid", "solver"], na_position="first").reset_index(drop=True)


def write_baseline(frame: pd.DataFrame, path: Path) -> None:
    frame = frame.astype({column: "Int64" for column in EXACT_COLUMNS if column in frame.columns})
    write_text_atomic(path, frame.to_csv(index=False))


def read_baseline(path: Path) -> pd.DataFrame:
    path = packaged_or_given(path)
    if not path.is_file():
        raise UserError(f"no baseline file {path} (make one with aros-bench regress --update)")
    try:
        frame = pd.read_csv(
            path,
            dtype={
                "solver_version": str,
                "status": str,
                "status_class": str,
                "engine": str,
                "grid": str,
                "pinned": str,
                "why": str,
            },
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: not a baseline CSV: {exc}") from None
    missing = [c for c in BASELINE_COLUMNS if c not in frame.columns and c not in OPTIONAL_COLUMNS]
    if missing:
        raise UserError(f"{path}: missing column {missing[0]}")
    if frame.empty:
        raise UserError(f"{path}: no rows (make them with aros-bench regress --update)")
    for column in OPTIONAL_COLUMNS:
        if column not in frame.columns:
            frame[column] = None
    frame["grid"] = frame["grid"].fillna("fixed")
    _check_rows(path, frame)
    frame["pinned"] = [_pinned(value) for value in frame["pinned"]]
    return frame


def classes_of(text: str) -> list[str]:
    """The classes of a baseline cell: one ("solved") or, unpinned, a set ("solved|failed")."""
    return [part.strip() for part in str(text).split(CLASS_SEPARATOR)]


def _pinned(value) -> bool:
    """Blank (a baseline before issue 21) reads as pinned: its objectives were all compared."""
    if isinstance(value, str):
        return value.strip().lower() == "true"
    return _blank(value) or bool(value)


def _check_rows(path: Path, frame: pd.DataFrame) -> None:
    """Every row must be comparable before anything is re-run: a bad one is named, line and column."""
    for line, row in zip(range(2, len(frame) + 2), frame.itertuples(index=False), strict=True):
        problems = []
        if not all(c in CLASS_RANK for c in classes_of(row.status_class)):
            problems.append(f"status_class {row.status_class!r}")
        if not _whole(row.M):
            problems.append(f"M {row.M!r}")
        for name in ("rows_to_solver", "n_vars", "N_T"):
            value = getattr(row, name)
            if not (_whole(value) or _blank(value)):
                problems.append(f"{name} {value!r}")
        if not (_blank(row.objective) or number_or_none(row.objective) is not None):
            problems.append(f"objective {row.objective!r}")
        if not (_blank(row.pinned) or str(row.pinned).strip().lower() in ("true", "false")):
            problems.append(f"pinned {row.pinned!r} (true or false)")
        elif str(row.pinned).strip().lower() == "false" and _blank(row.why):
            problems.append("pinned false without a why")
        if str(row.pinned).strip().lower() == "true" and CLASS_SEPARATOR in str(row.status_class):
            problems.append(f"pinned with several classes {row.status_class!r}")
        if problems:
            raise UserError(f"{path} line {line}: not a baseline row ({', '.join(problems)})")


def _blank(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA


def _whole(value) -> bool:
    number = number_or_none(value) if not isinstance(value, str) else None
    return number is not None and number == int(number) and number >= 0


def _with_grid(frame: pd.DataFrame) -> pd.DataFrame:
    """A frame of rows written before grids existed is on fixed grids."""
    return frame if "grid" in frame.columns else frame.assign(grid="fixed")


def row_key(row) -> tuple:
    """(problem, N_T, solver, grid) of a baseline row or a record's view."""
    if isinstance(row, RecordView):
        return (row.problem, row.n_steps, row.solver, row.grid)
    n, grid = row["N_T"], row["grid"]  # read_baseline, baseline_rows and compare fill the grid
    return (
        row["problem"],
        None if number_or_none(n) is None else int(n),
        row["solver"],
        grid if isinstance(grid, str) and grid else "fixed",
    )


def row_label(key: tuple) -> str:
    grid = " adaptive" if key[3] == "adaptive" else ""
    return f"{key[0]} N_T={key[1] if key[1] is not None else '-'}{grid} {key[2]}"


def _value(x):
    return None if _blank(x) or (isinstance(x, float) and number_or_none(x) is None) else x


def moved(f_ref: float | None, f_new: float | None) -> bool:
    """Whether an objective moved beyond the regress tolerance (None against a number moved)."""
    if f_ref is None or f_new is None:
        return (f_ref is None) != (f_new is None)
    return abs(f_new - f_ref) > ABS_TOL + REL_TOL * abs(f_ref)


def compare(baseline: pd.DataFrame, current: pd.DataFrame, kernel: str | None = None) -> Comparison:
    """The run's rows against the baseline's; `kernel` (the OpenBLAS kernel the run used) is named
    in every failure's row."""
    result = Comparison()
    baseline, current = _with_grid(baseline), _with_grid(current)
    now = {row_key(row): row for _, row in current.iterrows()}
    if len(now) < len(current):
        result.warnings.append(
            "several rows share a (problem, N_T, grid, solver) key — scene files with the same "
            "name? — and only the last of each is compared"
        )
    for _, ref in baseline.iterrows():
        key = row_key(ref)
        label = row_label(key) + (f" [{kernel}]" if kernel else "")
        row = now.get(key)
        if row is None:
            result.warnings.append(f"{label}: in the baseline but not in this run")
            continue
        result.compared += 1
        if _value(ref["solver_version"]) != _value(row["solver_version"]):
            versions = f"{ref['solver_version']} → {row['solver_version']}"
            result.warnings.append(f"{label}: solver version {versions}")
        reasons = _exact_changes(ref, row)
        pinned = _pinned(ref.get("pinned"))
        ranks = [CLASS_RANK[StatusClass(c)] for c in classes_of(ref["status_class"])]
        new_rank = CLASS_RANK[row["status_class"]]
        if new_rank > max(ranks):
            seen = ref["status_class"] if pinned else f"any of {ref['status_class']}"
            reasons.append(f"status {ref['status']} ({seen}) → {row['status']} ({row['status_class']})")
        elif new_rank < min(ranks):
            result.improvements.append(f"{label}: {ref['status']} → {row['status']}")
        if pinned and new_rank == ranks[0]:
            reasons += _objective_change(ref, row, label, result)
        if reasons:
            result.failures.append(
                {
                    "row": label,
                    "baseline": ref["status"],
                    "now": row["status"],
                    "f_ref": _value(ref["objective"]),
                    "f_now": _value(row["objective"]),
                    "why": "; ".join(reasons),
                }
            )
    known = {row_key(row) for _, row in baseline.iterrows()}
    for key in now:
        if key not in known:
            result.warnings.append(f"{row_label(key)}: new, not in the baseline")
    return result


def _exact_changes(ref, row) -> list[str]:
    """M always; rows_to_solver and n_vars where the baseline has them."""
    changes = []
    for column in EXACT_COLUMNS:
        old, new = _value(ref.get(column)), _value(row.get(column))
        if old is not None and (new is None or int(old) != int(new)):
            changes.append(f"{column} {int(old)} → {'none' if new is None else int(new)}")
    return changes


def _objective_change(ref, row, label: str, result: Comparison) -> list[str]:
    f_ref, f_new = _value(ref["objective"]), _value(row["objective"])
    if f_ref is None or not moved(f_ref, f_new):
        return []
    shown = "none" if f_new is None else f"{f_new:.9g}"
    engines = (_value(ref.get("engine")), _value(row.get("engine")))
    if None not in engines and engines[0] != engines[1]:
        result.warnings.append(
            f"{label}: objective {f_ref:.9g} → {shown} on another engine "
            f"({engines[0]} → {engines[1]}): not compared"
        )
        return []
    return [f"objective {f_ref:.9g} → {shown}"]


def failure_table(failures: list[dict]) -> str:
    lines = ["| row | baseline | now | f_ref | f_now | why |", "|---|---|---|---|---|---|"]
    for f in failures:
        f_ref = EMPTY if f["f_ref"] is None else f"{f['f_ref']:.9g}"
        f_now = EMPTY if f["f_now"] is None else f"{f['f_now']:.9g}"
        lines.append(f"| {f['row']} | {f['baseline']} | {f['now']} | {f_ref} | {f_now} | {f['why']} |")
    return "\n".join(lines)
