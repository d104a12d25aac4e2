"""A sweep: problems × Δ × solvers × starts × repeats, planned into jobs, each job solved in its own
worker process (sweep/worker.py) under a wall-clock limit, records appended as they finish,
resumable. `aros-bench bench` runs a config's sweep; `aros-bench run` runs a sweep of one problem.

The jobs run on a backend: forked workers here (sweep/backends/local.py, the default) or a Dask
cluster (sweep/backends/dask_sweep.py). Either way this process alone writes the records, one whole
line per finished job. A job whose worker overruns its limit is recorded as time_limit, one whose
worker dies as error with its signal. Ctrl-C stops the workers and keeps every finished record.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Protocol

from ..errors import UserError
from ..judge.bound_claims import mark_contradicted
from ..judge.solve import base_record, new_run_id
from ..judge.status import Status
from ..problem.instance import Instance, bounce_posture_instance
from ..store.reading import read_records
from ..store.records import RECORDS_JSONL, Record, append_record, write_csv
from ..store.view import record_key
from .backends.local import LocalBackend
from .config import SweepConfig
from .jobs import Hooks, Job, SweepContext, job_key, without_options
from .planning import Skipped, planned_instances
from .prep_bound import describe, prepared_within
from .prep_cost import NOTE_S, instance_cost, prepare_bound_s
from .worker import Interrupts

Progress = Callable[[int, int, str, str], None]  # (done, total, last label, Sweep.trouble so far)
LARGE_N_T = 100  # a grid finer than this, or a preparation longer than prep_cost.NOTE_S, is announced


class Backend(Protocol):
    """Where a sweep's jobs run: sweep/backends/local.py (forked workers) or
    sweep/backends/dask_sweep.py (a Dask cluster). The sweep plans and keeps records; a backend only runs."""

    name: str
    jobs: int  # worker processes: every record's `jobs`

    @property
    def description(self) -> str:
        """What the progress display says about it (-j N; the Dask dashboard's address)."""
        ...

    def execute(self, jobs: list[Job], context: SweepContext, hooks: Hooks) -> None: ...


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
        backend: Backend | None = None,
        forced: bool = False,
    ):
        self.config = config
        self.out_dir = out_dir
        self.repeats = repeats or config.repeats
        self.progress = progress or (lambda done, total, label, trouble: None)
        self.on_record = on_record or (lambda record: None)
        self.note = note or (lambda text: print(f"note: {text}", file=sys.stderr))
        self.backend: Backend = backend or LocalBackend(jobs)
        self.context = SweepContext(
            run_id or new_run_id(),
            self.backend.jobs,
            out_dir / "logs",
            config.max_rounds,
            config.certify,
            forced=forced,
        )
        held = read_records(out_dir) if resume else []
        self.done_keys = {record_key(r) for r in held}
        self.held_options = {without_options(record_key(r)): r["options"] for r in held}
        self.counts: Counter[str] = Counter()
        self.absent: dict[str, int] = {}  # "P1b ipopt: skipped: why" → how many records say it
        self.finished = self.total = 0

    @property
    def trouble(self) -> str:
        """The solves so far that did not end on their own, by status as the summary names them:
        "29 time_limit, 2 error" (killed at a limit; crashed or lost), or ""."""
        shown = [(status, self.counts[status]) for status in (Status.TIME_LIMIT, Status.ERROR)]
        return ", ".join(f"{n} {status}" for status, n in shown if n)

    def _finished(self, job: Job, record: Record) -> None:
        """A backend's job has ended: keep its record, show it."""
        self._keep(record)
        self.finished += 1
        self.progress(self.finished, self.total, f"{job.label}: {record.status}", self.trouble)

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
                held = self.held_options.get(without_options(key))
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
        prepared = prepared_within(instance, prepare_bound_s(self.config.time_limit_s))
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
        """A fine grid or a first compile takes minutes and GBs to prepare: say so before the silence."""
        grid = instance.grid
        steps = grid.n_steps if grid is not None else None
        cost = instance_cost(instance.scene, instance.part, steps)
        if cost.cpu_s > NOTE_S or (steps or 0) > LARGE_N_T:
            self.note(f"preparing {describe(instance)} takes {cost.words()}")

    def plan(self) -> list[Job]:
        """Every job not yet done, instance by instance (the backend prepares them)."""
        planned: list[Job] = []
        for spec in self.config.problems:
            for instance, grids in planned_instances(spec, self.config, self.context.run_id):
                if isinstance(instance, Skipped):
                    self._skip(instance, grids)
                    continue
                work = list(self._work(instance, grids))
                if work:
                    self._say_cost(instance)
                    planned.extend(Job(instance, *item) for item in work)
        return planned

    def execute(self) -> Counter[str]:
        try:
            with Interrupts() as interrupts:
                jobs = self.plan()
                self.total = len(jobs)
                self.progress(0, self.total, "", "")
                self.backend.execute(jobs, self.context, Hooks(self._finished, interrupts))
        finally:
            if (self.out_dir / RECORDS_JSONL).is_file():
                mark_contradicted(self.out_dir)  # dual bounds against the run's verified points
                write_csv(self.out_dir)  # once, from every line (also after Ctrl-C)
        return self.counts
