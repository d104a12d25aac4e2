"""For tests that Ctrl-C a command: its process must take SIGINT as a terminal would deliver it, and
the test waits for events (a worker forked, a file written, a record kept), never for a time.

A loaded machine (2 cores, both busy) makes every step slow, so the waits below are long: a test
that passes never waits that long, and one that gives up says what it waited for and shows the tail
of the command's stderr."""

from __future__ import annotations

import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import pytest

WAIT_S = 300.0  # for anything a command does before or after a signal
POLL_S = 0.05
TAIL_CHARS = 3000

T = TypeVar("T")


def sigint_default() -> None:
    """Popen's preexec_fn: a shell runs background jobs with SIGINT ignored (POSIX), and Python keeps
    an ignored SIGINT ignored, so a test run from such a job would Ctrl-C nothing."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _stderr_of(proc: subprocess.Popen) -> str:
    """What the command wrote to stderr: killed first if it still runs (its workers die with it)."""
    if proc.poll() is None:
        proc.kill()
    try:
        _, err = proc.communicate(timeout=60)
    except (subprocess.TimeoutExpired, ValueError):  # ValueError: its pipes were read already
        return "(stderr not readable)"
    return err or ""


def give_up(what: str, waited_s: float, proc: subprocess.Popen | None = None) -> None:
    """Fail the test: what it waited for, how long, and how the command ended."""
    message = f"waited {waited_s:.0f} s for {what}"
    if proc is not None:
        running = proc.poll() is None
        err = _stderr_of(proc)
        state = "still running (killed now)" if running else f"exit status {proc.returncode}"
        message += f"; the command was {state}; its stderr ends:\n{err[-TAIL_CHARS:]}"
    pytest.fail(message)


def wait_for(
    what: str, found: Callable[[], T], proc: subprocess.Popen | None = None, timeout_s: float = WAIT_S
) -> T:
    """found()'s first truthy value, polled; gives up (naming `what`) after timeout_s, or as soon as
    `proc` has exited without it."""
    began = time.monotonic()
    while True:
        value = found()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            value = found()  # what it did just before it exited counts
            if value:
                return value
            give_up(f"{what} (the command exited first)", time.monotonic() - began, proc)
        if time.monotonic() - began > timeout_s:
            give_up(what, time.monotonic() - began, proc)
        time.sleep(POLL_S)


def finish(proc: subprocess.Popen, what: str = "the command to exit", timeout_s: float = WAIT_S) -> str:
    """The command's stderr once it has exited; gives up (killing it) after timeout_s."""
    try:
        _, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        give_up(what, timeout_s, proc)
    return err or ""


@dataclass(frozen=True)
class Process:
    """A process as /proc names it: its pid and its start time (so a reused pid is not taken for it)."""

    pid: int
    started: int  # clock ticks after boot

    @property
    def alive(self) -> bool:
        """Running, not ended: a zombie waiting for its reaper has ended."""
        fields = _stat(self.pid)
        return fields is not None and int(fields[19]) == self.started and fields[0] not in ("Z", "X")


def _stat(pid: int) -> list[str] | None:
    """/proc/PID/stat's fields after the command name (field 3, the state, first), or None."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def _cmdline(pid: int) -> bytes | None:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return None


def process(pid: int) -> Process:
    """The process `pid` is now (one that has already ended is never alive)."""
    fields = _stat(pid)
    return Process(pid, int(fields[19]) if fields is not None else -1)


def children(pid: int) -> list[Process]:
    """Every live process whose parent is `pid`."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (fields := _stat(int(entry.name))) is not None and int(fields[1]) == pid:
            process = Process(int(entry.name), int(fields[19]))
            if process.alive:
                found.append(process)
    return found


def solve_workers(pid: int) -> list[Process]:
    """The solve workers the aros-bench process `pid` has forked (sweep/worker.py) and that have
    started: a fork runs its parent's command line, and a worker's first act is to lead a process
    group of its own. Whatever else the command starts (`git rev-parse` for the provenance, the C
    compiler for an engine not yet cached) has another command line or is not a fork."""
    command = _cmdline(pid)
    workers = []
    for child in children(pid):
        fields = _stat(child.pid)
        if fields is not None and int(fields[2]) == child.pid and _cmdline(child.pid) == command:
            workers.append(child)
    return workers
