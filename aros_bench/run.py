"""`aros-bench run`: one problem, one or more solvers and starts, records into an out dir.
Each solve runs in a worker process, as in a sweep, so `run` and `bench` give the same statuses."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import UserError
from .models.catalog import resolve_instance, resolve_scene
from .models.instance import bounce_posture_instance
from .motion import time_grid
from .records import Record, append_record
from .reference import reference_theta_f
from .runner import new_run_id, prepare, skipped_records
from .solvers import registry
from .sweep import Task, WorkerContext, solve_isolated


@dataclass
class RunRequest:
    problem: str | None
    scene_file: Path | None
    part: str | None
    dt: float | None
    solvers: Sequence[str]
    starts: int
    options: dict[str, dict[str, Any]]
    theta_f_deg: Sequence[float] | None
    time_limit_s: float
    out_dir: Path | None


def solver_names(requested: Sequence[str]) -> list[str]:
    """`all` = every available registered solver (an `ampl:<exe>` only when named)."""
    names: list[str] = []
    for name in requested or ["ipopt"]:
        if name == "all":
            names.extend(n for n in registry.names() if registry.get(n).available()[0])
        else:
            registry.get(name)  # unknown → UserError
            names.append(name)
    return list(dict.fromkeys(names))


def check_request(request: RunRequest, names: list[str]) -> None:
    """Everything that can be bad input is found before the first solve or file."""
    if request.starts < 1:
        raise UserError(f"--starts must be at least 1, got {request.starts}")
    if not request.time_limit_s > 0:
        raise UserError(f"--time-limit must be positive, got {request.time_limit_s}")
    for solver, overrides in request.options.items():
        if solver not in names:
            raise UserError(f"--option for {solver}, which is not among the solvers of this run")
        registry.get(solver).options.merge(solver, overrides)
    if request.out_dir is not None and request.out_dir.exists() and not request.out_dir.is_dir():
        raise UserError(f"--out {request.out_dir} exists and is not a directory")


def default_out_dir(run_id: str) -> Path:
    return Path("results") / "runs" / run_id


def execute(request: RunRequest, emit: Callable[[Record], None]) -> Path:
    names = solver_names(request.solvers)
    check_request(request, names)
    scene, part = resolve_scene(request.problem, request.scene_file, request.part)
    needs_reference = part == "b" and request.theta_f_deg is None and scene.reference is None
    if needs_reference:
        if request.dt is None:
            raise UserError(f"{scene.name}b needs --dt (e.g. --dt 0.05)")
        grid = time_grid(request.dt)
    else:
        instance = resolve_instance(scene, part, request.dt, request.theta_f_deg)
    run_id = new_run_id()
    out_dir = request.out_dir or default_out_dir(run_id)
    out_dir.mkdir(parents=True, exist_ok=True)

    def keep(record: Record) -> None:
        append_record(out_dir, record)
        emit(record)

    if needs_reference:
        theta_f, reason = reference_theta_f(scene, run_id, request.time_limit_s)
        if theta_f is None:
            for record in skipped_records(scene, grid, names, run_id, reason):
                keep(record)
            return out_dir
        instance = bounce_posture_instance(scene, grid, theta_f)
    prepared = prepare(instance)
    context = WorkerContext({"instance": prepared}, run_id, 1, out_dir)
    for name in names:
        for k in range(request.starts):
            task = Task((), "instance", name, request.options.get(name, {}), k, 0, request.time_limit_s)
            keep(solve_isolated(context, task))
    return out_dir
