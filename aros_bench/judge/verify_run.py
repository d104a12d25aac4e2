"""`aros-bench verify RUN`: re-check every record of a run directory with today's code (the point's
rows, objective and status, the dense check, the certificate, the motion metrics)."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..models.catalog import resolve_scene
from ..models.certificate import Certificate
from ..models.margins import RowKey
from ..models.motion_metrics import MotionMetrics
from ..problem.instance import Instance, bounce_posture_instance, final_posture_instance
from ..problem.motion import time_grid
from ..problem.scene import scene_file_path
from ..store.reading import read_run_records
from ..store.records import number_or_none
from .bound_claims import contradictions
from .independent import verify_point
from .record_view import RecordView
from .status import Status
from .structure import robot_problems, schema_problem, structure_problems, working_rows

NEEDS_FEASIBLE = {Status.OPTIMAL, Status.FEASIBLE}
NEEDS_INFEASIBLE = {Status.INFEASIBLE_POINT, Status.ITERATION_LIMIT, Status.FAILED}  # else `feasible`


def _differs(a: float | None, b: float | None, rel: float = 1e-9, abs_: float = 1e-12) -> bool:
    if a is None or b is None:
        return (a is None) != (b is None)
    return not math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


def _instance(record: dict, path: Path) -> Instance | None:
    """The record's instance, or None when it cannot be built from the record (a Pb without θf)."""
    if record["part"] == "b" and (record.get("theta_f") is None or record.get("dt") is None):
        return None
    scene, _ = resolve_scene(None, path, record["part"])
    if record["part"] == "a":
        return final_posture_instance(scene)
    return bounce_posture_instance(scene, time_grid(record["dt"]), np.array(record["theta_f"]))


def recheck_record(record: dict) -> list[str]:
    """What today's checks say differently about one record (empty: they agree)."""
    label = RecordView.of(record).name
    unknown = schema_problem(record)
    if unknown:  # its keys may mean what this code does not know: nothing else is judged
        return [f"{label}: {unknown}"]
    path = scene_file_path(record["scene_file"])
    if not path.is_file():
        return [f"{label}: scene file {path} is gone"]
    if hashlib.sha256(path.read_bytes()).hexdigest() != record["scene_sha256"]:
        return [f"{label}: scene file {path} has changed since the run"]
    if record["part"] == "a" and any(record[k] is not None for k in ("collision_free", "dense_min_margin")):
        return [f"{label}: a Pa record carries dense-check fields"]
    instance = _instance(record, path)
    working: list[RowKey] = []
    problems: list[str] = []
    if instance is not None:
        wrong_robot = robot_problems(record, instance)
        if wrong_robot:
            return [f"{label}: {p}" for p in wrong_robot]
        working, problems = working_rows(record, instance) if instance.part == "b" else ([], [])
        problems += structure_problems(record, instance, working)
    return [f"{label}: {p}" for p in problems + _recheck_point(record, instance, working)]


def _recheck_point(record: dict, instance: Instance | None, working: list[RowKey]) -> list[str]:
    """The point's rows, objective, status, dense check, metrics and certificate, judged again."""
    if record.get("x") is None:
        if record["status"] in NEEDS_FEASIBLE:
            return [f"status {record['status']} but the record has no point to check"]
        return []
    if instance is None:
        return ["a Pb record with a point needs its theta_f and dt to be checked"]
    x = np.array(record["x"], dtype=float)
    certify_from = None
    if record.get("certified") is not None:  # the certificate again, from the record's own instants
        adaptive = RecordView.of(record).grid == "adaptive"
        certify_from = (
            np.array(record.get("instants") or [], dtype=float)
            if adaptive
            else instance.bounce_grid.interior_taus
        )
    check = verify_point(instance, x, working, certify_from)
    problems = []
    if _differs(check.objective, record["objective"]):
        problems.append(f"objective {record['objective']} → {check.objective}")
    if _differs(check.max_violation, record["max_violation"], rel=1e-6, abs_=1e-12):
        problems.append(f"max_violation {record['max_violation']} → {check.max_violation}")
    status = record["status"]
    if status in NEEDS_FEASIBLE and not check.feasible:
        problems.append(f"status {status} but the point is not feasible now")
    if status in NEEDS_INFEASIBLE and check.feasible:
        problems.append(f"status {status} but the point is feasible now")
    problems += _recheck_dense(record, check.dense)
    problems += _recheck_metrics(record, check.metrics)
    if check.certificate is not None:
        problems += _recheck_certificate(record, check.certificate)
    return problems


def _recheck_dense(record: dict, dense) -> list[str]:
    if dense is None:
        return []
    problems = []
    if dense.collision_free != record["collision_free"]:
        problems.append(f"collision_free {record['collision_free']} → {dense.collision_free}")
    if _differs(dense.min_margin, record["dense_min_margin"], rel=1e-9):
        problems.append(f"dense_min_margin {record['dense_min_margin']} → {dense.min_margin}")
    return problems


METRIC_KEYS = ("straightness", "speed_peak_tau", "speed_skew", "jerk_cost")
METRIC_REL, METRIC_ABS = 1e-6, 1e-9  # the metrics are recomputed from x: only rounding may differ


def _recheck_metrics(record: dict, metrics: MotionMetrics | None) -> list[str]:
    """Today's motion metrics (docs/motion.md) against the record's. A record that carries none of
    them was written before they existed and is not flagged."""
    keys = (*METRIC_KEYS, "joint_excursion_rad")
    if metrics is None or all(record.get(k) is None for k in keys):
        return []
    problems = []
    for key in METRIC_KEYS:
        now = getattr(metrics, key)
        if _differs(number_or_none(record.get(key)), now, rel=METRIC_REL, abs_=METRIC_ABS):
            problems.append(f"{key} {record.get(key)} → {now}")
    stored, now = record.get("joint_excursion_rad"), metrics.joint_excursion_rad
    if _lists_differ(stored, now):
        problems.append(f"joint_excursion_rad {stored} → {list(now) if now is not None else None}")
    return problems


def _lists_differ(stored: list | None, now: tuple[float, ...] | None) -> bool:
    if stored is None or now is None:
        return (stored is None) != (now is None)
    if len(stored) != len(now):
        return True
    pairs = zip(stored, now, strict=True)
    return any(_differs(number_or_none(a), b, METRIC_REL, METRIC_ABS) for a, b in pairs)


def _recheck_certificate(record: dict, certificate: Certificate) -> list[str]:
    """Today's certificate against the record's."""
    problems = []
    if certificate.certified != record["certified"]:
        problems.append(f"certified {record['certified']} → {certificate.certified}")
    if _differs(number_or_none(certificate.min_margin), record.get("certified_min_margin"), rel=1e-9):
        problems.append(
            f"certified_min_margin {record.get('certified_min_margin')} → {certificate.min_margin}"
        )
    where, now = record.get("certified_where"), certificate.where.to_dict()  # null in records before 6
    if where is not None and (
        (where["sphere"], where["object"]) != (now["sphere"], now["object"])
        or _differs(number_or_none(where["tau"]), now["tau"])
    ):
        problems.append(f"certified_where {where} → {now}")
    return problems


def recheck_run(out_dir: Path, on_start: Callable[[int], None] = lambda count: None) -> tuple[int, list[str]]:
    """(records checked, disagreements); on_start(count) is called once the records are read."""
    records = read_run_records(Path(out_dir))
    on_start(len(records))
    found = {id(record): _guarded(record) for record in records}
    verified = [r for r in records if not found[id(r)]]  # the records today's checks agree with
    disagreements = [line for record in records for line in found[id(record)]]
    return len(records), disagreements + contradicted_bounds(records, verified)


def contradicted_bounds(records: list[dict], verified: list[dict]) -> list[str]:
    """One line per dual bound that a verified point of its instance refutes, and one per record
    whose stored `bound_contradicted` says otherwise than today's judgement."""
    found = contradictions(records, verified)
    lines = [c.line() for c in found]
    hit = {id(c.record.raw) for c in found}
    for record in records:
        stored, now = record.get("bound_contradicted"), True if id(record) in hit else None
        if "bound_contradicted" in record and stored != now:
            lines.append(f"{RecordView.of(record).name}: bound_contradicted {stored} → {now}")
    return lines


def _guarded(record: dict) -> list[str]:
    """recheck_record, with anything it did not foresee in a record as one line, not a traceback."""
    try:
        return recheck_record(record)
    except Exception as exc:
        return [f"{RecordView.of(record).name}: could not be re-checked ({type(exc).__name__}: {exc})"]
