"""Sweeps on Dask distributed (issue 14): the same records as the local backend, a killed Dask worker
costs no record, Ctrl-C leaves whole lines and --resume finishes on either backend, bad input is one
line. Every cluster here listens on 127.0.0.1 only."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2, start
from support.dask_preload import KILLER
from support.dask_preload import register as register_killer
from support.interruptible import WAIT_S, finish, wait_for
from support.paths import REPO

from aros_bench.solvers import registry
from aros_bench.store.reading import read_records
from aros_bench.store.view import record_key
from aros_bench.sweep.backends.dask_cluster import dask_backend
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep

pytest.importorskip("distributed")

CI_CONFIG = REPO / "configs" / "ci.toml"
ON_DASK = ["--backend", "dask", "--scheduler", "local:2"]
DASK_SCRIPT = str(Path(sys.executable).with_name("dask"))
LOOPBACK_DASHBOARD = ["--dashboard-address", "127.0.0.1:0"]  # --no-dashboard still binds 0.0.0.0
# Twelve solves of about a second each: enough for a worker to die in the middle of one.
PB_CONFIG = """
problems = ["P1b", "P2b", "P3b", "P4b"]
dts = [0.05]
solvers = ["ipopt", "uno-filtersqp", "scipy-slsqp"]
"""


def free_loopback_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_for_port(port: int, timeout_s: float = WAIT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as sock:
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    pytest.fail(f"nothing listens on 127.0.0.1:{port} after {timeout_s:g} s")


class Cluster:
    """A `dask scheduler` and `dask worker` processes on 127.0.0.1, stopped at the end."""

    def __init__(self, tmp_path: Path, scheduler_env: dict[str, str] | None = None):
        self.port = free_loopback_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.tmp_path = tmp_path
        self.processes: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        env = {**os.environ, "DASK_LOGGING__DISTRIBUTED": "critical", **(scheduler_env or {})}
        self._start(
            [DASK_SCRIPT, "scheduler", "--host", "127.0.0.1", "--port", str(self.port), *LOOPBACK_DASHBOARD],
            env,
        )
        wait_for_port(self.port)

    def _start(self, command: list[str], env: dict[str, str]) -> subprocess.Popen:
        log = open(self.tmp_path / f"dask-{len(self.processes)}.log", "w")  # noqa: SIM115
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=REPO / "tests")
        self.processes.append(process)
        return process

    def add_workers(self, count: int, nanny: bool = False) -> None:
        env = {**os.environ, "DASK_LOGGING__DISTRIBUTED": "critical", "PYTHONPATH": str(REPO / "tests")}
        for _ in range(count):
            command = [DASK_SCRIPT, "worker", self.address, "--nthreads", "1", "--host", "127.0.0.1"]
            command += [*LOOPBACK_DASHBOARD, "--nanny" if nanny else "--no-nanny"]
            command += ["--preload", "support.dask_preload"]
            self.workers.append(self._start(command, env))

    def wait_for_workers(self, count: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=120) as client:
            client.wait_for_workers(count, timeout=WAIT_S)

    def jobs_started_twice(self) -> int:
        """Jobs of any sweep on this cluster whose start the ledger holds twice
        (sweep/backends/dask_task.py)."""
        from distributed import Client

        with Client(self.address, timeout=120) as client:
            events = client.get_events()
        return sum(
            1 for topic, found in events.items() if topic.startswith("aros-bench:") and len(found) == 2
        )

    def stop(self) -> None:
        for process in self.processes:
            process.kill()
        for process in self.processes:
            process.wait(timeout=30)


@pytest.fixture
def cluster(tmp_path):
    made: list[Cluster] = []

    def start(workers: int, nanny: bool = False, scheduler_env: dict[str, str] | None = None) -> Cluster:
        made.append(Cluster(tmp_path, scheduler_env))
        made[-1].add_workers(workers, nanny)
        made[-1].wait_for_workers(workers)
        return made[-1]

    yield start
    for each in made:
        each.stop()


def lines(out: Path) -> list[dict]:
    """Every line of records.jsonl, each of which must be one whole JSON object."""
    text = (out / "records.jsonl").read_text()
    assert text.endswith("\n")
    return [json.loads(line) for line in text.splitlines()]


def wait_for_records(out: Path, count: int, proc: subprocess.Popen) -> None:
    wait_for(f"{count} records in {out}", lambda: len(read_records(out)) >= count, proc)


def pb_bench(tmp_path: Path, out: Path) -> list[object]:
    """The arguments of `aros-bench bench` of PB_CONFIG (twelve solves) into `out`, without a
    backend's flags."""
    config = tmp_path / "pb.toml"
    config.write_text(PB_CONFIG)
    return ["bench", "--config", config, "--out", out]


def no_duplicates(records: list[dict]) -> None:
    repeated = [key for key, n in Counter(map(record_key, records)).items() if n > 1]
    assert not repeated, repeated


def test_local_cluster_gives_the_records_of_the_local_backend(tmp_path):
    local, dask = tmp_path / "local", tmp_path / "dask"
    assert aros("bench", "--config", CI_CONFIG, "-j", "2", "--out", local).code == 0
    on_dask = aros(
        "bench", "--config", CI_CONFIG, "--backend", "dask", "--scheduler", "local:2", "--out", dask
    )
    assert on_dask.code == 0, on_dask.err
    assert "dask, 2 workers, dashboard http://127.0.0.1:" in on_dask.err
    a, b = lines(local), lines(dask)
    assert len(a) == len(b) == 48
    no_duplicates(b)
    by_key = {record_key(r): r for r in a}
    for record in b:
        twin = by_key[record_key(record)]
        assert record["status"] == twin["status"], record["problem"]
        assert record["M"] == twin["M"] and record["collision_free"] == twin["collision_free"]
        if twin["objective"] is None:
            assert record["objective"] is None
        else:
            assert abs(record["objective"] - twin["objective"]) <= 1e-12
        assert record["jobs"] == 2 and record["provenance"]["host"] == socket.gethostname()
        assert record["scene_file"] == twin["scene_file"]
    assert sorted(p.name for p in (dask / "logs").iterdir()) == sorted(
        p.name for p in (local / "logs").iterdir()
    )
    assert (dask / "records.csv").is_file()


def test_a_killed_dask_worker_costs_no_record(tmp_path, cluster):
    """Both ways a job comes back after its worker dies: the scheduler retrying it (allowed-failures
    3, dask's default) and, with allowed-failures 0, this client resubmitting it."""
    for allowed in ("3", "0"):
        here = cluster(2, scheduler_env={"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": allowed})
        out = tmp_path / f"out{allowed}"
        proc = start(*pb_bench(tmp_path, out), "--backend", "dask", "--scheduler", here.address)
        wait_for_records(out, 2, proc)
        here.workers[0].kill()  # mid-solve: each solve takes about a second
        err = finish(proc, "the sweep to finish on the worker left")
        assert proc.returncode == 0, err
        records = lines(out)
        assert len(records) == 12, err
        no_duplicates(records)
        assert not [r for r in records if r["status"] == "error"], err
        assert here.jobs_started_twice() >= 1  # the kill did land in the middle of a task


def test_a_lost_scheduler_stops_the_sweep_with_one_line_and_keeps_what_finished(tmp_path, cluster):
    here = cluster(1)
    out = tmp_path / "out"
    proc = start(*pb_bench(tmp_path, out), "--backend", "dask", "--scheduler", here.address)
    wait_for_records(out, 2, proc)
    here.processes[0].kill()  # the scheduler
    err = finish(proc, "the sweep to stop once its scheduler is gone")
    assert proc.returncode == 2, err
    assert "Traceback" not in err and "ERROR" not in err, err
    assert err.strip().splitlines()[-1].startswith("aros-bench: error: lost the Dask scheduler"), err
    assert 2 <= len(lines(out)) < 12


@pytest.mark.parametrize("allowed_failures", ["3", "0"])  # the scheduler retries; the client does
def test_a_job_whose_worker_dies_twice_is_recorded_as_error(tmp_path, cluster, allowed_failures):
    env = {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": allowed_failures}
    here = cluster(1, nanny=True, scheduler_env=env)  # the nanny brings each killed worker back
    register_killer()
    try:
        config = tmp_path / "killer.toml"
        config.write_text(f'problems = ["P1a"]\nsolvers = ["{KILLER}", "ipopt"]\n')
        with dask_backend(here.address) as backend:
            sweep = Sweep(load_config(config), tmp_path / "out", 1, None, False, backend=backend)
            sweep.execute()
    finally:
        registry.unregister(KILLER)
    records = {r["solver"]: r for r in lines(tmp_path / "out")}
    assert len(records) == 2 and records["ipopt"]["status"] == "optimal"
    lost = records[KILLER]
    assert lost["status"] == "error" and "died 2 times" in lost["message"], lost["message"]
    assert lost["provenance"]["host"] == socket.gethostname()  # where it last ran
    assert here.jobs_started_twice() == 1


@pytest.mark.parametrize(("first", "then"), [(ON_DASK, []), ([], ON_DASK)], ids=["dask-local", "local-dask"])
def test_ctrl_c_leaves_whole_lines_and_resume_finishes_on_the_other_backend(tmp_path, first, then):
    out = tmp_path / "out"
    command = pb_bench(tmp_path, out)
    proc = start(*command, *first)  # a real process: it is sent SIGINT
    wait_for_records(out, 2, proc)
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the sweep to exit after SIGINT")
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().endswith("aros-bench: interrupted"), err
    before = lines(out)
    assert 2 <= len(before) < 12
    finished = aros(*command, "--resume", *then)
    assert finished.code == 0, finished.err
    after = lines(out)
    assert len(after) == 12 and after[: len(before)] == before
    no_duplicates(after)


def _one_line_exit_2(args: list[str], limit_s: float = 10.0) -> str:
    """The command's one line on stderr, exit status 2, within `limit_s` of main()'s start (the
    interpreter's start-up and the imports before main are not what these tests bound)."""
    began = time.monotonic()
    ran = aros(*args)
    took = time.monotonic() - began
    assert_one_line_exit_2(ran)
    assert took < limit_s, f"{took:.1f} s"
    return ran.err


BAD_BACKEND = [
    (["--backend", "dask", "--scheduler", "local:0"], "local:N needs N ≥ 1"),
    (["--backend", "dask", "--scheduler", "local:two"], "local:N needs N ≥ 1"),
    (["--backend", "dask", "--scheduler", "local:100000"], "worker processes per core"),
    (["--backend", "slurm"], "'slurm' is not one of"),
    (["--scheduler", "local:2"], "--scheduler needs --backend dask"),
    (["--backend", "dask"], "--backend dask needs --scheduler"),
    (["--backend", "dask", "--scheduler", "local:2", "-j", "2"], "-j is the local backend's pool"),
]


@pytest.mark.parametrize(("extra", "says"), BAD_BACKEND, ids=[" ".join(extra) for extra, _ in BAD_BACKEND])
def test_bad_backend_input_is_one_line(tmp_path, extra, says):
    out = tmp_path / "out"
    err = _one_line_exit_2(["bench", "--config", str(CI_CONFIG), "--out", str(out), *extra])
    assert says in err
    assert not out.exists()


def test_an_unreachable_scheduler_is_one_line_within_10_s(tmp_path):
    port = free_loopback_port()  # nothing listens there
    out = tmp_path / "out"
    args = ["bench", "--config", str(CI_CONFIG), "--out", str(out), "--backend", "dask"]
    err = _one_line_exit_2([*args, "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert f"tcp://127.0.0.1:{port}: no Dask scheduler answered" in err
    assert not out.exists()


PREPARED: list[str] = []  # what `prepare` built in this process (each forked worker has its own)


def prepared_here() -> list[str]:
    return list(PREPARED)


def test_each_worker_prepares_an_instance_once_not_once_per_task(tmp_path, monkeypatch):
    import aros_bench.nlp.prepared as prepare_module

    original = prepare_module.prepare

    def counting(instance):
        PREPARED.append(instance.name)
        return original(instance)

    monkeypatch.setattr(prepare_module, "prepare", counting)  # before the workers are forked
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P1b"]\ndts = [0.1]\nsolvers = ["ipopt", "scipy-slsqp"]\nstarts = 3\n'
    )
    with dask_backend("local:2") as backend:
        Sweep(load_config(config), tmp_path / "out", 1, None, False, backend=backend).execute()
        per_worker = backend.client.run(prepared_here)
    assert PREPARED == []  # the client prepared nothing
    assert len(lines(tmp_path / "out")) == 12  # 2 instances × 2 solvers × 3 starts
    for names in per_worker.values():
        assert sorted(names) == sorted(set(names)) and set(names) <= {"P1a", "P1b"}, per_worker


def test_a_record_from_another_host_names_its_scene_as_the_client_does(tmp_path):
    from aros_bench.judge.solve import base_record
    from aros_bench.models.catalog import resolve_instance, resolve_scene
    from aros_bench.sweep.backends.dask_sweep import _client_record
    from aros_bench.sweep.backends.dask_task import TaskResult
    from aros_bench.sweep.jobs import Job

    scene, part = resolve_scene("P1a", None, None)
    job = Job(resolve_instance(scene, part, None), "ipopt", {}, 0, 0, 60.0)
    there = base_record(job.prepared, "ipopt", "run")
    there.scene_file = "/home/elsewhere/venv/lib/aros_bench/problems/P1.toml"  # the worker's install
    record = _client_record(job, TaskResult(there.to_json(), {}, "tcp://127.0.0.1:1"))
    assert record.scene_file == "problems/P1.toml"


def test_a_worker_of_another_version_is_retired_and_runs_nothing(tmp_path, monkeypatch):
    """The client's identity made to differ from its workers' (as a node that joined with another
    commit would): each first task is refused, its worker retired; with none left, one line."""
    import aros_bench.sweep.backends.dask_sweep as backend_module
    from aros_bench.errors import UserError

    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    with dask_backend("local:2") as backend:
        monkeypatch.setattr(backend_module, "worker_identity", lambda: {"aros-bench": "another"})
        monkeypatch.setattr(backend_module, "WORKERS_TIMEOUT_S", 3.0)
        sweep = Sweep(load_config(config), tmp_path / "out", 1, None, False, backend=backend)
        with (
            pytest.warns(UserWarning, match="retiring it from the cluster"),
            pytest.raises(UserError) as raised,
        ):
            sweep.execute()
        assert backend.client.nthreads() == {}
    assert "no worker for 3 s" in str(raised.value)
    assert read_records(tmp_path / "out") == []
