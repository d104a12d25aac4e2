"""The solve workers (sweep/worker.py): an interrupt or SIGTERM stops them and leaves no partial record,
nor a solver process or its files; a worker that raises, exits without a record or was reaped
already is reported as such."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from support.cli import start
from support.fake_solvers import FakeSolver
from support.interruptible import Process, finish, process, solve_workers, wait_for

from aros_bench.solvers import registry
from aros_bench.store.reading import read_records
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep
from aros_bench.sweep.worker import Interrupts


@pytest.mark.parametrize(
    ("command", "sig"),
    [
        (["run", "--problem", "P4b", "--dt", "0.025", "--solver", "scipy-trust-constr"], signal.SIGINT),
        (["bench", "--config", "CONFIG"], signal.SIGTERM),
    ],
    ids=["run-SIGINT", "bench-SIGTERM"],
)
def test_interrupt_stops_the_worker_and_writes_nothing_partial(tmp_path, command, sig):
    config = tmp_path / "slow.toml"
    config.write_text('problems = ["P4b"]\ndts = [0.025]\nsolvers = ["scipy-trust-constr"]\n')
    out = tmp_path / "out"
    scratch = tmp_path / "tmp"  # the CLI's TMPDIR: each worker's scratch folder is made in it
    scratch.mkdir()
    args = [a if a != "CONFIG" else str(config) for a in command]
    proc = start(*args, "--out", out, env={"TMPDIR": str(scratch)})  # a real process, to signal

    def started() -> list[Process]:
        return solve_workers(proc.pid) if list(scratch.glob("aros-worker-*")) else []

    # the worker has only begun a solve of tens of CPU seconds: the signal lands while it runs
    workers = wait_for("a solve worker forked by the command, with its scratch folder", started, proc)
    proc.send_signal(sig)
    err = finish(proc, f"the command to exit after {sig.name}")
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert read_records(out) == []
    assert not [w for w in workers if w.alive], "the parent exited, its solve worker still runs"
    assert not list(scratch.glob("aros-worker-*")), "the worker's scratch folder is left"


class SignalsWhenDropped:
    """Sends this process `sig` from its finalizer, where a handler's KeyboardInterrupt can only be
    reported as "Exception ignored" (with a traceback), never raised."""

    def __init__(self, sig: signal.Signals):
        self.sig = sig

    def __del__(self):
        os.kill(os.getpid(), self.sig)
        for _ in range(1000):  # the handler runs here, at the next bytecode boundary
            pass


class FailsWhenDropped:
    def __del__(self):
        raise ValueError("a finalizer's own error")


def _as_the_cli(signum, frame):
    raise KeyboardInterrupt  # cli/app.py: SIGTERM and SIGHUP stop a command as Ctrl-C does


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_inside_a_finalizer_stops_the_sweep_without_a_traceback(sig):
    reported = []
    hook, sys.unraisablehook = sys.unraisablehook, reported.append
    previous = signal.signal(signal.SIGTERM, _as_the_cli)
    try:
        with Interrupts() as interrupts:
            SignalsWhenDropped(sig)  # dropped at once: its __del__ runs on this line
            FailsWhenDropped()
            with pytest.raises(KeyboardInterrupt):
                interrupts.check()
        assert sys.unraisablehook == reported.append and signal.getsignal(signal.SIGTERM) is _as_the_cli
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = hook
    assert [type(u.exc_value) for u in reported] == [ValueError]  # other errors are still reported


def test_a_worker_that_raises_reports_the_exception():
    from aros_bench.sweep.worker import in_child

    def work() -> str:
        raise ValueError("the kinematics overflowed")

    outcome = in_child(work, limit_s=10.0, memory_cap=4 << 30)
    assert outcome.error == "ValueError: the kinematics overflowed"
    assert outcome.payload == "" and not outcome.timed_out


class Finalized:
    """Garbage only a collection reclaims (a cycle); its finalizer says in which process it ran."""

    def __init__(self, said: list[int]):
        self.said, self.me = said, self

    def __del__(self):
        self.said.append(os.getpid())


def test_a_worker_never_finalizes_what_its_parent_left_unreferenced():
    """A worker freezes what it inherits before it collects anything, so its collection does not
    finalize the parent's garbage (a Dask Client closing there waited ~10 s for an event loop a
    fork leaves behind); the parent still collects it."""
    import gc

    from aros_bench.sweep.worker import in_child

    said: list[int] = []
    gc.disable()  # no collection before the fork may take the garbage
    try:
        Finalized(said)

        def work() -> str:
            gc.collect()
            return ",".join(map(str, said)) or "none"

        outcome = in_child(work, limit_s=10.0, memory_cap=4 << 30)
    finally:
        gc.enable()
    assert outcome.payload == "none", outcome
    gc.collect()
    assert said == [os.getpid()]


def test_a_sweeps_parent_loads_each_solver_once_before_forking(tmp_path):
    """available() and version() (where a plugin loads its modules) run in the sweep's own process,
    once per solver however many jobs it has, so that its forked workers inherit what they load."""
    from aros_bench.solvers.base import Claim, SolveResult
    from aros_bench.sweep import jobs

    parent = os.getpid()
    asked: list[tuple[str, int]] = []  # a worker's appends stay in the worker

    class Counting(FakeSolver):
        name = "test-counting"

        def available(self):
            asked.append(("available", os.getpid()))
            return True, ""

        def version(self):
            asked.append(("version", os.getpid()))
            return "1"

        def solve(self, nlp, options, limits):
            return SolveResult(x=None, claim=Claim.FAILED, solver_status="nothing to find")

    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a", "P2a"]\nsolvers = ["test-counting"]\n')
    registry.register(Counting.name, Counting)
    jobs.load_solver.cache_clear()
    try:
        Sweep(load_config(config), tmp_path / "run", jobs=1, repeats=None, resume=False).execute()
    finally:
        registry.unregister(Counting.name)
        jobs.load_solver.cache_clear()
    assert len(read_records(tmp_path / "run")) == 2
    assert asked.count(("available", parent)) == 1 and asked.count(("version", parent)) == 1, asked


def test_abandoning_a_worker_already_reaped_is_harmless():
    from aros_bench.sweep.worker import Worker

    worker = Worker.start(lambda: "done", limit_s=10.0, memory_cap=4 << 30)
    outcome = wait_for("the worker to end", worker.poll)
    assert outcome.payload == "done"
    worker.abandon()  # the interrupt came after the worker was reaped: no ECHILD, no double close


def test_interrupting_a_sweep_kills_ampl_solvers_and_removes_their_files(tmp_path):
    pids = tmp_path / "pids"
    exe = tmp_path / "sleeper"
    # an AMPL-protocol solver that starts a child and waits on it, as a real one computing would
    exe.write_text(
        '#!/bin/sh\n[ "$1" = problem.nl ] || { echo sleeper; exit 0; }\n'
        f'echo $$ >> "{pids}"\nsleep 120 &\necho $! >> "{pids}"\nwait\n'
    )
    exe.chmod(0o755)
    config = tmp_path / "c.toml"
    config.write_text(f'problems = ["P1a"]\nsolvers = ["ampl:{exe}"]\ntime_limit_s = 100\n')
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    out = tmp_path / "o"
    # a real process, to signal
    proc = start(
        "bench", "--config", config, "--out", out, env={"TMPDIR": str(scratch)}, stdout=subprocess.DEVNULL
    )

    def both_started() -> list[Process]:
        text = pids.read_text() if pids.exists() else ""
        found = text.split()
        return [process(int(pid)) for pid in found] if len(found) == 2 and text.endswith("\n") else []

    started = wait_for("the solver and its child to write their pids", both_started, proc)
    assert all(p.alive for p in started)
    assert any(scratch.iterdir()), "the worker's scratch folder (holding problem.nl) should exist"
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the sweep to exit after SIGINT")
    assert proc.returncode == 130, err
    wait_for(
        "every process the solve started to die with it",
        lambda: not any(p.alive for p in started),
        timeout_s=60,
    )
    assert not list(scratch.iterdir()), "and its temporary files go"
    assert not read_records(out), "an interrupted solve leaves no record"


class ExitsQuietly(FakeSolver):
    """Ends its worker as a solver does that outgrows the address-space cap inside C code."""

    name = "test-exits"

    def solve(self, nlp, options, limits):
        os._exit(1)


def test_a_worker_that_exits_without_a_record_names_the_memory_cap(tmp_path):
    """Item 29: "exited with status 1 and no record" alone did not say a cap was in force."""
    from aros_bench.store.reading import read_records

    registry.register(ExitsQuietly.name, ExitsQuietly)
    try:
        config = tmp_path / "c.toml"
        config.write_text('problems = ["P1a"]\nsolvers = ["test-exits"]\n')
        Sweep(load_config(config), tmp_path / "run", jobs=1, repeats=None, resume=False).execute()
    finally:
        registry.unregister(ExitsQuietly.name)
    (record,) = read_records(tmp_path / "run")
    assert record["status"] == "error" and "memory cap is" in record["message"]
