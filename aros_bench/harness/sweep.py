"""A sweep: problems × Δ × solvers × starts × repeats, planned into jobs, each job solved in its own
worker process (harness/worker.py) under a wall-clock limit, records appended as they finish,
resumable. `aros-bench bench` runs a config's sweep; `aros-bench run` runs a sweep of one problem.

The parent builds and compiles each instance once; workers are forked from it and inherit the
compiled NLP. A job whose worker overruns its limit is recorded as time_limit, one whose worker dies
as error with its signal. Ctrl-C stops the workers and keeps every finished record.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import sys
from collections import Counter, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UserError
from ..problem.instance import Instance, bounce_posture_instance
from ..solvers import registry
from ..solvers.base import Solver
from ..store.reading import read_records
from ..store.records import (
    OPTIONS_FIELD,
    RECORDS_JSONL,
    Record,
    append_record,
    record_key,
    resume_key,
    write_csv,
)
from .config import MAX_ROUNDS, SweepConfig
from .planning import Skipped, planned_instances
from .prepare import Prepared, job_start, prepare
from .solve import base_record, new_run_id, solve_one
from .status import Status
from .worker import Interrupts, Outcome, Worker, run_isolated, wait_any, worker_memory_cap

Progress = Callable[[int, int, str], None]
# The cost of building a fine grid, measured on the 2-core machine this was written on
# (P4b: N_T = 200 took 13 s of preparation and 738 MB): roughly linear in N_T.
LARGE_N_T = 100
BUILD_S_PER_STEP = 2.1 / 200  # P4b at N_T = 200 on the compiled engine (bench/engine_speed.py)
BUILD_MB_PER_STEP = 282.0 / 200


def job_key(
    instance: Instance,
    solver: str,
    options: dict,
    start: int,
    repeat: int,
    grid: str = "fixed",
    perturbation: int | None = None,
) -> tuple:
    return resume_key(
        scene_sha256=instance.scene.sha256,
        part=instance.part,
        n_steps=instance.grid.n_steps if instance.grid else None,
        grid=grid,
        solver=solver,
        options=options,
        start=start,
        perturbation=perturbation,
        repeat=repeat,
    )


def _without_options(key: tuple) -> tuple:
    return key[:OPTIONS_FIELD] + key[OPTIONS_FIELD + 1 :]  # resume_key's fields but the options


@dataclass(frozen=True)
class Job:
    """One solve of a sweep: a prepared instance, a solver with its checked options, a start (or a
    perturbed copy of start 0) and a repeat, under a time limit."""

    prepared: Prepared
    solver: str
    options: dict[str, Any]
    start: int
    repeat: int
    time_limit_s: float
    grid: str = "fixed"
    perturbation: int | None = None

    @property
    def key(self) -> tuple:
        instance, perturbation = self.prepared.instance, self.perturbation
        return job_key(instance, self.solver, self.options, self.start, self.repeat, self.grid, perturbation)

    @property
    def start_free(self) -> np.ndarray:
        return job_start(self.prepared, self.start, self.perturbation)

    @property
    def label(self) -> str:
        grid = " adaptive" if self.grid == "adaptive" else ""
        copy = f"p{self.perturbation}" if self.perturbation is not None else ""
        return f"{self.prepared.instance.name}{grid} {self.solver} s{self.start}{copy} r{self.repeat}"


@dataclass(frozen=True)
class SweepContext:
    """What every job of one sweep shares: the run id, -j and where the solver logs go."""

    run_id: str
    jobs: int
    log_dir: Path | None
    max_rounds: int = MAX_ROUNDS
    certify: bool = False


def _solve(job: Job, context: SweepContext) -> Record:
    return solve_one(
        job.prepared,
        job.solver,
        job.options,
        job.time_limit_s,
        context.run_id,
        start=job.start,
        start_free=job.start_free,
        perturbation=job.perturbation,
        repeat=job.repeat,
        jobs=context.jobs,
        log_dir=context.log_dir,
        grid=job.grid,
        max_rounds=context.max_rounds,
        certify_fixed=context.certify,
    )


def prepares(solver: str) -> bool:
    """Whether a solver has problem-only preparation (Solver.prepare) worth sharing."""
    plugin = registry.get(solver)
    return type(plugin).prepare is not Solver.prepare and plugin.available()[0]


def share_preparation(job: Job) -> None:
    """The solver's problem-only preparation (a .nl file) done here, in the parent, once per
    instance and start, so that every worker forked after it inherits it."""
    solver = registry.get(job.solver)
    with contextlib.suppress(Exception):  # the worker meets the same failure and records it
        solver.prepare(dataclasses.replace(job.prepared.nlp, x0=job.start_free))


def start_job(job: Job, context: SweepContext) -> Worker:
    return Worker.start(
        lambda: _solve(job, context).to_json(), job.time_limit_s, worker_memory_cap(context.jobs)
    )


def job_record(job: Job, context: SweepContext, outcome: Outcome) -> Record:
    """The record a worker sent, or one that says how the worker ended without sending it."""
    if outcome.payload and not outcome.timed_out:
        return Record(**json.loads(outcome.payload))
    if outcome.timed_out:
        status = Status.TIME_LIMIT
        message = f"killed at the wall-clock limit ({job.time_limit_s:g} s + grace)"
    elif outcome.error is not None:
        status, message = Status.ERROR, f"the worker failed: {outcome.error}"
    elif outcome.signal is not None:
        cap = worker_memory_cap(context.jobs) / (1 << 30)
        status, message = (
            Status.ERROR,
            f"worker killed by signal {outcome.signal} (its memory cap is {cap:.1f} GiB)",
        )
    else:
        status, message = Status.ERROR, f"worker exited with status {outcome.exit_code} and no record"
    record = base_record(
        job.prepared,
        job.solver,
        context.run_id,
        repeat=job.repeat,
        start=job.start,
        start_x=job.start_free,
        jobs=context.jobs,
        options=job.options,
        status=status,
        message=message,
        grid=job.grid,
        time_limit_s=job.time_limit_s,
        perturbation=job.perturbation,
    )
    record.solver_version = registry.get(job.solver).version()
    record.cpu_s, record.wall_s = outcome.cpu_s, outcome.wall_s
    return record


def solve_isolated(job: Job, context: SweepContext) -> Record:
    """One job in a worker process, as a sweep runs it: killed at its wall-clock limit, a crash
    recorded as error; Ctrl-C stops it and leaves no record."""
    work = lambda: _solve(job, context).to_json()  # noqa: E731
    outcome = run_isolated(work, job.time_limit_s, worker_memory_cap(context.jobs))
    return job_record(job, context, outcome)


class Sweep:
    def __init__(
        self,
        config: SweepConfig,
        out_dir: Path,
        jobs: int,
        repeats: int | None,
        resume: bool,
        progress: Progress | None = None,
        on_record: Callable[[Record], None] | None = None,
        run_id: str | None = None,
        note: Callable[[str], None] | None = None,
    ):
        self.config = config
        self.out_dir = out_dir
        self.repeats = repeats or config.repeats
        self.progress = progress or (lambda done, total, label: None)
        self.on_record = on_record or (lambda record: None)
        self.note = note or (lambda text: print(f"note: {text}", file=sys.stderr))
        self.context = SweepContext(
            run_id or new_run_id(), jobs, out_dir / "logs", config.max_rounds, config.certify
        )
        held = read_records(out_dir) if resume else []
        self.done_keys = {record_key(r) for r in held}
        self.held_options = {_without_options(record_key(r)): r["options"] for r in held}
        self.counts: Counter[str] = Counter()
        self.absent: dict[str, int] = {}  # "P1b ipopt: skipped: why" → how many records say it

    def _keep(self, record: Record) -> None:
        append_record(self.out_dir, record)
        self.done_keys.add(record_key(json.loads(record.to_json())))
        self.counts[record.status] += 1
        if record.status in (Status.SKIPPED, Status.NOT_INSTALLED):
            reason = f"{record.problem} {record.solver}: {record.status}: {record.message}"
            self.absent[reason] = self.absent.get(reason, 0) + 1
        self.on_record(record)

    @property
    def solved_nothing(self) -> bool:
        """Every record kept is absent (skipped, not installed): nothing was solved at all."""
        total = sum(self.counts.values())
        return total > 0 and sum(self.absent.values()) == total

    def _work(
        self, instance: Instance, grids: tuple[str, ...]
    ) -> Iterator[tuple[str, dict[str, Any], int, int, float, str, int | None]]:
        """(solver, options, start, repeat, time limit, grid, perturbation) of every solve of an
        instance not yet done: the K starts, then the P perturbed copies of start 0."""
        starts: list[tuple[int, int | None]] = [(start, None) for start in range(self.config.starts)]
        starts += [(0, copy) for copy in range(1, self.config.perturbed + 1)]
        for grid, solver in ((g, s) for g in grids for s in self.config.solvers):
            options = self.config.options_for(solver)
            limit = self.config.time_limit(solver, instance.part)
            for (start, copy), repeat in ((s, r) for s in starts for r in range(self.repeats)):
                key = job_key(instance, solver, options, start, repeat, grid, copy)
                if key in self.done_keys:
                    continue
                held = self.held_options.get(_without_options(key))
                if held is not None:
                    raise UserError(
                        f"--resume: {self.out_dir} ran {instance.name} {solver} start {start} with other "
                        f"options ({held}); continue with the same config, or start a new --out"
                    )
                yield solver, options, start, repeat, limit, grid, copy

    def _skip(self, skipped: Skipped, grids: tuple[str, ...]) -> None:
        """`skipped` records for every job of a Pb without θf; M and n_vars do not depend on θf, so
        they are counted on a model that moves to θ0."""
        scene = skipped.scene
        instance = bounce_posture_instance(scene, skipped.grid, scene.robot.theta_home_rad)
        work = list(self._work(instance, grids))
        if not work:
            return
        prepared = prepare(instance)
        for solver, options, start, repeat, limit, grid, copy in work:
            record = base_record(
                prepared,
                solver,
                self.context.run_id,
                repeat=repeat,
                start=start,
                jobs=self.context.jobs,
                options=options,
                message=skipped.reason,
                grid=grid,
                time_limit_s=limit,
                perturbation=copy,
            )
            record.theta_f = None
            self._keep(record)

    def _say_cost(self, instance: Instance) -> None:
        """A fine grid takes minutes and GBs to build: say so before the silence."""
        grid = instance.grid
        if grid is not None and grid.n_steps > LARGE_N_T:
            seconds, gib = grid.n_steps * BUILD_S_PER_STEP, grid.n_steps * BUILD_MB_PER_STEP / 1024
            self.note(
                f"{instance.name} Δ={grid.dt:g} has N_T = {grid.n_steps}: building it takes about "
                f"{seconds:.0f} s and {gib:.1f} GiB here (measured on the compiled engine: N_T = 200 "
                "took 2.1 s and 282 MB; the flat SX path takes about 6 times as long)"
            )

    @staticmethod
    def _share(jobs: list[Job]) -> None:
        """Problem-only preparation (a .nl) that several jobs read is done here, before any worker
        starts (while workers run, the parent only schedules); a .nl only one job reads is written
        by its worker, in parallel with the others."""

        def point(job: Job) -> tuple[int, int, int | None]:
            return id(job.prepared), job.start, job.perturbation

        users = Counter(point(job) for job in jobs if prepares(job.solver))
        done: set[tuple[int, int, int | None]] = set()
        for job in jobs:
            key = point(job)
            if users[key] > 1 and key not in done and prepares(job.solver):
                share_preparation(job)
                done.add(key)

    def plan(self) -> list[Job]:
        """Every job not yet done; each instance is prepared once, and only if it has work left."""
        planned: list[Job] = []
        for spec in self.config.problems:
            for instance, grids in planned_instances(spec, self.config, self.context.run_id):
                if isinstance(instance, Skipped):
                    self._skip(instance, grids)
                    continue
                work = list(self._work(instance, grids))
                if work:
                    self._say_cost(instance)
                    prepared = prepare(instance)
                    if any(item[5] == "adaptive" for item in work):
                        prepared.assembly  # noqa: B018 (built here, so that every forked worker inherits it)
                    planned.extend(Job(prepared, *item) for item in work)
        return planned

    def run(self) -> Counter[str]:
        running: list[tuple[Worker, Job]] = []
        try:
            with Interrupts() as interrupts:
                self._loop(running, interrupts)
        except BaseException:  # Ctrl-C, SIGTERM/SIGHUP, a full disk: no worker outlives the sweep
            for worker, _ in running:
                worker.abandon()
            raise
        finally:
            if (self.out_dir / RECORDS_JSONL).is_file():
                write_csv(self.out_dir)  # once, from every line (also after Ctrl-C)
        return self.counts

    def _loop(self, running: list[tuple[Worker, Job]], interrupts: Interrupts) -> None:
        queue = deque(self.plan())
        total = len(queue)
        self._share(list(queue))
        finished = 0
        self.progress(0, total, "")
        while queue or running:
            interrupts.check()
            while queue and len(running) < self.context.jobs:
                job = queue.popleft()
                running.append((start_job(job, self.context), job))
            ended = dict(wait_any([w for w, _ in running], timeout=0.2))
            for worker, job in [pair for pair in running if pair[0] in ended]:
                running.remove((worker, job))
                record = job_record(job, self.context, ended[worker])
                self._keep(record)
                finished += 1
                self.progress(finished, total, f"{job.label}: {record.status}")
