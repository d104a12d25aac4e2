"""The default backend: -j forked worker processes on this machine (sweep/worker.py).

The parent prepares every instance first (and any .nl that several jobs read), so that each worker
forked after it inherits the compiled NLP; while workers run, the parent only schedules.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable

from ...nlp.prepared import instance_key
from ...store.records import Record
from ..jobs import Hooks, Job, SweepContext, job_record, prepares, share_preparation, start_job, warm
from ..prep_bound import prepared_within
from ..prep_cost import instance_cost, prepare_bound_s
from ..worker import Interrupts, Worker, wait_any


class LocalBackend:
    """Forked worker processes, `jobs` at once."""

    name = "local"

    def __init__(self, jobs: int):
        self.jobs = jobs

    @property
    def description(self) -> str:
        return f"-j {self.jobs}"

    def execute(self, jobs: list[Job], context: SweepContext, hooks: Hooks) -> None:
        """Run every job; `hooks.finished(job, record)` for each as it ends. On any exception (Ctrl-C
        included) every running worker is killed before it propagates."""
        by_instance: dict[tuple, list[Job]] = {}
        for job in jobs:
            by_instance.setdefault(instance_key(job.instance), []).append(job)
        for siblings in by_instance.values():  # built here, once, so that every worker inherits it
            prepare_bounded(siblings, context.forced)
        for job in jobs:
            warm(job)
        _share(jobs)
        running: list[tuple[Worker, Job]] = []
        try:
            _loop(deque(jobs), running, context, hooks.finished, hooks.interrupts)
        except BaseException:  # Ctrl-C, SIGTERM/SIGHUP, a full disk: no worker outlives the sweep
            for worker, _ in running:
                worker.abandon()
            raise


def _loop(
    queue: deque[Job],
    running: list[tuple[Worker, Job]],
    context: SweepContext,
    finished: Callable[[Job, Record], None],
    interrupts: Interrupts,
) -> None:
    while queue or running:
        interrupts.check()
        while queue and len(running) < context.jobs:
            job = queue.popleft()
            running.append((start_job(job, context), job))
        ended = dict(wait_any([w for w, _ in running], timeout=0.2))
        for worker, job in [pair for pair in running if pair[0] in ended]:
            running.remove((worker, job))
            finished(job, job_record(job, context, ended[worker]))


def prepare_bounded(siblings: list[Job], forced: bool) -> None:
    """The jobs' one instance prepared under its bound (sweep/prep_cost.py): the largest solve
    limit of the jobs on it, at least PREPARE_MIN_S, or with --force twice its estimate."""
    instance = siblings[0].instance
    cost = instance_cost(instance.scene, instance.part, instance.grid.n_steps if instance.grid else None)
    bound = prepare_bound_s(max(j.time_limit_s for j in siblings), cost, forced)
    advice = f"it was estimated at {cost.words()}"
    advice += "" if forced else "; --force raises the bound to twice the estimate"
    prepared_within(instance, bound, any(j.grid == "adaptive" for j in siblings), advice)


def _share(jobs: list[Job]) -> None:
    """Problem-only preparation (a .nl) that several jobs read is done here, before any worker
    starts; a .nl only one job reads is written by its worker, in parallel with the others."""

    def point(job: Job) -> tuple:
        return instance_key(job.instance), job.start, job.perturbation

    preparing = {solver for solver in {job.solver for job in jobs} if prepares(solver)}  # asked once each
    users = Counter(point(job) for job in jobs if job.solver in preparing)
    done: set[tuple] = set()
    for job in jobs:
        key = point(job)
        if users[key] > 1 and key not in done and job.solver in preparing:
            share_preparation(job)
            done.add(key)
