"""`aros-bench bench`: a sweep of problems × Δ × solvers × starts × repeats, each solve in its own
forked worker process under a wall-clock limit, records appended as they finish, resumable.

The parent builds and compiles each instance once; workers are forked from it and inherit the
compiled NLP. A worker that overruns its limit is killed (status time_limit); one that dies is
recorded as error with its signal. Ctrl-C stops the workers and keeps every finished record.
"""

from __future__ import annotations

import contextlib
import faulthandler
import json
import os
import resource
import select
import signal
import sys
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import ProblemSpec, SweepConfig
from .models.catalog import resolve_instance, resolve_scene
from .models.instance import Instance, bounce_posture_instance
from .motion import TimeGrid, time_grid
from .records import Record, append_record, read_records
from .reference import reference_theta_f
from .runner import Prepared, base_record, new_run_id, prepare, skipped_records, solve_one, start_points
from .scene import Scene
from .solvers import registry

KILL_GRACE_S = 5.0  # beyond the solver's own limit before the worker is killed
MIN_WORKER_MEMORY = 4 << 30


def worker_memory_cap(jobs: int) -> int:
    """Address space a worker may take (bytes): the machine's memory shared by the workers and the
    parent, so that one solver's growth (SCIP passes 13 GB on a Pb) cannot exhaust the machine."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    return max(MIN_WORKER_MEMORY, total // (jobs + 1))


@dataclass
class WorkerContext:
    """What a worker needs of its sweep: the prepared instances, the run id, -j and the out dir."""

    prepared: dict[tuple, Prepared]
    run_id: str
    jobs: int
    out_dir: Path


@dataclass(frozen=True)
class Task:
    key: tuple
    prepared_key: tuple
    solver: str
    options: dict[str, Any]
    start: int
    repeat: int
    time_limit_s: float


def resume_key(
    scene_sha256: str, part: str, n_steps: int | None, solver: str, options: dict, start: int, repeat: int
) -> tuple:
    return (scene_sha256, part, n_steps, solver, json.dumps(options, sort_keys=True), start, repeat)


def record_key(record: dict) -> tuple:
    return resume_key(
        record["scene_sha256"],
        record["part"],
        record["N_T"],
        record["solver"],
        record["options"],
        record["start"],
        record["repeat"],
    )


def _instances(
    spec: ProblemSpec, dts: tuple[float, ...], run_id: str, skip: Callable[[Scene, TimeGrid, str], None]
) -> Iterator[Instance]:
    scene, part = resolve_scene(spec.problem, spec.scene_file, None if spec.problem else spec.part)
    if part == "a":
        yield resolve_instance(scene, "a", None)
        return
    theta_f, reason = reference_theta_f(scene, run_id)
    for dt in dts:
        if theta_f is None:
            skip(scene, time_grid(dt), reason)
        else:
            yield bounce_posture_instance(scene, time_grid(dt), theta_f)


class Sweep:
    def __init__(
        self,
        config: SweepConfig,
        out_dir: Path,
        jobs: int,
        repeats: int | None,
        resume: bool,
        progress: Callable[[int, int, str], None] | None = None,
    ):
        self.config = config
        self.out_dir = out_dir
        self.jobs = jobs
        self.repeats = repeats or config.repeats
        self.progress = progress or (lambda done, total, label: None)
        self.run_id = new_run_id()
        self.done_keys = {record_key(r) for r in read_records(out_dir)} if resume else set()
        self.prepared: dict[tuple, Prepared] = {}
        self.counts: Counter[str] = Counter()

    def _keep(self, record: Record) -> None:
        append_record(self.out_dir, record)
        self.done_keys.add(record_key(json.loads(record.to_json())))
        self.counts[record.status] += 1

    def _skipped(self, scene: Scene, grid: TimeGrid, reason: str) -> None:
        for record in skipped_records(scene, grid, list(self.config.solvers), self.run_id, reason, self.jobs):
            if record_key(json.loads(record.to_json())) not in self.done_keys:
                self._keep(record)

    def tasks(self) -> list[Task]:
        tasks = []
        for spec in self.config.problems:
            for instance in _instances(spec, self.config.dts, self.run_id, self._skipped):
                grid = instance.grid
                n_steps = grid.n_steps if grid else None
                pkey = (instance.scene.sha256, instance.part, n_steps)
                for solver in self.config.solvers:
                    options = registry.get(solver).options.merge(solver, self.config.options.get(solver, {}))
                    for start in range(self.config.starts):
                        for repeat in range(self.repeats):
                            key = resume_key(
                                instance.scene.sha256, instance.part, n_steps, solver, options, start, repeat
                            )
                            if key in self.done_keys:
                                continue
                            if pkey not in self.prepared:
                                self.prepared[pkey] = prepare(instance)
                            tasks.append(
                                Task(
                                    key,
                                    pkey,
                                    solver,
                                    self.config.options.get(solver, {}),
                                    start,
                                    repeat,
                                    self.config.time_limit(solver, instance.part),
                                )
                            )
        return tasks

    def run(self) -> Counter[str]:
        tasks = deque(self.tasks())
        total = len(tasks)
        running: dict[int, _Worker] = {}
        finished = 0
        self.progress(0, total, "")
        try:
            while tasks or running:
                while tasks and len(running) < self.jobs:
                    worker = _Worker.start(self, tasks.popleft())
                    running[worker.pid] = worker
                for worker in _wait_any(list(running.values()), timeout=0.2):
                    del running[worker.pid]
                    self._keep(worker.record)
                    finished += 1
                    self.progress(finished, total, f"{worker.label}: {worker.record.status}")
                now = time.monotonic()
                for worker in [w for w in running.values() if now > w.deadline]:
                    worker.kill()
                    del running[worker.pid]
                    self._keep(worker.record)
                    finished += 1
                    self.progress(finished, total, f"{worker.label}: {worker.record.status}")
        except KeyboardInterrupt:
            for worker in running.values():
                worker.kill(keep=False)
            raise
        return self.counts


class _Worker:
    """One solve in a forked child; the record comes back through a pipe as a JSON line."""

    def __init__(self, sweep: Sweep | WorkerContext, task: Task, pid: int, pipe: int):
        self.sweep, self.task, self.pid, self.pipe = sweep, task, pid, pipe
        self.began = time.monotonic()
        self.deadline = self.began + task.time_limit_s + max(KILL_GRACE_S, 0.1 * task.time_limit_s)
        self.buffer = b""
        self.record: Record | None = None
        prepared = sweep.prepared[task.prepared_key]
        self.label = f"{prepared.instance.name} {task.solver} s{task.start} r{task.repeat}"

    @classmethod
    def start(cls, sweep: Sweep | WorkerContext, task: Task) -> _Worker:
        prepared = sweep.prepared[task.prepared_key]
        starts = start_points(prepared, task.start + 1)
        read_end, write_end = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the worker
            os.close(read_end)
            os.setpgid(0, 0)  # its own process group, so a kill reaches any solver subprocess too
            cap = worker_memory_cap(sweep.jobs)
            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
            faulthandler.disable()  # a crashing solver is a result here, not a traceback to print
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            code = 0
            try:
                record = solve_one(
                    prepared,
                    task.solver,
                    task.options,
                    task.time_limit_s,
                    sweep.run_id,
                    start=task.start,
                    start_free=starts[task.start],
                    repeat=task.repeat,
                    jobs=sweep.jobs,
                    log_dir=sweep.out_dir / "logs",
                )
                payload = (record.to_json() + "\n").encode()
                while payload:
                    payload = payload[os.write(write_end, payload) :]
            except BaseException:
                code = 1
            finally:
                os._exit(code)
        os.close(write_end)
        return cls(sweep, task, pid, read_end)

    def _fallback(self, status: str, message: str, cpu_s: float | None) -> Record:
        prepared = self.sweep.prepared[self.task.prepared_key]
        solver = registry.get(self.task.solver)
        options = solver.options.merge(self.task.solver, self.task.options)
        starts = start_points(prepared, self.task.start + 1)
        record = base_record(
            prepared,
            self.task.solver,
            self.sweep.run_id,
            repeat=self.task.repeat,
            start=self.task.start,
            start_x=starts[self.task.start],
            jobs=self.sweep.jobs,
            options=options,
            status=status,
            message=message,
        )
        record.solver_version = solver.version()
        record.cpu_s, record.wall_s = cpu_s, time.monotonic() - self.began
        return record

    def read(self) -> None:
        while True:
            chunk = os.read(self.pipe, 65536)
            if not chunk:
                return
            self.buffer += chunk

    def reap(self, status: int, usage) -> None:
        """The child has ended: turn what it sent (or how it died) into a record."""
        self.read()
        os.close(self.pipe)
        cpu = usage.ru_utime + usage.ru_stime
        text = self.buffer.decode(errors="replace").strip()
        if text:
            data = json.loads(text)
            self.record = Record(**data)
        elif os.WIFSIGNALED(status):
            name = signal.Signals(os.WTERMSIG(status)).name
            cap = worker_memory_cap(self.sweep.jobs) / (1 << 30)
            self.record = self._fallback(
                "error", f"worker killed by signal {name} (its memory cap is {cap:.1f} GiB)", cpu
            )
        else:
            code = os.WEXITSTATUS(status)
            self.record = self._fallback("error", f"worker exited with status {code} and no record", cpu)

    def kill(self, keep: bool = True) -> None:
        for kill in (lambda: os.killpg(self.pid, signal.SIGKILL), lambda: os.kill(self.pid, signal.SIGKILL)):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                kill()
        _, _, usage = os.wait4(self.pid, 0)
        if keep:
            self.record = self._fallback(
                "time_limit",
                f"killed at the wall-clock limit ({self.task.time_limit_s:g} s + grace)",
                usage.ru_utime + usage.ru_stime,
            )
        os.close(self.pipe)


def _wait_any(workers: list[_Worker], timeout: float) -> list[_Worker]:
    """Workers that have ended; reads their pipes meanwhile so none blocks on a full pipe."""
    if not workers:
        return []
    readable, _, _ = select.select([w.pipe for w in workers], [], [], timeout)
    for worker in workers:
        if worker.pipe in readable:
            chunk = os.read(worker.pipe, 65536)
            worker.buffer += chunk
    ended = []
    for worker in workers:
        pid, status, usage = os.wait4(worker.pid, os.WNOHANG)
        if pid:
            worker.reap(status, usage)
            ended.append(worker)
    return ended


def solve_isolated(context: WorkerContext, task: Task) -> Record:
    """One solve in a worker process, as a sweep runs it: killed at its wall-clock limit, a crash
    recorded as error, Ctrl-C stops it and leaves no record."""
    worker = _Worker.start(context, task)
    try:
        while True:
            if _wait_any([worker], timeout=0.2):
                return worker.record
            if time.monotonic() > worker.deadline:
                worker.kill()
                return worker.record
    except KeyboardInterrupt:
        worker.kill(keep=False)
        raise
