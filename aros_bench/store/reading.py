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
from .records import RECORDS_JSONL, Status, record_key

N_JOINTS = 11
REQUIRED_TEXT = ("run_id", "problem", "scene", "scene_file", "scene_sha256", "solver")
OPTIONAL_TEXT = ("timestamp", "solver_version", "solver_status", "message")
OPTIONAL_NUMBERS = (
    "dt",
    "objective",
    "cpu_s",
    "wall_s",
    "build_s",
    "max_violation",
    "feas_tol",
    "dense_min_margin",
    "joint_excess",
    "primal_bound",
    "dual_bound",
    "gap",
)
COUNTS = ("n_vars", "M", "rows_to_solver", "repeat", "start")  # required whole numbers ≥ 0
OPTIONAL_COUNTS = ("N_T", "iterations", "jobs", "schema_version")
JOINT_LISTS = ("x", "theta_f", "start_x")
OPTIONAL_TABLES = ("evaluations", "dense_where", "provenance")
STATUSES = frozenset(Status)


class BadRecord(Exception):
    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _joint_list(value: Any) -> bool:
    return isinstance(value, list) and len(value) == N_JOINTS and all(_number(v) for v in value)


# (keys, may it be null?, test, what it must be)
RULES: tuple[tuple[tuple[str, ...], bool, Callable[[Any], bool], str], ...] = (
    (REQUIRED_TEXT, False, lambda v: isinstance(v, str), "a string"),
    (OPTIONAL_TEXT, True, lambda v: isinstance(v, str), "a string"),
    (("part",), False, lambda v: v in ("a", "b"), "'a' or 'b'"),
    (("status",), False, lambda v: v in STATUSES, "one of " + ", ".join(Status)),
    (OPTIONAL_NUMBERS, True, _number, "a finite number"),
    (COUNTS, False, _count, "a whole number ≥ 0"),
    (OPTIONAL_COUNTS, True, _count, "a whole number ≥ 0"),
    (JOINT_LISTS, True, _joint_list, f"{N_JOINTS} finite joint angles (rad)"),
    (("options",), False, lambda v: isinstance(v, dict), "a table of options"),
    (OPTIONAL_TABLES, True, lambda v: isinstance(v, dict), "a table"),
    (("collision_free",), True, lambda v: isinstance(v, bool), "true or false"),
)


def _check_values(data: dict) -> None:
    for keys, nullable, test, what in RULES:
        for key in keys:
            value = data.get(key)
            if (value is None and nullable) or (value is not None and test(value)):
                continue
            raise BadRecord(key, f"expected {what}{' or null' if nullable else ''}, got {value!r}")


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
