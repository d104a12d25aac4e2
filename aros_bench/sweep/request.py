"""`aros-bench run`: one problem, one or more solvers and starts, records into an out dir.
The request is checked whole, then run as a sweep of one problem (sweep/runner.py), so `run`
and `bench` solve, isolate and record in the same way."""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..continuous.exchange import ADAPTIVE_DT, MAX_ROUNDS, MAX_ROUNDS_LIMIT
from ..errors import UserError
from ..judge.solve import new_run_id
from ..models.catalog import resolve_instance, resolve_scene
from ..problem.instance import problem_name
from ..problem.motion import time_grid
from ..solvers import registry
from ..solvers.registry import solver_options
from ..store.files import hold_folder_lock
from ..store.records import GRIDS, RECORDS_CSV, RECORDS_JSONL, Record
from .config import MAX_TIME_LIMIT_S, ProblemSpec, SweepConfig
from .prep_cost import check_cost
from .runner import Sweep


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
    jobs: int = 1
    force: bool = False
    grid: str = "fixed"
    max_rounds: int = MAX_ROUNDS
    certify: bool = False
    perturbed: int = 0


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


def sweep_out_dir(
    out: Path | None,
    resume: bool,
    force: bool,
    run_id: str,
    *,
    can_resume: bool = True,
    can_force: bool = True,
) -> Path:
    """Where a sweep writes: a new directory, the one --resume continues, or (--force) one that is
    started over. A directory that already holds records is never appended to by accident, and
    one that another aros-bench process is writing is refused (its lock is taken here, before
    anything is judged or cleared, and held while this process lives)."""
    if resume and force:
        raise UserError("--resume continues a run and --force starts it over: give one of them")
    if resume:
        if out is None:
            raise UserError("--resume needs --out DIR (the run to continue)")
        if not out.is_dir():
            raise UserError(f"--resume: no run directory {out}")
        hold_folder_lock(out)
        return out
    out = out or default_out_dir(run_id)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out} exists and is not a directory")
    hold_folder_lock(out)
    held = out / RECORDS_JSONL
    if held.is_file() and held.stat().st_size > 0:
        if not force:
            ways = ["give a new --out"]
            ways += ["add --resume to continue that run"] if can_resume else []
            ways += ["add --force to start it over"] if can_force else []
            raise UserError(f"--out {out} already holds records: {', or '.join(ways)}")
        for name in (RECORDS_JSONL, RECORDS_CSV):
            (out / name).unlink(missing_ok=True)
        shutil.rmtree(out / "logs", ignore_errors=True)
    return out


def check_time_limit(seconds: float) -> None:
    """--time-limit is a number of (CPU) seconds in (0, a week]: UserError otherwise."""
    if not 0 < seconds <= MAX_TIME_LIMIT_S:
        raise UserError(
            f"--time-limit must be a number of seconds in (0, {MAX_TIME_LIMIT_S:g}], got {seconds}"
        )


def sweep_config(request: RunRequest) -> SweepConfig:
    """The request as a sweep of one problem; everything that can be bad input is found here,
    before the first solve or file."""
    names = solver_names(request.solvers)
    if request.starts < 1:
        raise UserError(f"--starts must be at least 1, got {request.starts}")
    if request.perturbed < 0:
        raise UserError(f"--perturbed must be 0 or more, got {request.perturbed}")
    if request.jobs < 1:
        raise UserError(f"-j must be at least 1, got {request.jobs}")
    check_time_limit(request.time_limit_s)
    for solver, overrides in request.options.items():
        if solver not in names:
            raise UserError(f"--option for {solver}, which is not among the solvers of this run")
        solver_options(solver, overrides)
    if request.out_dir is not None and request.out_dir.exists() and not request.out_dir.is_dir():
        raise UserError(f"--out {request.out_dir} exists and is not a directory")
    if request.grid not in GRIDS:
        raise UserError(f"--grid must be fixed or adaptive, got {request.grid!r}")
    if not 1 <= request.max_rounds <= MAX_ROUNDS_LIMIT:
        raise UserError(
            f"--max-rounds must be a whole number in 1 … {MAX_ROUNDS_LIMIT}, got {request.max_rounds}"
        )
    scene, part = resolve_scene(request.problem, request.scene_file, request.part)
    adaptive = request.grid == "adaptive"
    if adaptive and part == "a":
        raise UserError(
            f"--grid adaptive is for a Pb (the trajectory); {problem_name(scene.name, 'a')} has no time grid"
        )
    if request.certify and part == "a":
        raise UserError(
            f"--certify is for a Pb (the trajectory); {problem_name(scene.name, 'a')} has no time grid"
        )
    if adaptive and request.dt is None:
        request = dataclasses.replace(request, dt=ADAPTIVE_DT)
    theta_f_deg = tuple(request.theta_f_deg) if request.theta_f_deg is not None else None
    if part == "a" or theta_f_deg is not None or scene.reference is not None:
        resolve_instance(scene, part, request.dt, theta_f_deg)  # checks Δ and θf
    elif request.dt is None:
        raise UserError(f"{problem_name(scene.name, 'b')} needs --dt (e.g. --dt 0.05)")
    else:
        time_grid(request.dt)
    spec = ProblemSpec(request.problem, request.scene_file, part, theta_f_deg)
    return SweepConfig(
        file=None,
        problems=(spec,),
        dts=(request.dt,) if part == "b" and request.dt is not None and not adaptive else (),
        solvers=tuple(names),
        starts=request.starts,
        time_limit_s=request.time_limit_s,
        options={k: dict(v) for k, v in request.options.items()},
        grids=(request.grid,),
        adaptive_dt=request.dt if adaptive and request.dt is not None else ADAPTIVE_DT,
        max_rounds=request.max_rounds,
        certify=request.certify,
        perturbed=request.perturbed,
    )


def execute(request: RunRequest, emit: Callable[[Record], None]) -> tuple[Path, Sweep]:
    """Run the request; the out dir and the finished sweep (its counts and absent reasons)."""
    config = sweep_config(request)
    config.check_size(1, request.force)
    check_cost(config, request.force)
    run_id = new_run_id()
    out_dir = sweep_out_dir(request.out_dir, False, request.force, run_id, can_resume=False)
    out_dir.mkdir(parents=True, exist_ok=True)
    forced = request.force
    sweep = Sweep(config, out_dir, request.jobs, 1, False, on_record=emit, run_id=run_id, forced=forced)
    sweep.execute()
    return out_dir, sweep
