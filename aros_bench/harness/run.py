"""`aros-bench run`: one problem, one or more solvers and starts, records into an out dir.
The request is checked whole, then run as a sweep of one problem (harness/sweep.py), so `run`
and `bench` solve, isolate and record in the same way."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import UserError
from ..models.catalog import resolve_instance, resolve_scene
from ..problem.motion import time_grid
from ..solvers import registry
from ..store.records import Record
from .config import ProblemSpec, SweepConfig, solver_options
from .solve import new_run_id
from .sweep import Sweep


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


def default_out_dir(run_id: str) -> Path:
    return Path("results") / "runs" / run_id


def sweep_config(request: RunRequest) -> SweepConfig:
    """The request as a sweep of one problem; everything that can be bad input is found here,
    before the first solve or file."""
    names = solver_names(request.solvers)
    if request.starts < 1:
        raise UserError(f"--starts must be at least 1, got {request.starts}")
    if not request.time_limit_s > 0:
        raise UserError(f"--time-limit must be positive, got {request.time_limit_s}")
    for solver, overrides in request.options.items():
        if solver not in names:
            raise UserError(f"--option for {solver}, which is not among the solvers of this run")
        solver_options(solver, overrides)
    if request.out_dir is not None and request.out_dir.exists() and not request.out_dir.is_dir():
        raise UserError(f"--out {request.out_dir} exists and is not a directory")
    scene, part = resolve_scene(request.problem, request.scene_file, request.part)
    theta_f_deg = tuple(request.theta_f_deg) if request.theta_f_deg is not None else None
    if part == "a" or theta_f_deg is not None or scene.reference is not None:
        resolve_instance(scene, part, request.dt, theta_f_deg)  # checks Δ and θf
    elif request.dt is None:
        raise UserError(f"{scene.name}b needs --dt (e.g. --dt 0.05)")
    else:
        time_grid(request.dt)
    spec = ProblemSpec(request.problem, request.scene_file, part, theta_f_deg)
    return SweepConfig(
        file=None,
        problems=(spec,),
        dts=(request.dt,) if part == "b" and request.dt is not None else (),
        solvers=tuple(names),
        starts=request.starts,
        time_limit_s=request.time_limit_s,
        options={k: dict(v) for k, v in request.options.items()},
    )


def execute(request: RunRequest, emit: Callable[[Record], None]) -> Path:
    config = sweep_config(request)
    run_id = new_run_id()
    out_dir = request.out_dir or default_out_dir(run_id)
    out_dir.mkdir(parents=True, exist_ok=True)
    Sweep(config, out_dir, jobs=1, repeats=1, resume=False, on_record=emit, run_id=run_id).run()
    return out_dir
