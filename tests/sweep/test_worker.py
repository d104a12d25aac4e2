"""cpu_s is the solver call alone; interrupts and SIGTERM stop workers and leave no partial record."""

import os
import signal
import subprocess
import sys
import time

import pytest
from support.fake_solvers import FakeSolver
from support.interruptible import Process, finish, sigint_default, solve_workers, wait_for

from aros_bench.judge.solve import solve_one
from aros_bench.nlp.prepared import prepare
from aros_bench.problem.instance import final_posture_instance
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, SolveResult
from aros_bench.store.reading import read_records
from aros_bench.sweep.worker import Interrupts


class SlowSetup(FakeSolver):
    """Test plugin: 0.3 s of CPU in setup (as casadi generating derivative code), a quick solve."""

    name = "test-slow-setup"

    def setup(self, nlp, options, limits):
        began = time.process_time()
        while time.process_time() - began < 0.3:
            pass

    def solve(self, nlp, options, limits):
        return SolveResult(x=nlp.x0.copy(), claim=Claim.CONVERGED, solver_status="done")


@pytest.fixture
def slow_setup():
    registry.register("test-slow-setup", SlowSetup)
    yield "test-slow-setup"
    registry.unregister("test-slow-setup")


def test_setup_is_booked_under_build_s_not_cpu_s(scenes, slow_setup):
    prepared = prepare(final_posture_instance(scenes["P1"]))
    record = solve_one(prepared, slow_setup, None, 10.0, "t")
    assert record.cpu_s < 0.1
    assert record.build_s >= prepared.build_s + 0.29


@pytest.mark.parametrize(
    ("command", "sig"),
    [
        (["run", "--problem", "P4b", "--dt", "0.025", "--solver", "scipy-trust-constr"], signal.SIGINT),
        (["bench", "--config", "CONFIG"], signal.SIGTERM),
    ],
)
def test_interrupt_stops_the_worker_and_writes_nothing_partial(tmp_path, command, sig):
    config = tmp_path / "slow.toml"
    config.write_text('problems = ["P4b"]\ndts = [0.025]\nsolvers = ["scipy-trust-constr"]\n')
    out = tmp_path / "out"
    scratch = tmp_path / "tmp"  # the CLI's TMPDIR: each worker's scratch folder is made in it
    scratch.mkdir()
    args = [a if a != "CONFIG" else str(config) for a in command]
    proc = subprocess.Popen(
        [sys.executable, "-m", "aros_bench", *args, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "TMPDIR": str(scratch)},
        preexec_fn=sigint_default,
    )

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
