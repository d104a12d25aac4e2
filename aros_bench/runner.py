"""One solve, judged and recorded: the harness around a solver plugin."""

from __future__ import annotations

import contextlib
import dataclasses
import resource
import signal
import threading
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

from .models.instance import Instance, bounce_posture_instance
from .models.pyomo_model import ProblemModel, build_model
from .motion import TimeGrid
from .nlp.compiled import CompiledNLP, compile_model
from .records import Record, provenance
from .scene import Scene
from .solvers import registry
from .solvers.base import CONVERGED, Limits
from .verify import FEAS_TOL, classify, verify_point


@dataclass
class Prepared:
    """An instance built and compiled once, shared by every solver and start."""

    instance: Instance
    problem: ProblemModel
    nlp: CompiledNLP
    build_s: float


def prepare(instance: Instance) -> Prepared:
    began = time.process_time()
    problem = build_model(instance)
    nlp = compile_model(problem.model, instance.name)
    nlp.build_functions()
    return Prepared(instance, problem, nlp, time.process_time() - began)


def start_points(prepared: Prepared, count: int) -> list[np.ndarray]:
    """Start 0 = the model's start; 1 … K−1 = scrambled Sobol (seed 0) over the free bounds."""
    nlp = prepared.nlp
    starts = [nlp.x0.copy()]
    if count > 1:
        sampler = qmc.Sobol(d=nlp.n, scramble=True, seed=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Sobol prefers powers of two; any prefix is deterministic
            unit = sampler.random(count - 1)
        low = np.where(np.isfinite(nlp.lbx), nlp.lbx, -np.pi)
        high = np.where(np.isfinite(nlp.ubx), nlp.ubx, np.pi)
        starts.extend(low + unit[i] * (high - low) for i in range(count - 1))
    return starts


def full_x(instance: Instance, free: np.ndarray) -> np.ndarray:
    """All 11 joints (rad): the free values in joint order, fixed joints at their values."""
    x = instance.start_rad.copy()
    x[[j - 1 for j in instance.free_joints]] = free
    return x


def new_run_id() -> str:
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%S%fZ")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _cpu() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def base_record(
    prepared: Prepared,
    solver: str,
    run_id: str,
    *,
    repeat: int = 0,
    start: int = 0,
    start_x: np.ndarray | None = None,
    jobs: int = 1,
    options: dict | None = None,
    status: str = "skipped",
    message: str | None = None,
) -> Record:
    """A record with everything known before the solve; status and results filled in after."""
    instance = prepared.instance
    scene = instance.scene
    grid = instance.grid
    theta_f = instance.theta_f_rad
    return Record(
        run_id=run_id,
        timestamp=_now(),
        problem=instance.name,
        scene=scene.name,
        scene_file=str(scene.file),
        scene_sha256=scene.sha256,
        part=instance.part,
        dt=grid.dt if grid else None,
        N_T=grid.n_steps if grid else None,
        n_vars=prepared.problem.n_vars,
        M=prepared.problem.M,
        rows_to_solver=prepared.nlp.m,
        solver=solver,
        solver_version=None,
        options=options or {},
        repeat=repeat,
        status=status,
        solver_status=None,
        message=message,
        objective=None,
        cpu_s=None,
        wall_s=None,
        build_s=prepared.build_s,
        iterations=None,
        evaluations=None,
        max_violation=None,
        feas_tol=FEAS_TOL,
        dense_min_margin=None,
        dense_where=None,
        joint_excess=None,
        collision_free=None,
        primal_bound=None,
        dual_bound=None,
        gap=None,
        x=None,
        theta_f=list(theta_f) if theta_f is not None else None,
        start=start,
        start_x=list(full_x(instance, start_x)) if start_x is not None else None,
        jobs=jobs,
        provenance=provenance(),
    )


def skipped_records(
    scene: Scene, grid: TimeGrid, solvers: list[str], run_id: str, reason: str, jobs: int = 1
) -> list[Record]:
    """One `skipped` record per solver for a Pb that has no θf (its reference Pa solve failed).
    M and n_vars do not depend on θf, so they are counted on a model that moves to θ0."""
    prepared = prepare(bounce_posture_instance(scene, grid, scene.robot.theta_home_rad))
    records = []
    for solver in solvers:
        record = base_record(prepared, solver, run_id, message=reason, jobs=jobs)
        record.theta_f = None
        records.append(record)
    return records


def solve_one(
    prepared: Prepared,
    solver_name: str,
    overrides: dict[str, Any],
    time_limit_s: float,
    run_id: str,
    *,
    start: int = 0,
    start_free: np.ndarray | None = None,
    repeat: int = 0,
    jobs: int = 1,
    log_dir: Path | None = None,
) -> Record:
    """Run one solver from one start, then judge the answer ourselves."""
    solver = registry.get(solver_name)
    options = solver.options.merge(solver_name, overrides)
    start_free = prepared.nlp.x0 if start_free is None else start_free
    record = base_record(
        prepared,
        solver_name,
        run_id,
        repeat=repeat,
        start=start,
        start_x=start_free,
        jobs=jobs,
        options=options,
    )
    ok, reason = solver.available()
    if not ok:
        record.status, record.message = "not_installed", reason
        return record
    record.solver_version = solver.version()
    log_path = None
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
        dt = f"_dt{prepared.instance.grid.dt:g}" if prepared.instance.grid else ""
        log_path = (
            log_dir / f"{prepared.instance.name}{dt}_{solver_name.replace(':', '_')}_s{start}_r{repeat}.log"
        )
    nlp = dataclasses.replace(prepared.nlp, x0=np.asarray(start_free, dtype=float).copy())
    limits = Limits(time_s=time_limit_s, log_path=log_path)
    try:
        with interrupts_reraised():
            setup0 = _cpu()
            solver.setup(nlp, options, limits)
            record.build_s = prepared.build_s + (_cpu() - setup0)
            cpu0, wall0 = _cpu(), time.perf_counter()
            try:
                result = solver.solve(nlp, options, limits)
            finally:
                record.cpu_s, record.wall_s = _cpu() - cpu0, time.perf_counter() - wall0
    except Exception as exc:  # a solver's failure is a result, not a crash of the harness
        record.status, record.message = "error", f"{type(exc).__name__}: {exc}"
        return record
    return judge(prepared, record, result)


@contextlib.contextmanager
def interrupts_reraised() -> Iterator[None]:
    """Ctrl-C during a solve stops the harness, even when the solver catches it and returns a
    status of its own (casadi's IPOPT reports NonIpopt_Exception_Thrown): no record is kept."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    interrupted = False

    def on_interrupt(signum, frame):
        nonlocal interrupted
        interrupted = True
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, on_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise KeyboardInterrupt


def judge(prepared: Prepared, record: Record, result) -> Record:
    """Fill a record from a solver's result and our own verification of its point."""
    record.solver_status = result.solver_status
    record.message = result.message or None
    record.iterations = result.iterations
    record.evaluations = result.evaluations
    record.primal_bound, record.dual_bound, record.gap = result.primal_bound, result.dual_bound, result.gap
    x = result.x
    if x is None or len(x) != prepared.nlp.n or not np.all(np.isfinite(x)):
        record.status = classify(result.claim, False) if result.claim != CONVERGED else "failed"
        record.message = record.message or "the solver returned no usable point"
        return record
    theta = full_x(prepared.instance, np.asarray(x, dtype=float))
    check = verify_point(prepared.instance, theta)
    record.x = list(theta)
    if prepared.instance.part == "a":
        record.theta_f = list(theta)
    record.objective = check.objective
    record.max_violation = check.max_violation
    if check.dense is not None:
        record.dense_min_margin = check.dense.min_margin
        record.dense_where = check.dense.where
        record.joint_excess = check.dense.joint_excess_rad
        record.collision_free = check.dense.collision_free
    record.status = classify(result.claim, check.feasible)
    if not check.feasible and record.message is None:
        record.message = f"worst row {check.worst_row}: violation {check.max_violation:.3g}"
    return record
