"""A record's structure recomputed from its scene, for `aros-bench verify`: the schema version,
M, rows_to_solver and n_vars of the instance, the adaptive loop's counts (continuous/exchange.py and
solve.py's solve_adaptive say what holds) and the deterministic start point (nlp/prepared.py)."""

from __future__ import annotations

import math

import numpy as np

from ..models.margins import JOINT_HIGH, JOINT_LOW, RowKey, margins_at, object_names
from ..nlp.prepared import Prepared, full_x, job_start, prepared_for
from ..problem.instance import Instance
from ..store.records import SCHEMA_VERSION
from .record_view import RecordView

START_TOL = 1e-12  # start points are recomputed by the same code: only rounding may differ
TAU_TOL = 1e-12


def schema_problem(record: dict) -> str | None:
    """Why the record's schema_version is not one this version reads (None: it is)."""
    version = record.get("schema_version")
    if version is None:  # a record without it is of version 1
        return None
    if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= SCHEMA_VERSION:
        return f"schema_version {version!r} is not a version this code knows (1 … {SCHEMA_VERSION})"
    return None


def working_rows(record: dict, instance: Instance) -> tuple[list[RowKey], list[str]]:
    """(the working-set rows that name a row of this instance, what is wrong with the others)."""
    names = object_names(instance)
    n_spheres = margins_at(instance, np.array([0.5]), instance.start_rad).shape[1]
    rows, problems = [], []
    for index, row in enumerate(record.get("working_set") or []):
        tau, sphere, obj = float(row[0]), int(row[1]), str(row[2])
        joint = obj in (JOINT_LOW, JOINT_HIGH)
        high = instance.scene.robot.n_joints if joint else n_spheres
        if obj not in names and not joint:
            problems.append(f"working_set[{index}] names object {obj!r}, not one of {', '.join(names)}")
        elif not 1 <= sphere <= high:
            what = "joint" if joint else "sphere"
            problems.append(f"working_set[{index}] names {what} {sphere}, not one of 1 … {high}")
        elif not 0.0 < tau < 1.0:
            problems.append(f"working_set[{index}] is at τ = {tau}, not in (0, 1)")
        else:
            rows.append(RowKey(tau, sphere, obj))
    return rows, problems


def _counts(record: dict, prepared: Prepared, rows: list[RowKey]) -> list[str]:
    """M, rows_to_solver and n_vars, and for adaptive the loop's own counts."""
    base_m, base_rows = prepared.problem.M, prepared.rows_for(str(record.get("form") or "trig"))
    problems = []
    if record["n_vars"] != prepared.problem.n_vars:
        problems.append(f"n_vars {record['n_vars']}, but the instance has {prepared.problem.n_vars}")
    adaptive = RecordView.of(record).grid == "adaptive"
    if not adaptive or record.get("rounds") is None:  # fixed, or an adaptive loop that never ran
        if adaptive and (record.get("working_set") or record.get("rows_final") is not None):
            problems.append("rounds missing, yet the record has a working set or rows_final")
        elif not adaptive:
            problems += [
                f"{key} {record[key]!r} on a fixed grid (an adaptive record's key)"
                for key in ("rounds", "working_set", "rows_final", "instants")
                if record.get(key) is not None
            ]
        expected = {"M": base_m, "rows_to_solver": base_rows}
    else:
        held = len(rows)
        rounds = record["rounds"]
        if record.get("working_set") is None:
            problems.append("working_set missing from an adaptive record that ran its loop")
        if rounds < 1:
            problems.append(f"rounds {rounds}: an adaptive loop solves at least once")
        elif held and rounds < 2:
            problems.append(f"rounds {rounds}, but rows join the working set only after round 1")
        elif rounds > held + 2:  # each round but the first adds rows; the last may be dropped
            problems.append(f"rounds {rounds}, but a working set of {held} rows allows at most {held + 2}")
        expected = {"M": base_m + held, "rows_to_solver": base_rows + held, "rows_final": base_rows + held}
        problems += _instants(record, prepared, rows)
    for key, value in expected.items():
        if record.get(key) != value:
            problems.append(f"{key} {record.get(key)!r}, but the instance has {value}" + _why(adaptive, key))
    return problems


def _why(adaptive: bool, key: str) -> str:
    if not adaptive:
        return " on a fixed grid"
    return f" ({'M' if key == 'M' else 'rows_to_solver'} of the grid + the working set's rows)"


def _instants(record: dict, prepared: Prepared, rows: list[RowKey]) -> list[str]:
    stored = record.get("instants")
    if stored is None:
        return []
    grid = prepared.instance.bounce_grid.interior_taus.tolist()
    expected = sorted({*grid, *(k.tau for k in rows)})
    same = len(stored) == len(expected) and all(
        math.isclose(a, b, abs_tol=TAU_TOL) for a, b in zip(stored, expected, strict=True)
    )
    return [] if same else ["instants are not the grid's interior instants and the working set's"]


def _start(record: dict, prepared: Prepared) -> list[str]:
    stored = record.get("start_x")
    start, copy = record["start"], record.get("perturbation")
    if copy is not None and start != 0:
        return [f"perturbation {copy} on start {start}: perturbed copies are of start 0"]
    if stored is None:
        return []
    expected = full_x(prepared.instance, job_start(prepared, start, copy))
    if np.allclose(stored, expected, rtol=0.0, atol=START_TOL):
        return []
    which = f"perturbed copy {copy} of start 0" if copy is not None else f"start {start} of the start set"
    return [f"start_x is not {which}"]


def robot_problems(record: dict, instance: Instance) -> list[str]:
    """A record of another robot than its scene's now: joint lists of another length, another
    robot file (its sha256); nothing else of it can be re-checked then."""
    robot = instance.scene.robot
    wrong = [
        f"{key} lists {len(record[key])} joint values, but robot {robot.name} has {robot.n_joints}"
        for key in ("x", "theta_f", "start_x", "joint_excursion_rad")
        if isinstance(record.get(key), list) and len(record[key]) != robot.n_joints
    ]
    if record.get("robot_sha256") not in (None, robot.sha256):
        wrong.append(f"robot_sha256 is not that of {robot.source.name} (the robot file changed)")
    return wrong


def structure_problems(record: dict, instance: Instance, rows: list[RowKey]) -> list[str]:
    """What the record says of its instance's structure and start that the scene does not."""
    prepared = prepared_for(instance)
    return _counts(record, prepared, rows) + _start(record, prepared)
