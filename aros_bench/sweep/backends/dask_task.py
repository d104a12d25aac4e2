"""What one Dask task runs on its worker: the same isolated solve as the local backend (a forked
process with a hard wall-clock kill and a memory cap, sweep/worker.py), so that a hanging or
crashing solver costs one task, never the Dask worker's life. It sends back the record's line and
the solver's log; it writes nothing where the client keeps its records.

A job runs at most twice: once, and once more if the Dask worker running it died. Every attempt
logs its start on the scheduler (a Dask event under the job's topic) before it solves; an attempt
that finds two starts there refuses to run. So the cap holds whoever resubmits the job — this
sweep's client after a KilledWorker, or an external scheduler under its own allowed-failures.
"""

from __future__ import annotations

import dataclasses
import shutil
import signal
import tempfile
import time
from dataclasses import dataclass
from functools import cache
from importlib.metadata import version
from pathlib import Path
from typing import Any

from ...nlp.prepared import forget_prepared
from ...store.records import provenance
from ..jobs import Job, SweepContext, prepares, share_preparation, solve_isolated, warm

ATTEMPTS = 2  # runs of one job: the first, and one more after its Dask worker died
KEEP_PREPARED = 8  # instances a Dask worker keeps prepared (a sweep runs them instance by instance)


@dataclass(frozen=True)
class TaskResult:
    record: str  # the record's JSON line; "" when the attempt refused to run
    logs: dict[str, bytes]  # file name → contents of the solver's log
    worker: str  # the Dask worker's address
    died_on: tuple[dict, ...] = ()  # when it refused: the start events of the attempts before


class OtherVersion(Exception):
    """This Dask worker runs another aros-bench than the client (it joined after the check)."""


def attempts_topic(run_id: str, index: int) -> str:
    """The Dask event topic where the attempts of job `index` of a run log their starts."""
    return f"aros-bench:{run_id}:{index}"


def host_of(address: str) -> str:
    """`tcp://10.0.0.7:40111` → `10.0.0.7` (a Dask worker's host, as the scheduler knows it)."""
    return address.split("://", 1)[-1].rsplit(":", 1)[0]


def solve_task(job: Job, context: SweepContext, topic: str, identity: dict) -> TaskResult:
    """Solve one job on this Dask worker (sweep/jobs.solve_isolated), its log sent back."""
    from distributed import get_client, get_worker

    worker, client = get_worker(), get_client()
    if worker_identity() != identity:
        theirs = worker_identity()
        raise OtherVersion(
            worker.address, f"Dask worker {worker.address} runs {theirs}, the client {identity}"
        )
    earlier = tuple(message for _, message in client.get_events(topic))
    if len(earlier) >= ATTEMPTS:
        return TaskResult("", {}, worker.address, earlier)
    start = {"worker": worker.address, "host": provenance()["host"]}
    client.log_event(topic, start)  # a round trip: logged before the solve
    logs = Path(tempfile.mkdtemp(prefix="aros-logs-"))
    try:
        here = dataclasses.replace(
            context, log_dir=logs, workers_on_host=_solves_on_this_host(client, worker.address)
        )
        if job.grid == "adaptive":
            job.prepared.assembly  # noqa: B018 (built before the fork, once per worker)
        if prepares(job.solver):
            share_preparation(job)  # the .nl, once per worker and start (inherited by the fork)
        warm(job)
        record = solve_isolated(job, here)
        return TaskResult(record.to_json(), {p.name: p.read_bytes() for p in logs.iterdir()}, worker.address)
    finally:
        shutil.rmtree(logs, ignore_errors=True)
        forget_prepared(KEEP_PREPARED)


HOST_COUNT_S = 30.0  # how long a worker trusts its count of the solves its host runs at once
_host_count: list[tuple[float, int]] = []  # (when, count), this process's


def _solves_on_this_host(client: Any, address: str) -> int:
    """The threads of the Dask workers on this worker's host (asked of the scheduler, at most every
    30 s): the solves that may run here at once, which share the host's memory."""
    now = time.monotonic()
    if not _host_count or now - _host_count[0][0] > HOST_COUNT_S:
        threads = client.nthreads()
        count = sum(n for other, n in threads.items() if host_of(other) == host_of(address))
        _host_count[:] = [(now, max(1, count))]
    return _host_count[0][1]


@cache
def worker_identity() -> dict:
    """What this process runs: the client checks every Dask worker's against its own."""
    return {"aros-bench": version("aros-bench"), "git_commit": provenance()["git_commit"]}


def dask_setup(worker: object) -> None:
    """The preload of a LocalCluster's workers (sweep/backends/dask_sweep.py): they share the client's
    terminal, and a Ctrl-C there is the client's to handle (it closes the cluster); the workers would
    only print tracebacks. Not meant for the workers of an external cluster."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
