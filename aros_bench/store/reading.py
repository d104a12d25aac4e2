"""Reading records back: every line of records.jsonl is checked against the record's keys and
types, so that tables, `verify` and the report never work from a malformed record. A defect is one
UserError naming the file, the line and the key.

A line that is not JSON at all is what a crash leaves when it cuts a write short; it is skipped and
named (on stderr), never taken as a record. A key that a record does not carry reads as null (the
keys that every record has are required). Keys this version does not know are kept as they are.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import UserError
from .records import FORMS, GRIDS, RECORDS_JSONL, Status, joint_count
from .view import record_key

MAX_JOINTS = 64  # a record's posture lists one value per joint of its robot (ARoS: 11)
REQUIRED_TEXT = ("run_id", "problem", "scene", "scene_file", "scene_sha256", "solver")
OPTIONAL_TEXT = ("timestamp", "solver_version", "solver_status", "message", "engine", "robot", "robot_sha256")
OPTIONAL_NUMBERS = (
    "dt",
    "objective",
    "cpu_s",
    "wall_s",
    "build_s",
    "check_s",
    "plan_s",
    "judge_s",
    "eval_s",
    "solver_s",
    "max_violation",
    "feas_tol",
    "dense_min_margin",
    "joint_excess",
    "primal_bound",
    "dual_bound",
    "gap",
    "certified_min_margin",
    "straightness",
    "speed_peak_tau",
    "speed_skew",
    "jerk_cost",
    "time_limit_s",
)
COUNTS = ("n_vars", "M", "rows_to_solver", "repeat", "start")  # required whole numbers ≥ 0
OPTIONAL_COUNTS = ("N_T", "iterations", "jobs", "schema_version", "rounds", "rows_final")
JOINT_LISTS = ("x", "theta_f", "start_x")
STATUSES = frozenset(Status)


class BadRecord(Exception):
    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")


MAX_COUNT = 10**9  # rows, variables, repeats, starts, iterations: anything larger is not a record's


def _number(value: Any) -> bool:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return abs(value) < 1e308 if isinstance(value, int) else math.isfinite(value)


def _count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= MAX_COUNT


def _text(value: Any) -> bool:
    if not isinstance(value, str):
        return False
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:  # a lone surrogate: it could not be printed
        return False
    return True


def _where(value: Any) -> bool:
    return (
        isinstance(value, dict)
        and _number(value.get("tau"))
        and _count(value.get("sphere"))
        and _text(value.get("object"))
    )


def _working_row(value: Any) -> bool:
    return (
        isinstance(value, list)
        and len(value) == 3
        and _number(value[0])
        and _count(value[1])
        and _text(value[2])
    )


def _provenance(value: Any) -> bool:
    return isinstance(value, dict) and isinstance(value.get("packages", {}), dict)


def _flag(value: Any) -> bool:
    return isinstance(value, bool)


def _bound_trace(value: Any) -> bool:
    def point(p: Any) -> bool:
        return (
            isinstance(p, list)
            and len(p) == 3
            and _number(p[0])
            and all(v is None or _number(v) for v in p[1:])
        )

    return isinstance(value, list) and all(point(p) for p in value)


def _number_or_null(value: Any) -> bool:
    return value is None or _number(value)


def _joint_list(value: Any) -> bool:
    return isinstance(value, list) and 1 <= len(value) <= MAX_JOINTS and all(_number(v) for v in value)


# (keys, may it be null?, test, what it must be)
RULES: tuple[tuple[tuple[str, ...], bool, Callable[[Any], bool], str], ...] = (
    (REQUIRED_TEXT, False, _text, "a string"),
    (OPTIONAL_TEXT, True, _text, "a string"),
    (("part",), False, lambda v: v in ("a", "b"), "'a' or 'b'"),
    (("status",), False, lambda v: v in STATUSES, "one of " + ", ".join(Status)),
    (OPTIONAL_NUMBERS, True, _number, "a finite number"),
    (COUNTS, False, _count, "a whole number ≥ 0"),
    (OPTIONAL_COUNTS, True, _count, "a whole number ≥ 0"),
    (JOINT_LISTS, True, _joint_list, "finite joint values, one per joint (rad; mm for a slide)"),
    (("options",), False, lambda v: isinstance(v, dict), "a table of options"),
    (("evaluations",), True, lambda v: isinstance(v, dict), "a table"),
    (("dense_where", "certified_where"), True, _where, "a table {tau, sphere, object}"),
    (("provenance",), True, _provenance, "a table (packages a table)"),
    (
        ("collision_free", "certified", "bound_contradicted"),
        True,
        lambda v: isinstance(v, bool),
        "true or false",
    ),
    (("form",), True, lambda v: v in FORMS, "'trig' or 'poly'"),
    (("bound_trace",), True, _bound_trace, "[[s, primal or null, dual or null], …]"),
    (("grid",), True, lambda v: v in GRIDS, "'fixed' or 'adaptive'"),
    (
        ("working_set",),
        True,
        lambda v: isinstance(v, list) and all(_working_row(r) for r in v),
        "[[τ, sphere, object], …]",
    ),
    (("perturbation",), True, lambda v: _count(v) and v >= 1, "a copy number 1 … P"),
    (
        ("joint_excursion_rad",),
        True,
        lambda v: _joint_list(v) and all(e >= 0 for e in v),
        "excursions ≥ 0, one per joint",
    ),
    (("instants",), True, lambda v: isinstance(v, list) and all(_number(t) for t in v), "a list of instants"),
)


def _check_values(data: dict) -> None:
    for keys, nullable, test, what in RULES:
        for key in keys:
            value = data.get(key)
            if (value is None and nullable) or (value is not None and test(value)):
                continue
            shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
            raise BadRecord(key, f"expected {what}{' or null' if nullable else ''}, got {shown}")
    _check_joint_counts(data)
    _check_grid(data)


def _check_joint_counts(data: dict) -> None:
    """Every posture list holds one value per joint of the record's robot (ARoS's 11 before schema 9)."""
    count = joint_count(data)
    for key in (*JOINT_LISTS, "joint_excursion_rad"):
        value = data.get(key)
        if isinstance(value, list) and count is not None and len(value) != count:
            raise BadRecord(
                key, f"expected {count} joint values (as the record's other postures), got {len(value)}"
            )


def _check_grid(data: dict) -> None:
    """A Pb record's Δ must be a time step that gives its N_T; one with a point needs its θf."""
    if data["part"] != "b":
        return
    dt, n_steps = data.get("dt"), data.get("N_T")
    if dt is None or n_steps is None or not dt > 0 or not math.isclose(1.0 / dt, n_steps, rel_tol=1e-9):
        raise BadRecord("dt", f"a Pb record needs a time step Δ = 1/N_T, got dt {dt!r} and N_T {n_steps!r}")
    if data.get("x") is not None and data.get("theta_f") is None:
        raise BadRecord("theta_f", "a Pb record with a point needs the θf it moves to")


def warn_on_stderr(message: str) -> None:
    print(f"aros-bench: warning: {message}", file=sys.stderr)


def read_records(out_dir: Path, warn: Callable[[str], None] = warn_on_stderr) -> list[dict]:
    """The records of out_dir/records.jsonl ([] when there is none), each checked; a line that is not
    JSON (cut short by a crash) is skipped and named through `warn`."""
    path = Path(out_dir) / RECORDS_JSONL
    if not path.is_file():
        return []
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        try:
            data = json.loads(line)  # ±inf and NaN read as floats: the checks name them
        except json.JSONDecodeError:
            warn(f"{path} line {number}: not a whole JSON line (a crash cut it short?); skipped")
            continue
        except (ValueError, RecursionError) as exc:  # an integer of 4300+ digits, absurd nesting
            raise UserError(f"{path} line {number}: not a record ({type(exc).__name__})") from None
        if not isinstance(data, dict):
            raise UserError(f"{path} line {number}: expected a record (a JSON object), got {line[:40]!r}")
        try:
            _check_values(data)
        except BadRecord as exc:
            raise UserError(f"{path} line {number}: {exc}") from None
        records.append(data)
    return records


def read_run_records(run_dir: Path) -> list[dict]:
    """The records of a run directory named on the command line: UserError if there are none, or if
    two records share a resume key (two sweeps written into one directory)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise UserError(f"no run directory {run_dir}")
    records = read_records(run_dir)
    if not records:
        raise UserError(f"{run_dir} holds no records ({RECORDS_JSONL})")
    seen: dict[tuple, int] = {}
    for index, record in enumerate(records):
        key = record_key(record)
        if key in seen:
            first = records[seen[key]]
            raise UserError(
                f"{run_dir}: two records of {first['problem']} {first['solver']} start {first['start']} "
                f"repeat {first['repeat']} with the same options: the directory holds two sweeps "
                "(rerun into an empty --out, or use bench --resume to continue one)"
            )
        seen[key] = index
    return records
