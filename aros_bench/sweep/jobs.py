"""One solve of a sweep as the backends run it: a Job (an instance, a solver with its options, a
start, a repeat, a time limit), what every job of a sweep shares (SweepContext), the solve in an
isolated worker process, and the record of a worker that ended without sending one.

A Job pickles small (its instance, not the prepared model): the local backend's forked workers
inherit the prepared instance from the parent, a Dask worker prepares it once
(nlp/prepared.prepared_for).
"""

from __future__ import annotations

import contextlib
import functools
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..continuous.exchange import MAX_ROUNDS
from ..judge.solve import base_record, solve_one
from ..judge.status import Status, worker_lost
from ..nlp.prepared import Prepared, job_start, prepared_for
from ..problem.instance import Instance
from ..solvers import registry
from ..solvers.base import Solver, cpu_kill_s
from ..store.records import OPTIONS_FIELD, Record, provenance, resume_key
from .worker import ChildExit, Interrupts, Worker, backstop_words, in_child, worker_memory_cap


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


def without_options(key: tuple) -> tuple:
    return key[:OPTIONS_FIELD] + key[OPTIONS_FIELD + 1 :]  # resume_key's fields but the options


@dataclass(frozen=True)
class Job:
    """One solve of a sweep: a prepared instance, a solver with its checked options, a start (or a
    perturbed copy of start 0) and a repeat, under a time limit."""

    instance: Instance
    solver: str
    options: dict[str, Any]
    start: int
    repeat: int
    time_limit_s: float
    grid: str = "fixed"
    perturbation: int | None = None

    @property
    def prepared(self) -> Prepared:
        return prepared_for(self.instance)

    @property
    def key(self) -> tuple:
        instance, perturbation = self.instance, self.perturbation
        return job_key(instance, self.solver, self.options, self.start, self.repeat, self.grid, perturbation)

    @property
    def start_free(self) -> np.ndarray:
        return job_start(self.prepared, self.start, self.perturbation)

    @property
    def label(self) -> str:
        grid = " adaptive" if self.grid == "adaptive" else ""
        copy = f"p{self.perturbation}" if self.perturbation is not None else ""
        return f"{self.instance.name}{grid} {self.solver} s{self.start}{copy} r{self.repeat}"


@dataclass(frozen=True)
class SweepContext:
    """What every job of one sweep shares: the run id, the worker processes (-j, or the Dask
    workers: a record's `jobs`) and where the solver logs go."""

    run_id: str
    jobs: int
    log_dir: Path | None
    max_rounds: int = MAX_ROUNDS
    certify: bool = False
    workers_on_host: int | None = None  # worker processes sharing this host's memory (None: jobs)
    forced: bool = False  # --force: a preparation may take twice its estimate (sweep/prep_cost.py)

    @property
    def memory_cap(self) -> int:
        """Bytes of address space one solve may take: the host's memory shared by its workers + 1."""
        return worker_memory_cap(self.workers_on_host or self.jobs)


@dataclass(frozen=True)
class Hooks:
    """What a backend calls back while it runs a sweep's jobs."""

    finished: Callable[[Job, Record], None]  # each job's record, as the job ends
    interrupts: Interrupts  # checked between jobs: Ctrl-C and SIGTERM stop the sweep


def solve_job(job: Job, context: SweepContext) -> Record:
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
    if solver.form != "trig" and job.prepared.instance.part != "a":
        return  # a poly-form row skips a Pb: nothing to prepare (its trig .nl would take seconds)
    with contextlib.suppress(Exception):  # the worker meets the same failure and records it
        solver.prepare(job.prepared.nlp_for(solver.form, job.start_free))


def warm(job: Job) -> None:
    """What every solve of a job would otherwise compute afresh in its short-lived worker — the
    record's provenance, the start point, the solver's modules and version — computed in the
    long-lived process that forks it."""
    provenance()
    job.start_free  # noqa: B018
    load_solver(job.solver)


@functools.cache
def load_solver(name: str) -> None:
    """The solver's modules and libraries loaded in this process, once, as its available() and
    version() load them, so that the workers forked from it do not each load them again: scipy's
    beside Pyomo cost each scipy-slsqp worker 0.9 s of CPU, cyipopt's 1 s. A failure is the
    worker's to meet and record."""
    plugin = registry.get(name)
    with contextlib.suppress(Exception):
        if plugin.available()[0]:
            plugin.version()


def start_job(job: Job, context: SweepContext) -> Worker:
    return Worker.start(lambda: solve_job(job, context).to_json(), job.time_limit_s, context.memory_cap)


def job_record(job: Job, context: SweepContext, outcome: ChildExit) -> Record:
    """The record a worker sent, or one that says how the worker ended without sending it."""
    if outcome.payload and not outcome.timed_out:
        return Record(**json.loads(outcome.payload))
    status = worker_lost(outcome.timed_out or outcome.over_cpu)
    if outcome.timed_out:
        message = (
            f"killed by the wall-clock backstop ({backstop_words(job.time_limit_s)}) after "
            f"{outcome.cpu_s:.3g} s of CPU: it had not ended on its CPU limit (waiting, hung, or "
            "starved of CPU)"
        )
    elif outcome.over_cpu:
        message = (
            f"killed by RLIMIT_CPU: the solve passed its {job.time_limit_s:g} s CPU limit "
            f"(at {cpu_kill_s(job.time_limit_s):g} s of CPU, the allowance included)"
        )
    elif outcome.error is not None:
        message = f"the worker failed: {outcome.error}"
    elif outcome.signal is not None:
        cap = context.memory_cap / (1 << 30)
        message = f"worker killed by signal {outcome.signal} (its memory cap is {cap:.1f} GiB)"
    else:
        cap = context.memory_cap / (1 << 30)
        message = (
            f"worker exited with status {outcome.exit_code} and no record (its memory cap is "
            f"{cap:.1f} GiB: a solve that outgrows it can end so)"
        )
    record = unsolved_record(job, context, status, message)
    record.cpu_s, record.wall_s = outcome.cpu_s, outcome.wall_s
    return record


def unsolved_record(job: Job, context: SweepContext, status: Status, message: str) -> Record:
    """The record of a job that ended without a solver's answer (killed, crashed, lost)."""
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
    return record


def solve_isolated(job: Job, context: SweepContext) -> Record:
    """One job in a worker process, as a sweep runs it: ended at its CPU limit (or the wall-clock
    backstop) as time_limit, a crash recorded as error; Ctrl-C stops it and leaves no record."""
    work = lambda: solve_job(job, context).to_json()  # noqa: E731
    outcome = in_child(work, job.time_limit_s, context.memory_cap)
    return job_record(job, context, outcome)
