"""One piece of work in a forked child process: its own process group, an address-space cap, a
wall-clock deadline, and a pipe for the one string it hands back. Nothing here knows what the
work is; sweep/runner.py turns what comes back (a ChildExit) into a record.

The child inherits everything the parent prepared (compiled NLPs included), so nothing is pickled,
and runs its BLAS/OpenMP with one thread.
The work's limit is CPU seconds, which the work enforces itself (judge/cpu_limit.py: RLIMIT_CPU,
whose SIGXCPU keeps its default action here, ending the child: ChildExit.over_cpu). The deadline is
only a wall-clock backstop, at kill_deadline_s: a multiple of the limit, for a child that neither
finishes nor spends CPU. A child past it is killed with its whole process group (solver
subprocesses too); one that dies is reported with its signal, one whose work raises with the
exception; Ctrl-C in the parent kills every child. Whatever way a child ends, every process left in
its group is killed and its scratch folder (its TMPDIR: the temporary files of the solve) is removed.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import gc
import os
import resource
import select
import shutil
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..solvers.base import WALL_MULTIPLE, WORKER_ENV, wall_backstop_s

STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}  # what a sweep stops on
_FORKING = threading.Lock()
KILL_GRACE_S = 10.0  # beyond the backstop: the child's setup before its solve, our checks after it
MIN_WORKER_MEMORY = 4 << 30  # bytes
READ_CHUNK = 65536
ERROR_MARK = "\x00error: "  # what a child sends instead of its result when its work raised
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def one_thread() -> None:
    """BLAS and OpenMP pools of this process (and of any subprocess it starts) to one thread, so
    that -j N workers use N cores, not N × cores."""
    from threadpoolctl import threadpool_limits

    for name in THREAD_VARIABLES:
        os.environ[name] = "1"
    threadpool_limits(limits=1)


def worker_memory_cap(jobs: int) -> int:
    """Address space a child may take (bytes): the machine's memory shared by the children and the
    parent, so that one solver's growth (SCIP passes 13 GB on a Pb) cannot exhaust the machine."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    return max(MIN_WORKER_MEMORY, total // (jobs + 1))


def kill_deadline_s(limit_s: float) -> float:
    """Wall seconds after the start at which a child whose work has a CPU limit of `limit_s` is
    killed: WALL_MULTIPLE × the limit (solvers/base.py says why that multiple) + KILL_GRACE_S."""
    return wall_backstop_s(limit_s) + KILL_GRACE_S


def backstop_words(limit_s: float) -> str:
    """The backstop of a limit, said in a record's message."""
    deadline = kill_deadline_s(limit_s)
    return f"{deadline:g} s = {WALL_MULTIPLE:g} × its {limit_s:g} s CPU limit + {KILL_GRACE_S:g} s"


@dataclass(frozen=True)
class ChildExit:
    """How a child ended: what it sent, or why it sent nothing."""

    payload: str  # the string the work returned ("" when it sent nothing)
    error: str | None  # "Type: message" of the exception the work raised, if it raised
    timed_out: bool  # killed at its deadline (the wall-clock backstop)
    signal: str | None  # the signal that ended it (SIGKILL after a timeout included)
    exit_code: int | None
    cpu_s: float  # the child's own CPU (its children's included)
    wall_s: float

    @property
    def over_cpu(self) -> bool:
        """Ended by RLIMIT_CPU: its work passed its CPU limit."""
        return not self.timed_out and self.signal == signal.SIGXCPU.name


class Worker:
    """A running child. Start with Worker.start; finish through wait_any, kill or abandon."""

    def __init__(self, pid: int, pipe: int, limit_s: float, scratch: str):
        self.pid, self.pipe, self.scratch = pid, pipe, scratch
        self.ended = False  # reaped and its pipe closed: nothing more to do with it
        self.began = time.monotonic()
        self.deadline = self.began + kill_deadline_s(limit_s)
        self._buffer = b""

    @classmethod
    def start(cls, work: Callable[[], str], limit_s: float, memory_cap: int) -> Worker:
        scratch = tempfile.mkdtemp(prefix="aros-worker-")
        read_end, write_end = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        parent = os.getpid()
        # Held while forking: a Ctrl-C inside the interpreter's at-fork hooks (logging's lock)
        # could only be printed as "Exception ignored"; held, it lands after the fork instead.
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        # No collection across the fork, and the child freezes what it inherits first: its
        # collections then neither copy the parent's pages (a collection writes each object's
        # header as it walks it) nor finalize the parent's garbage (a Dask Client left
        # unreferenced, finalized in a child, waited there ~10 s for an event loop that a fork
        # does not copy). The parent's own collections are left as they were; one fork at a time
        # (a Dask worker forks from its threads), so that none sees another's gc.disable().
        with _FORKING:
            collecting = gc.isenabled()
            gc.disable()
            try:  # its `finally` is the parent's alone: the child leaves by os._exit, unwinding nothing
                try:
                    pid = os.fork()
                except BaseException:
                    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
                    raise
                if pid == 0:  # the child: never returns, whatever fails before its work runs
                    try:
                        gc.freeze()
                        gc.enable()
                        os.close(read_end)
                        _die_with(parent)
                        _run_child(work, write_end, memory_cap, scratch, mask)
                    finally:
                        os._exit(1)
            finally:
                if collecting:
                    gc.enable()
        os.close(write_end)
        worker = cls(pid, read_end, limit_s, scratch)
        try:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a held Ctrl-C is raised here
        except BaseException:
            worker.abandon()
            raise
        return worker

    def _drain(self) -> None:
        while chunk := os.read(self.pipe, READ_CHUNK):
            self._buffer += chunk

    def _clean_up(self) -> None:
        """Every process the work started goes with it, and so do its temporary files."""
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.pid, signal.SIGKILL)
        shutil.rmtree(self.scratch, ignore_errors=True)

    def _finish(self, status: int | None, usage: resource.struct_rusage, timed_out: bool) -> ChildExit:
        wall_s = time.monotonic() - self.began
        self.ended = True
        if not timed_out:  # a killed child's leftovers may hold the pipe open: never wait on them
            self._drain()
        os.close(self.pipe)
        self._clean_up()
        text = self._buffer.decode(errors="replace").strip("\n")
        error = text.removeprefix(ERROR_MARK) if text.startswith(ERROR_MARK) else None
        ended_by = None
        code = None
        if status is not None and os.WIFSIGNALED(status):
            ended_by = signal.Signals(os.WTERMSIG(status)).name
        elif status is not None:
            code = os.WEXITSTATUS(status)
        return ChildExit(
            payload="" if error is not None else text.strip(),
            error=error,
            timed_out=timed_out,
            signal=ended_by,
            exit_code=code,
            cpu_s=usage.ru_utime + usage.ru_stime,
            wall_s=wall_s,
        )

    def _kill_group(self) -> tuple[int, resource.struct_rusage]:
        for kill in (lambda: os.killpg(self.pid, signal.SIGKILL), lambda: os.kill(self.pid, signal.SIGKILL)):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                kill()
        _, status, usage = os.wait4(self.pid, 0)
        return status, usage

    def kill(self) -> ChildExit:
        """Kill at the deadline: a ChildExit with timed_out=True."""
        status, usage = self._kill_group()
        return self._finish(status, usage, timed_out=True)

    def abandon(self) -> None:
        """Kill and forget (Ctrl-C): nothing comes of this work. Safe on a child already reaped."""
        if not self.ended:
            self.ended = True
            with contextlib.suppress(ChildProcessError):
                self._kill_group()
            with contextlib.suppress(OSError):
                os.close(self.pipe)
        self._clean_up()

    def poll(self) -> ChildExit | None:
        pid, status, usage = os.wait4(self.pid, os.WNOHANG)
        return self._finish(status, usage, timed_out=False) if pid else None


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with(parent: int) -> None:
    """The child is killed when the thread that forked it goes (a Dask worker killed mid-task, a
    sweep killed by SIGKILL): no solve outlives the process that enforces its deadline (Linux)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # it went before the request took effect
        os._exit(1)


def _run_child(
    work: Callable[[], str], write_end: int, memory_cap: int, scratch: str, mask: set[int | signal.Signals]
) -> None:
    os.setpgid(0, 0)  # its own process group, so a kill reaches any solver subprocess too
    os.environ["TMPDIR"] = tempfile.tempdir = scratch  # the solve's temporary files, removed after it
    os.environ[WORKER_ENV] = "1"
    resource.setrlimit(resource.RLIMIT_AS, (memory_cap, memory_cap))
    faulthandler.disable()  # a crashing solver is a result here, not a traceback to print
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    signal.signal(signal.SIGXCPU, signal.SIG_DFL)  # RLIMIT_CPU ends the child (judge/cpu_limit.py)
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # … and a crash: neither leaves a core file
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    code = 0
    try:
        try:
            one_thread()
            text = work()
        except Exception as exc:  # the parent records it; the child's traceback would be noise
            text, code = f"{ERROR_MARK}{type(exc).__name__}: {exc}", 1
        payload = (text + "\n").encode()
        while payload:
            payload = payload[os.write(write_end, payload) :]
    except BaseException:
        code = 1
    finally:
        os._exit(code)


def wait_any(workers: list[Worker], timeout: float) -> list[tuple[Worker, ChildExit]]:
    """Children that have ended, with their outcomes; reads every pipe meanwhile so that no child
    blocks on a full one. Children past their deadline are killed and reported as timed out."""
    if not workers:
        return []
    readable, _, _ = select.select([w.pipe for w in workers], [], [], timeout)
    for worker in workers:
        if worker.pipe in readable:
            worker._buffer += os.read(worker.pipe, READ_CHUNK)
    ended = []
    now = time.monotonic()
    for worker in workers:
        outcome = worker.poll()
        if outcome is None and now > worker.deadline:
            outcome = worker.kill()
        if outcome is not None:
            ended.append((worker, outcome))
    return ended


def in_child(work: Callable[[], str], limit_s: float, memory_cap: int) -> ChildExit:
    """One piece of work in a child, waited for; Ctrl-C kills the child and propagates."""
    worker = Worker.start(work, limit_s, memory_cap)
    try:
        while True:
            for _, outcome in wait_any([worker], timeout=0.2):
                return outcome
    except BaseException:
        worker.abandon()
        raise


class Interrupts:
    """Ctrl-C both raised where it lands and kept as a flag that the sweep's loop checks at every
    turn: an interrupt that lands inside a finalizer (a __del__, an at-fork hook, where Python can
    only report it as "Exception ignored") still stops the sweep within one turn (0.2 s). So is a
    SIGTERM or SIGHUP whose handler raises KeyboardInterrupt (the CLI's: they stop it as Ctrl-C
    does). An interrupt kept so is not also reported: no "Exception ignored … Traceback" on stderr."""

    def __enter__(self) -> Interrupts:
        self.hit = False
        self.previous: dict[signal.Signals, Any] = {}
        self.hook: Callable[[Any], object] | None = None
        if threading.current_thread() is threading.main_thread():
            self.previous[signal.SIGINT] = signal.signal(signal.SIGINT, self._on_interrupt)
            for sig in (signal.SIGTERM, signal.SIGHUP):
                handler = signal.getsignal(sig)
                if callable(handler):  # SIG_DFL, which ends the process, is left as it is
                    self.previous[sig] = signal.signal(sig, self._flagging(handler))
            self.hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def _on_interrupt(self, signum, frame) -> None:
        self.hit = True
        raise KeyboardInterrupt

    def _flagging(self, handler: Callable[[int, Any], Any]) -> Callable[[int, Any], None]:
        def flagged(signum: int, frame: Any) -> None:
            try:
                handler(signum, frame)
            except KeyboardInterrupt:
                self.hit = True
                raise

        return flagged

    def _unraisable(self, unraisable: Any) -> None:
        if self.hit and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return  # kept as the flag: the sweep stops at its next turn
        if self.hook is not None:
            self.hook(unraisable)

    def check(self) -> None:
        if self.hit:
            raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        if self.hook is not None and sys.unraisablehook == self._unraisable:
            sys.unraisablehook = self.hook
