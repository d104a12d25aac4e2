"""From a run's records back to what they were made of: the record of a (problem, Δ, solver), the
scene it was made with (only if unchanged: same sha256), and its (Pb instance, θb)."""

from __future__ import annotations

import contextlib

import numpy as np

from ..errors import UserError
from ..judge.record_view import RecordView, instance_label, views
from ..models.catalog import resolve_instance
from ..problem.instance import Instance
from ..problem.scene import Scene, load_scene, packaged_scene_file, scene_file_path

DT_MATCH = 1e-9


def find_record(
    records: list[dict], name: str, sha256: str, dt: float, solver: str, grid: str = "fixed"
) -> dict:
    """The record of (problem name, Δ, grid, solver) at start 0, repeat 0, made with this scene file."""

    def same_dt(record: RecordView) -> bool:
        return record.dt is not None and abs(record.dt - dt) <= DT_MATCH * max(1.0, abs(dt))

    def plain(record: RecordView) -> bool:  # a perturbed copy of start 0 is not start 0
        return record.start == 0 and record.repeat == 0 and record.unperturbed

    wanted = instance_label((name, dt, grid))
    same = [r for r in views(records) if r.problem == name and r.part == "b" and r.grid == grid]
    matches = [r for r in same if same_dt(r) and r.solver == solver and plain(r)]
    exact = [r for r in matches if r.scene_sha256 == sha256]
    if exact:
        return exact[-1].raw
    if matches:
        raise UserError(
            f"the record of {wanted} {solver} was made with another scene file "
            "(sha256 differs); give the scene it was run with"
        )
    if not any(r.solver == solver for r in same):
        solvers = sorted({r.solver for r in same})
        hint = f"; its {name} solvers: {', '.join(solvers)}" if solvers else f"; it has no {name} records"
        raise UserError(f"no record of {name} with solver {solver}{hint}")
    dts = sorted({r.dt for r in same if r.solver == solver and r.dt is not None})
    raise UserError(
        f"no record of {wanted} with solver {solver} (start 0, repeat 0); "
        f"it has Δ = {', '.join(f'{d:g}' for d in dts) or 'none'}"
    )


def record_scene(record: dict) -> Scene:
    """The scene a record was made with: its scene_file, else the packaged scene of that name, and
    only if the file's sha256 is the record's (another scene would draw another problem)."""
    wanted = record.get("scene_sha256")
    candidates = []
    if record.get("scene_file"):
        candidates.append(scene_file_path(str(record["scene_file"])))
    with contextlib.suppress(UserError):
        candidates.append(packaged_scene_file(str(record.get("scene"))))
    seen = []
    for path in candidates:
        if not path.is_file():
            continue
        scene = load_scene(path)
        if wanted is None or scene.sha256 == wanted:
            return scene
        seen.append(str(path))
    if seen:
        raise UserError(
            f"the scene of {record.get('problem')} is no longer the one of the record "
            f"(sha256 differs: {', '.join(seen)})"
        )
    raise UserError(f"scene file {record.get('scene_file')} of {record.get('problem')} not found")


def record_instance(record: dict) -> tuple[Instance, np.ndarray]:
    """(Pb instance, θb) of a Pb record with a point: its scene, Δ and θf, and x."""
    view = RecordView.of(record)
    name = f"{view.label} {view.solver}"
    if record.get("part") != "b":
        raise UserError(f"{name}: not a Pb record (motions are drawn for Pb only)")
    if record.get("x") is None or record.get("theta_f") is None:
        raise UserError(f"{name}: the record has no point (status {record.get('status')})")
    scene = record_scene(record)
    instance = resolve_instance(
        scene, "b", float(record["dt"]), list(scene.robot.to_degrees(record["theta_f"]))
    )
    return instance, np.asarray(record["x"], dtype=float)
