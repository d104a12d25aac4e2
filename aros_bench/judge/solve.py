"""One solve, judged and recorded: the harness around a solver plugin."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import re
import signal
import threading
import time
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..continuous.exchange import MAX_ROUNDS, Loop, process_cpu
from ..models.feasibility import FEAS_TOL
from ..models.margins import RowKey
from ..nlp.compiled import EvalClock
from ..nlp.prepared import Prepared, full_x
from ..problem.scene import scene_file_label
from ..solvers import registry
from ..solvers.base import Claim, Limits, Refused, Solver, SolveResult
from ..solvers.registry import solver_options
from ..store.records import Record, packages_from, provenance
from .cpu_limit import cpu_limited
from .independent import Verification, ends_violated, verify_point
from .status import Status, classify, uncertified, without_point

packages_from(registry.packages)  # a record's provenance lists the packages the plugins declare


def new_run_id() -> str:
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%S%fZ")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


_cpu = process_cpu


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
    status: Status = Status.SKIPPED,
    message: str | None = None,
    grid: str = "fixed",
    time_limit_s: float | None = None,
    perturbation: int | None = None,
) -> Record:
    """A record with everything known before the solve; status and results filled in after."""
    instance = prepared.instance
    scene = instance.scene
    steps = instance.grid
    theta_f = instance.theta_f_rad
    form = _form_of(solver)
    return Record(
        run_id=run_id,
        timestamp=_now(),
        problem=instance.name,
        scene=scene.name,
        scene_file=scene_file_label(scene.file),
        scene_sha256=scene.sha256,
        robot=scene.robot.name,
        robot_sha256=scene.robot.sha256,
        part=instance.part,
        dt=steps.dt if steps else None,
        N_T=steps.n_steps if steps else None,
        n_vars=prepared.problem.n_vars,
        M=prepared.problem.M,
        rows_to_solver=prepared.rows_for(form),  # a record written without a solve says it too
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
        grid=grid,
        time_limit_s=time_limit_s,
        perturbation=perturbation,
        form=form,
    )


def _form_of(solver: str) -> str:
    """The form the solver's plugin is handed ("trig" for a name the registry does not know: the
    record of an unknown solver is written all the same)."""
    try:
        return registry.get(solver).form
    except Exception:
        return "trig"


MAX_LABEL = 60  # characters of a solver's name kept in its log's file name


def log_file_name(
    instance_name: str,
    dt: float | None,
    solver: str,
    start: int,
    repeat: int,
    grid: str = "fixed",
    perturbation: int | None = None,
) -> str:
    """The name of a solve's log: safe for any solver name (`ampl:/abs/path/exe` included). A name
    that had to be cleaned up, or shortened, gets a hash of the full name, so two never share a log."""
    label = re.sub(r"[^A-Za-z0-9._-]+", "_", solver).strip("_") or "solver"
    if label != solver or len(label) > MAX_LABEL:
        label = f"{label[:MAX_LABEL]}-{hashlib.sha256(solver.encode()).hexdigest()[:8]}"
    steps = f"_dt{dt:g}" if dt is not None else ""
    steps += "_adaptive" if grid == "adaptive" else ""
    copy = f"p{perturbation}" if perturbation is not None else ""
    return f"{instance_name}{steps}_{label}_s{start}{copy}_r{repeat}.log"


def solve_one(
    prepared: Prepared,
    solver_name: str,
    options: dict[str, Any] | None,
    time_limit_s: float,
    run_id: str,
    *,
    start: int = 0,
    start_free: np.ndarray | None = None,
    repeat: int = 0,
    jobs: int = 1,
    log_dir: Path | None = None,
    grid: str = "fixed",
    max_rounds: int = MAX_ROUNDS,
    certify_fixed: bool = False,
    perturbation: int | None = None,
) -> Record:
    """Run one solver from one start (on a fixed grid, or the adaptive loop from that grid), then
    judge the answer ourselves. `options` are overrides of
    the plugin's defaults (None: the defaults), checked and merged here as everywhere
    (solvers.registry.solver_options; merging options that are already merged changes nothing)."""
    solver = registry.get(solver_name)
    defaults = solver.options.defaults
    overrides = {k: v for k, v in (options or {}).items() if k not in defaults or defaults[k] != v}
    options = solver_options(solver_name, overrides)  # a default is never re-probed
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
        grid=grid,
        time_limit_s=time_limit_s,
        perturbation=perturbation,
    )
    ok, reason = solver.available()
    if not ok:
        record.status, record.message = Status.NOT_INSTALLED, reason
        return record
    record.solver_version = solver.version()
    log_path = None
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
        steps = prepared.instance.grid
        dt = steps.dt if steps else None
        name = log_file_name(prepared.instance.name, dt, solver_name, start, repeat, grid, perturbation)
        log_path = log_dir / name
    limits = Limits(time_s=time_limit_s, log_path=log_path)
    if solver.form == "poly" and prepared.instance.part != "a":
        record.status, record.message = Status.SKIPPED, "the poly form is of Pa only (docs/global.md)"
        return record
    if grid == "adaptive":
        return solve_adaptive(prepared, record, solver, options, limits, start_free, max_rounds)
    nlp = prepared.nlp_for(solver.form, start_free)
    form_s = prepared.poly.build_s if solver.form == "poly" else 0.0
    try:
        with interrupts_reraised():
            prepaid_s = solver.prepare(nlp)  # a sweep's parent may have paid it already
            setup0 = _cpu()
            solver.setup(nlp, options, limits)
            record.build_s = prepared.build_s + form_s + prepaid_s + (_cpu() - setup0)
            nlp.clock.reset()
            cpu0, wall0 = _cpu(), time.perf_counter()
            try:
                with cpu_limited(limits.time_s):  # the solve alone: not setup, not our checks
                    result = solver.solve(nlp, options, limits)
            finally:
                record.cpu_s, record.wall_s = _cpu() - cpu0, time.perf_counter() - wall0
    except Refused as refusal:  # the solver would not take the problem: absent, not failed
        record.status, record.message = Status.SKIPPED, f"{solver_name} refused: {refusal}"
        return record
    except Exception as exc:  # a solver's failure is a result, not a crash of the harness
        record.status, record.message = Status.ERROR, f"{type(exc).__name__}: {exc}"
        return record
    split_cpu(record, result, nlp.clock, nlp.engine)
    if result.x is not None and len(result.x) == nlp.n:  # back to the free joints of the trig form
        result.x = prepared.free_theta(solver.form, result.x)
    record.plan_s = record.cpu_s  # on a fixed grid a planner pays the solve alone
    steps = prepared.instance.grid
    certify_from = steps.interior_taus if certify_fixed and steps is not None else None
    judged(prepared, record, result, certify_from=certify_from)
    return record


def solve_adaptive(
    prepared: Prepared,
    record: Record,
    solver: Solver,
    options: dict[str, Any],
    limits: Limits,
    start_free: np.ndarray,
    max_rounds: int,
) -> Record:
    """The exchange method (continuous/exchange.py) around the plugin, then our own judgement of its
    final point: every grid and working-set row, the dense check and the certificate."""
    instance = prepared.instance
    record.certified = False  # asked for; true only once proven
    unreachable = ends_violated(instance)
    if unreachable:
        record.status, record.message = Status.SKIPPED, unreachable
        return record
    try:
        with interrupts_reraised():
            prepared.assembly  # noqa: B018 (built once per instance; a sweep builds it before forking)
            base_s = prepared.assembly_s
            with cpu_limited(limits.time_s):  # one limit for all the rounds, scans included
                rounds = Loop(prepared, solver, options, limits, max_rounds).solve(start_free)
    except Exception as exc:
        record.status, record.message = Status.ERROR, f"{type(exc).__name__}: {exc}"
        return record
    held = rounds.keys[: rounds.solved_rows]  # the rows the kept point was solved with
    record.build_s = prepared.build_s + base_s + rounds.build_s
    record.cpu_s, record.wall_s = rounds.cpu_s, rounds.wall_s
    record.plan_s = rounds.cpu_s + rounds.check_s  # the solves and the method's own scans
    record.rounds, record.rows_final = rounds.rounds, rounds.rows_final
    record.rows_to_solver, record.M = rounds.rows_final, prepared.problem.M + len(held)
    record.working_set = [k.to_json() for k in held]
    record.instants = sorted({*prepared.assembly.taus.tolist(), *(k.tau for k in held)})
    if rounds.eval_s is not None:
        record.eval_s = min(rounds.eval_s, rounds.cpu_s)
        record.solver_s, record.engine = rounds.cpu_s - record.eval_s, rounds.engine
    if rounds.result is None:
        record.status, record.message = Status.ERROR, "the adaptive loop solved nothing"
        return record
    final = dataclasses.replace(
        rounds.result, x=rounds.x, iterations=rounds.iterations, evaluations=rounds.evaluations or None
    )
    check = judged(prepared, record, final, working=held, certify_from=np.array(record.instants))
    record.check_s = (record.check_s or 0.0) + rounds.check_s
    certificate = check.certificate if check is not None else None
    if certificate is None:  # no point to judge
        return record
    if certificate.certified:
        return record
    record.status = uncertified(Status(record.status), rounds.timed_out)
    record.message = "; ".join(m for m in (record.message, rounds.stop, certificate.reason) if m)
    return record


def split_cpu(record: Record, result: SolveResult, clock: EvalClock, engine: str) -> None:
    """eval_s (EvalClock.spent) and the solver's own share of cpu_s."""
    eval_s = clock.spent(result.eval_s)
    if eval_s is None or record.cpu_s is None:
        return
    record.eval_s = min(eval_s, record.cpu_s)
    record.solver_s = record.cpu_s - record.eval_s
    record.engine = engine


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


def record_verification(record: Record, theta: np.ndarray, check: Verification, claim: Claim | None) -> None:
    """A record filled in from our verification of the point θ (rad, 11 joints) and what the solver
    claimed: objective, rows, the dense check, the certificate, the motion metrics, the status."""
    record.x = [float(v) for v in theta]
    if record.part == "a":
        record.theta_f = list(record.x)
    record.objective = check.objective
    record.max_violation = check.max_violation
    if check.dense is not None:
        record.dense_min_margin = check.dense.min_margin
        record.dense_where = check.dense.where
        record.joint_excess = check.dense.joint_excess_rad
        record.collision_free = check.dense.collision_free
    record.status = classify(claim, check.feasible)
    if not check.feasible and record.message is None:
        record.message = f"worst row {check.worst_row}: violation {check.max_violation:.3g}"
    if check.certificate is not None:
        record.certified = check.certificate.certified
        record.certified_min_margin = check.certificate.min_margin
        record.certified_where = check.certificate.where.to_dict()
    if check.metrics is not None:
        metrics = check.metrics
        record.straightness, record.speed_peak_tau = metrics.straightness, metrics.speed_peak_tau
        record.speed_skew, record.jerk_cost = metrics.speed_skew, metrics.jerk_cost
        excursion = metrics.joint_excursion_rad
        record.joint_excursion_rad = list(excursion) if excursion is not None else None


def judged(
    prepared: Prepared,
    record: Record,
    result: SolveResult,
    working: list[RowKey] | None = None,
    certify_from: np.ndarray | None = None,
) -> Verification | None:
    """Fill a record from a solver's result and our own verification of its point (with the rows of
    an adaptive working set, when there is one, and the certificate, started from `certify_from`);
    our verification, or None when there was no point to verify."""
    record.solver_status = result.solver_status
    record.message = result.message or None
    record.iterations = result.iterations
    record.evaluations = result.evaluations
    record.primal_bound, record.dual_bound, record.gap = result.primal_bound, result.dual_bound, result.gap
    record.bound_trace = [list(point) for point in result.bound_trace] if result.bound_trace else None
    x = result.x
    if x is None or len(x) != prepared.nlp.n or not np.all(np.isfinite(x)):
        record.status = without_point(result.claim)
        record.message = record.message or "the solver returned no usable point"
        return None
    theta = full_x(prepared.instance, np.asarray(x, dtype=float))
    check0 = _cpu()
    check = verify_point(prepared.instance, theta, working, certify_from)
    record.check_s = record.judge_s = _cpu() - check0
    record_verification(record, theta, check, result.claim)
    return check
