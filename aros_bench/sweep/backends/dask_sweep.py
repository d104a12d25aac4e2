"""The Dask backend of a sweep (`bench --backend dask`; sweep/backends/dask_cluster.py connects it).

The client — this process — plans, submits a window of tasks (sweep/backends/dask_task.solve_task), and
alone writes the records and the solvers' logs, one whole line per finished task, as the local
backend does. A task whose Dask worker died is resubmitted once by the client, then recorded as
error with the reason; the task's own start ledger keeps that cap on clusters whose scheduler
retries by itself. A worker that joined with another aros-bench is retired from the cluster and
its task goes elsewhere.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import time
import warnings
from collections import deque
from collections.abc import Callable
from concurrent.futures import CancelledError
from typing import Any

from ...errors import UserError
from ...judge.status import Status
from ...problem.scene import scene_file_label
from ...store.files import write_bytes_atomic
from ...store.records import Record, provenance
from ..jobs import Hooks, Job, SweepContext, unsolved_record
from ..worker import Interrupts
from .dask_task import ATTEMPTS, OtherVersion, TaskResult, attempts_topic, solve_task, worker_identity

WINDOW_PER_WORKER = 4  # tasks submitted ahead per worker thread, so that none waits for the client
REFRESH_S = 2.0  # how often the window and `jobs` follow workers joining or leaving
MAX_SUBMISSIONS = 5  # of one job, however often workers die before it even starts
WORKERS_TIMEOUT_S = 120.0  # how long a sweep waits while the cluster has no worker at all


class DaskBackend:
    """A connected Dask client. `jobs` is the number of worker processes: the count when the sweep
    began, which each record then carries as it was when its task was submitted."""

    name = "dask"

    def __init__(self, client: Any, dashboard: str | None):
        self.client = client
        self.dashboard = dashboard
        self.jobs = len(self.client.nthreads())

    @property
    def description(self) -> str:
        board = f", dashboard {self.dashboard}" if self.dashboard else ""
        return f"dask, {self.jobs} worker{'' if self.jobs == 1 else 's'}{board}"

    def execute(self, jobs: list[Job], context: SweepContext, hooks: Hooks) -> None:
        run = _Run(self.client, context, hooks.finished)
        try:
            run.loop(deque(enumerate(jobs)), hooks.interrupts)
        finally:  # Ctrl-C included: nothing of this sweep stays queued on the cluster
            if run.running and self.client.status == "running":
                self.client.cancel(list(run.running), force=True)


class _Run:
    """One sweep's tasks in flight: future → (job index, job, submissions so far)."""

    def __init__(self, client: Any, context: SweepContext, finished: Callable[[Job, Record], None]):
        self.client, self.context, self.finished = client, context, finished
        self.running: dict[Any, tuple[int, Job, int]] = {}
        self.identity = worker_identity()
        self.retired: set[str] = set()
        self.checked = set(client.nthreads())  # workers whose identity the connection checked
        self.threads = 1
        self.alone_since: float | None = None  # when the cluster last lost its last worker

    def follow_workers(self) -> None:
        """The window and the records' `jobs` follow the workers that are there now."""
        threads = self.client.nthreads()
        self.threads = max(1, sum(threads.values()))
        self.check(set(threads) - self.checked)
        if threads:
            self.context = dataclasses.replace(self.context, jobs=len(threads))
            self.alone_since = None
        elif self.alone_since is None:
            self.alone_since = time.monotonic()
        elif time.monotonic() - self.alone_since > WORKERS_TIMEOUT_S:
            raise UserError(
                f"the Dask cluster has had no worker for {WORKERS_TIMEOUT_S:g} s; the records of the "
                "solves that finished are kept: continue with bench --resume"
            )

    def check(self, joined: set[str]) -> None:
        """Workers that joined since: one that runs another aros-bench, or cannot run it at all,
        is retired before it takes a task (solve_task checks again, in case one slips through)."""
        if not joined:
            return
        found = self.client.run(worker_identity, workers=sorted(joined), on_error="return")
        for address, theirs in found.items():
            if theirs != self.identity:
                self.retire(address, f"Dask worker {address} runs {theirs}, the client {self.identity}")
        self.checked |= joined

    def submit(self, index: int, job: Job, submitted: int) -> None:
        topic = attempts_topic(self.context.run_id, index)
        key = f"{topic}:a{submitted + 1}"
        future = self.client.submit(
            solve_task, job, self.context, topic, self.identity, key=key, pure=False, retries=0
        )
        self.running[future] = (index, job, submitted + 1)

    def loop(self, queue: deque[tuple[int, Job]], interrupts: Interrupts) -> None:
        from distributed import wait

        refreshed = -REFRESH_S
        while queue or self.running:
            interrupts.check()
            self.connected()
            if time.monotonic() - refreshed > REFRESH_S:
                self.follow_workers()
                refreshed = time.monotonic()
            while queue and len(self.running) < WINDOW_PER_WORKER * self.threads:
                self.submit(*queue.popleft(), submitted=0)
            with contextlib.suppress(TimeoutError, CancelledError):  # a cancelled task: below
                wait(list(self.running), timeout=0.2, return_when="FIRST_COMPLETED")
            for future in [f for f in self.running if f.done()]:
                self.connected()
                self.ended(future)

    def connected(self) -> None:
        """Without its scheduler a sweep cannot go on; what finished is kept, --resume runs the rest."""
        if self.client.status != "running":
            raise UserError(
                f"lost the Dask scheduler (the client is {self.client.status}); the records of the "
                "solves that finished are kept: continue with bench --resume"
            )

    def ended(self, future: Any) -> None:
        index, job, submitted = self.running.pop(future)
        result, exception = _outcome(future)
        if result is not None:
            record = _client_record(job, result) if result.record else self.lost(job, result.died_on)
            self.keep(job, record, result)
            return
        why = "each time its Dask worker went away before it started"
        if isinstance(exception, OtherVersion):
            self.retire(*exception.args)
            why = "each Dask worker it reached ran another aros-bench"
        elif not _worker_lost(exception):
            message = f"the Dask task failed: {type(exception).__name__}: {exception}"
            self.keep(job, unsolved_record(job, self.context, Status.ERROR, message))
            return
        started = tuple(m for _, m in self.client.get_events(attempts_topic(self.context.run_id, index)))
        if len(started) < ATTEMPTS and submitted < MAX_SUBMISSIONS:
            self.submit(index, job, submitted)  # the client's retry (or a start lost with its worker)
        else:
            self.keep(job, self.lost(job, started, f"submitted {submitted} times, {why}"))

    def retire(self, address: str, message: str) -> None:
        """A worker that joined with another aros-bench leaves the cluster; its task goes elsewhere."""
        if address not in self.retired:
            self.retired.add(address)
            warnings.warn(f"{message}: retiring it from the cluster", stacklevel=1)
            self.client.retire_workers(workers=[address], close_workers=True)

    def lost(self, job: Job, started: tuple[dict, ...], unstarted: str = "") -> Record:
        """The error record of a job whose workers kept dying (its `host`: the last one's), or
        that never started (`unstarted` says why)."""
        if started:
            workers = ", ".join(m["worker"] for m in started)
            count = "once" if len(started) == 1 else f"{len(started)} times"
            message = f"the Dask worker running it died {count} ({workers}); not run again"
        else:
            message = unstarted
        record = unsolved_record(job, self.context, Status.ERROR, message)
        record.provenance = {**provenance(), "host": started[-1]["host"] if started else None}
        return record

    def keep(self, job: Job, record: Record, result: TaskResult | None = None) -> None:
        log_dir = self.context.log_dir
        for name, data in (result.logs if result else {}).items():
            if log_dir is not None and "/" not in name and name not in ("", ".", ".."):
                write_bytes_atomic(log_dir / name, data)
        self.finished(job, record)


def _client_record(job: Job, result: TaskResult) -> Record:
    """The worker's record, its scene named as this client names it (a packaged scene's path
    differs between hosts; its label problems/… does not)."""
    record = Record(**json.loads(result.record))
    record.scene_file = scene_file_label(job.instance.scene.file)
    return record


def _outcome(future: Any) -> tuple[TaskResult | None, BaseException | None]:
    """(what the task returned, None) or (None, the exception it ended with; None when it was
    cancelled or lost, its result included: a worker can die between finishing and sending)."""
    if future.status == "finished":
        with contextlib.suppress(Exception):
            return future.result(), None
        return None, None
    return None, future.exception() if future.status == "error" else None


def _worker_lost(exception: BaseException | None) -> bool:
    """A task that ended because its Dask worker went away (or was cancelled with it)."""
    from distributed import KilledWorker

    return exception is None or isinstance(exception, KilledWorker)
